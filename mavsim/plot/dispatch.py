"""What ``mavsim plot`` calls: one figure of a named kind, written to a file."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from mavsim.errors import InputError
from mavsim.plot.connectivity import connectivity_figure
from mavsim.plot.energy_vs_m import energy_vs_m_figure
from mavsim.plot.error_vs_m import error_vs_m_figure
from mavsim.plot.gain import gain_figure
from mavsim.plot.output import FORMATS, save_figure
from mavsim.plot.radio import radio_figure
from mavsim.plot.scenario_map import map_figure
from mavsim.plot.success_vs_k import success_vs_k_figure
from mavsim.plot.summary import _manifest_scenario, load_summary

__all__ = ["KINDS", "plot_results"]

#: Plot kinds of ``mavsim plot``.
KINDS: tuple[str, ...] = (
    "error-vs-m",
    "energy-vs-m",
    "success-vs-k",
    "gain",
    "map",
    "radio",
    "connectivity",
)


def plot_results(
    results: str | os.PathLike[str] | None,
    kind: str,
    out: str | os.PathLike[str],
    *,
    metric: str | None = None,
    log_y: bool = False,
    m_values: Sequence[int] | None = None,
    tie: str | None = None,
    x_key: str | None = None,
    overrides: Sequence[str] = (),
    terrain: str | None = None,
    replication: int = 0,
    seed: int | None = None,
    routes: bool = True,
    title: str | None = None,
) -> Path:
    """Draw one figure of ``kind`` and write it to ``out`` (what ``mavsim plot`` does).

    Parameters
    ----------
    results : path-like or None
        A sweep folder or summary file; for ``map`` a scenario YAML; unused by ``gain``.
    kind : str
        One of :data:`KINDS`.
    out : path-like
        Output image (.png, .pdf or .svg).
    metric, log_y, m_values, tie, x_key, overrides, terrain, replication, seed, routes, title
        Options of the individual kinds (see their functions).

    Returns
    -------
    Path
        The written image.
    """
    if kind not in KINDS:
        raise InputError(f"unknown plot kind {kind!r}; allowed: {', '.join(KINDS)}")
    if Path(out).suffix.lower() not in FORMATS:
        raise InputError(f"{out}: use one of the extensions {', '.join(FORMATS)}")
    if kind == "gain":
        fig = gain_figure(m_values or (2, 3, 4, 5, 6, 7), tie=tie or "optimistic")
    elif kind == "map":
        if results is None:
            raise InputError("map: give a scenario file")
        from mavsim.scenario import load_scenario

        if not Path(results).is_file():
            raise InputError(f"map: {results}: no such scenario file")
        extra = list(overrides) + ([f"run.seed={seed}"] if seed is not None else [])
        scen = load_scenario(results, extra, terrain=terrain)
        fig = map_figure(scen, replication=replication, routes=routes, title=title)
    else:
        if results is None:
            raise InputError(f"{kind}: give a sweep results folder")
        df = load_summary(results)
        if kind == "error-vs-m":
            fig = error_vs_m_figure(df, metric or "segment", log_y=log_y, title=title)
        elif kind == "energy-vs-m":
            folder = Path(results) if Path(results).is_dir() else None
            policy = (_manifest_scenario(folder) or {}).get("decision", {}).get("on_error")
            fig = energy_vs_m_figure(df, title=title, on_error=policy)
        elif kind == "success-vs-k":
            fig = success_vs_k_figure(df, title=title)
        elif kind == "connectivity":
            folder = Path(results) if Path(results).is_dir() else None
            resolved = _manifest_scenario(folder) or {}
            k = resolved.get("mission", {}).get("segments")
            fig = connectivity_figure(
                df,
                segments=int(k) if isinstance(k, int) else None,
                tie=tie or resolved.get("decision", {}).get("tie_break", "optimistic"),
                title=title,
            )
        else:
            folder = Path(results) if Path(results).is_dir() else None
            resolved = _manifest_scenario(folder) or {}
            tie_used = tie or resolved.get("decision", {}).get("tie_break", "optimistic")
            k = resolved.get("mission", {}).get("segments")
            fig = radio_figure(
                df,
                metric or "segment",
                x_key,
                tie=tie_used,
                segments=int(k) if isinstance(k, int) else None,
                title=title,
            )
    return save_figure(fig, out)
