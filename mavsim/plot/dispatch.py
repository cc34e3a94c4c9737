"""What ``mavsim plot`` calls: one figure of a named kind, written to a file.

The options of every kind travel together in one :class:`PlotOptions`; each kind has one
drawer here that picks the options it uses, reads its input (a sweep folder, a scenario
or nothing) and calls the kind's figure function.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypedDict, Unpack

from mavsim.errors import InputError
from mavsim.plot.connectivity import connectivity_figure
from mavsim.plot.correlation import correlation_figure
from mavsim.plot.energy_vs_m import energy_vs_m_figure
from mavsim.plot.error_vs_m import error_vs_m_figure
from mavsim.plot.gain import gain_figure
from mavsim.plot.output import FORMATS, save_figure
from mavsim.plot.radio import radio_figure
from mavsim.plot.scenario_map import map_figure
from mavsim.plot.success_vs_k import success_vs_k_figure
from mavsim.plot.summary import _manifest_scenario, load_summary

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

__all__ = ["KINDS", "PlotKwargs", "PlotOptions", "plot_results"]

#: What a kind's results are: a sweep folder or summary file, a scenario file, or None.
Results = str | os.PathLike[str] | None


class PlotKwargs(TypedDict, total=False):
    """The options of :func:`plot_results`, by keyword (the fields of :class:`PlotOptions`)."""

    metric: str | None
    log_y: bool
    m_values: Sequence[int] | None
    p_values: Sequence[float] | None
    tie: str | None
    x_key: str | None
    overrides: Sequence[str]
    terrain: str | None
    replication: int
    seed: int | None
    routes: bool
    title: str | None


@dataclass(frozen=True)
class PlotOptions:
    """The options of the figure kinds, as given; each kind reads those it has.

    Attributes
    ----------
    metric : str or None
        ``error-vs-m``, ``radio``: a key of :data:`mavsim.plot.METRICS` (default segment).
    log_y : bool
        ``error-vs-m``: logarithmic error axis.
    m_values : sequence of int or None
        ``gain``, ``correlation``: the swarm sizes (default 2-7 for ``gain``; see
        :func:`~mavsim.plot.correlation.correlation_figure`).
    p_values : sequence of float or None
        ``correlation``: the error probabilities of its panels.
    tie : str or None
        ``gain``, ``radio``, ``connectivity``, ``correlation``: tie policy of the closed
        form (default: the sweep's ``decision.tie_break``, else optimistic).
    x_key : str or None
        ``radio``: the swept radio key on the x axis.
    overrides, terrain, replication, seed, routes
        ``map``: ``--set`` overrides, terrain file, the replication drawn, its root seed,
        and whether to simulate and draw its routes.
    title : str or None
        Figure title (all kinds but ``gain``).
    """

    metric: str | None = None
    log_y: bool = False
    m_values: Sequence[int] | None = None
    p_values: Sequence[float] | None = None
    tie: str | None = None
    x_key: str | None = None
    overrides: Sequence[str] = ()
    terrain: str | None = None
    replication: int = 0
    seed: int | None = None
    routes: bool = True
    title: str | None = None


def _sweep(results: Results, kind: str) -> tuple[pd.DataFrame, dict[str, Any]]:
    """The sweep's summary and its resolved scenario (empty unless a folder's manifest)."""
    if results is None:
        raise InputError(f"{kind}: give a sweep results folder")
    df = load_summary(results)
    folder = Path(results) if Path(results).is_dir() else None
    return df, _manifest_scenario(folder) or {}


def _segments(resolved: dict[str, Any]) -> int | None:
    """The plan length k of a resolved scenario, if it has a fixed one."""
    k = resolved.get("mission", {}).get("segments")
    return int(k) if isinstance(k, int) else None


def _tie(o: PlotOptions, resolved: dict[str, Any]) -> str:
    tie = o.tie or resolved.get("decision", {}).get("tie_break", "optimistic")
    return str(tie)


def _draw_error_vs_m(results: Results, o: PlotOptions) -> Figure:
    df, _ = _sweep(results, "error-vs-m")
    return error_vs_m_figure(df, o.metric or "segment", log_y=o.log_y, title=o.title)


def _draw_energy_vs_m(results: Results, o: PlotOptions) -> Figure:
    df, resolved = _sweep(results, "energy-vs-m")
    policy = resolved.get("decision", {}).get("on_error")
    return energy_vs_m_figure(df, title=o.title, on_error=policy)


def _draw_success_vs_k(results: Results, o: PlotOptions) -> Figure:
    df, _ = _sweep(results, "success-vs-k")
    return success_vs_k_figure(df, title=o.title)


def _draw_gain(results: Results, o: PlotOptions) -> Figure:
    return gain_figure(o.m_values or (2, 3, 4, 5, 6, 7), tie=o.tie or "optimistic")


def _draw_map(results: Results, o: PlotOptions) -> Figure:
    if results is None:
        raise InputError("map: give a scenario file")
    from mavsim.scenario import load_scenario

    if not Path(results).is_file():
        raise InputError(f"map: {results}: no such scenario file")
    extra = list(o.overrides) + ([f"run.seed={o.seed}"] if o.seed is not None else [])
    scen = load_scenario(results, extra, terrain=o.terrain)
    return map_figure(scen, replication=o.replication, routes=o.routes, title=o.title)


def _draw_radio(results: Results, o: PlotOptions) -> Figure:
    df, resolved = _sweep(results, "radio")
    return radio_figure(
        df,
        o.metric or "segment",
        o.x_key,
        tie=_tie(o, resolved),
        segments=_segments(resolved),
        title=o.title,
    )


def _draw_connectivity(results: Results, o: PlotOptions) -> Figure:
    df, resolved = _sweep(results, "connectivity")
    return connectivity_figure(
        df, segments=_segments(resolved), tie=_tie(o, resolved), title=o.title
    )


def _draw_correlation(results: Results, o: PlotOptions) -> Figure:
    if results is None:  # the closed form alone
        tie = o.tie or "optimistic"
        return correlation_figure(o.m_values, o.p_values, tie=tie, title=o.title)
    df, resolved = _sweep(results, "correlation")
    return correlation_figure(
        o.m_values, o.p_values, tie=_tie(o, resolved), summary=df, title=o.title
    )


#: Each kind's drawer, in the order ``mavsim plot`` lists the kinds.
_DRAWERS: dict[str, Callable[[Results, PlotOptions], Figure]] = {
    "error-vs-m": _draw_error_vs_m,
    "energy-vs-m": _draw_energy_vs_m,
    "success-vs-k": _draw_success_vs_k,
    "gain": _draw_gain,
    "map": _draw_map,
    "radio": _draw_radio,
    "connectivity": _draw_connectivity,
    "correlation": _draw_correlation,
}

#: Plot kinds of ``mavsim plot``.
KINDS: tuple[str, ...] = tuple(_DRAWERS)


def plot_results(
    results: Results, kind: str, out: str | os.PathLike[str], **options: Unpack[PlotKwargs]
) -> Path:
    """Draw one figure of ``kind`` and write it to ``out`` (what ``mavsim plot`` does).

    Parameters
    ----------
    results : path-like or None
        A sweep folder or summary file; for ``map`` a scenario YAML; unused by ``gain``
        and optional for ``correlation``.
    kind : str
        One of :data:`KINDS`.
    out : path-like
        Output image (.png, .pdf or .svg).
    **options
        The fields of :class:`PlotOptions`: options of the individual kinds (see their
        functions).

    Returns
    -------
    Path
        The written image.
    """
    if kind not in KINDS:
        raise InputError(f"unknown plot kind {kind!r}; allowed: {', '.join(KINDS)}")
    if Path(out).suffix.lower() not in FORMATS:
        raise InputError(f"{out}: use one of the extensions {', '.join(FORMATS)}")
    fig = _DRAWERS[kind](results, PlotOptions(**options))
    return save_figure(fig, out)
