"""The look of every mavsim figure: the palette, the rcParams, a pyplot-free figure.

A leaf of the plotting modules (:mod:`mavsim.plot`, :mod:`mavsim.mapdraw`,
:mod:`mavsim.replay`, :mod:`mavsim.plan`), so they share a style without importing each
other.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any, cast

import matplotlib as mpl
from cycler import cycler
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["AXIS_LABELS", "PALETTE", "STYLE", "new_figure", "plot_style"]

#: Okabe-Ito colours: distinguishable with every common colour-vision deficiency and in
#: greyscale print, which a paper figure must survive.
PALETTE: tuple[str, ...] = (
    "#0072B2",
    "#D55E00",
    "#009E73",
    "#CC79A7",
    "#E69F00",
    "#56B4E9",
    "#F0E442",
    "#000000",
)

#: rcParams of every mavsim figure: sized for a two-column paper (7 in wide full width),
#: fonts that stay readable when the figure is printed at that size.
STYLE: dict[str, Any] = {
    "figure.dpi": 100,
    "savefig.dpi": 200,
    "savefig.bbox": "tight",
    "savefig.pad_inches": 0.03,
    "font.size": 9,
    "axes.titlesize": 9.5,
    "axes.labelsize": 9,
    "legend.fontsize": 7.5,
    "legend.frameon": False,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.prop_cycle": cycler(color=list(PALETTE)),
    "lines.linewidth": 1.4,
    "lines.markersize": 4,
    "image.cmap": "viridis",
    "svg.fonttype": "none",
    "pdf.fonttype": 42,
}


@contextlib.contextmanager
def plot_style() -> Iterator[None]:
    """Context in which mavsim's rcParams (:data:`STYLE`) apply; restored on exit."""
    with mpl.rc_context(cast(Any, STYLE)):
        yield


def new_figure(width_in: float, height_in: float) -> Figure:
    """A pyplot-free figure with an Agg canvas attached (call inside :func:`plot_style`)."""
    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


#: Axis labels of grid keys that can be an x axis.
AXIS_LABELS: dict[str, str] = {
    "swarm_size": "swarm size m (MAVs)",
    "swarm.size": "swarm size m (MAVs)",
    "mission.segments": "plan length k (segments)",
    "radio.range_m": "radio range (m)",
    "radio.loss": "packet loss probability",
    "radio.latency_s": "radio latency (s)",
}
