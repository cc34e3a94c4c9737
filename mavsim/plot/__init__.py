"""Figures of mavsim: theory, sweep results and maps (docs/model.md 1, 5, 7).

Every figure function returns a :class:`matplotlib.figure.Figure` built without pyplot
(no global figure registry, no GUI backend) inside :func:`plot_style`, the one style of
every mavsim figure; :func:`save_figure` writes it as PNG, PDF or SVG (by the file's
extension) atomically. :func:`plot_results` is what ``mavsim plot`` calls.

One module per kind (:data:`KINDS`), beside :mod:`~mavsim.plot.summary` (the sweep
readers and curve drawing they share), :mod:`~mavsim.plot.output` (the files) and
:mod:`~mavsim.plot.dispatch` (``mavsim plot``); this package re-exports their public names:

``error-vs-m``
    a decision error (recognition, advice, segment, or the original's round error)
    against swarm size, one curve per other grid cell (usually p), with 95% bands and the
    closed form dashed beside each curve;
``energy-vs-m``
    energy per MAV, for the whole swarm, and per successful mission against m;
``success-vs-k``
    mission success against plan length k, simulated and theory;
``gain``
    the fractional gain (1 - p_m)/(1 - p) against p, odd and even m in two panels (the
    paper's Figure 3), optimum marked; needs no results;
``map``
    a scenario's terrain, landmarks, flight plan and, optionally, the routes flown in one
    replication, each group (split) in its own colour;
``radio``
    a decision error against ``radio.range_m`` or ``radio.loss``;
``connectivity``
    mission success per ``decision.quorum`` against radio range and swarm size;
``correlation``
    the fractional gain against the error correlation rho, one curve per m and one panel
    per p, each curve's largest useful rho stated (theory; a sweep over
    ``errors.correlation`` adds its simulated points).
"""

from mavsim.plot.connectivity import connectivity_figure
from mavsim.plot.correlation import correlation_figure
from mavsim.plot.dispatch import KINDS, PlotOptions, plot_results
from mavsim.plot.energy_vs_m import (
    ENERGY_QUANTITIES,
    ON_ERROR_NOTES,
    draw_energy_vs_m,
    energy_vs_m_figure,
)
from mavsim.plot.error_vs_m import draw_error_vs_m, error_vs_m_figure
from mavsim.plot.gain import gain_figure
from mavsim.plot.output import FORMATS, save_figure
from mavsim.plot.radio import radio_figure
from mavsim.plot.scenario_map import map_figure
from mavsim.plot.success_vs_k import success_vs_k_figure
from mavsim.plot.summary import METRICS, load_summary
from mavsim.style import PALETTE, new_figure, plot_style

__all__ = [
    "ENERGY_QUANTITIES",
    "FORMATS",
    "KINDS",
    "METRICS",
    "ON_ERROR_NOTES",
    "PALETTE",
    "PlotOptions",
    "connectivity_figure",
    "correlation_figure",
    "draw_energy_vs_m",
    "draw_error_vs_m",
    "energy_vs_m_figure",
    "error_vs_m_figure",
    "gain_figure",
    "load_summary",
    "map_figure",
    "new_figure",
    "plot_results",
    "plot_style",
    "radio_figure",
    "save_figure",
    "success_vs_k_figure",
]
