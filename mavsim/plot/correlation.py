"""The ``correlation`` figure: how quickly correlated errors take amplification away.

The fractional gain ``(1 - p_m)/(1 - p)`` of a swarm over one MAV against the error
correlation rho (``errors.correlation``), one curve per swarm size m and one panel per
error probability p, from the closed form
:func:`mavsim.theory_beyond.correlated_gain`. Each curve's legend entry says up to which
rho the swarm still beats one MAV (:func:`mavsim.theory_beyond.max_correlation`); where
that limit is below 1 (pessimistic ties with even m, or p >= 1/2) it is marked on the
line gain = 1.

It needs no sweep. Given the summary of a sweep over ``errors.correlation`` it also draws
the simulated gain of recognition decisions, ``(1 - recognition_decision_error)/(1 - p)``,
with its 95% interval, at each swept (m, p, rho): the swarm sizes and the p of the panels
are then the sweep's.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from mavsim.errors import InputError
from mavsim.plot.summary import _require, _x_column
from mavsim.style import PALETTE, new_figure, plot_style

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes

    from mavsim.theory_beyond import CorrelationTolerance

__all__ = ["CORRELATION_KEY", "MAX_M", "correlation_figure", "simulated_gain"]

#: The swept key of the simulated points.
CORRELATION_KEY = "errors.correlation"
#: Grid keys a sweep may vary besides the correlation: the curves' m and the panels' p.
_CURVE_KEYS = ("swarm.size", "errors.recognition")
_ERROR = "recognition_decision_error"
#: Points of each theory curve, on rho in [0, 1].
_RHO_POINTS = 401
#: Largest swarm size of a curve: each of its points sums m + 1 beta-binomial terms.
MAX_M = 10_000


def _label(m: int, tolerance: CorrelationTolerance) -> str:
    """``m = 5, beats one MAV for every ρ < 1`` and the like: the curve's limit in words."""
    if tolerance.status == "always":
        return f"m = {m}: every ρ < 1"
    if tolerance.status == "below":
        return f"m = {m}: ρ < {tolerance.rho_max:.3f}"
    if tolerance.status == "between" and tolerance.rho_max == 1.0:
        return f"m = {m}: ρ > {tolerance.rho_min:.3f}"
    if tolerance.status == "between":
        return f"m = {m}: {tolerance.rho_min:.3f} < ρ < {tolerance.rho_max:.3f}"
    return f"m = {m}: never"


def _mark_limits(ax: Axes, tolerance: CorrelationTolerance, colour: str) -> None:
    """Mark the ends of the range where voting helps that lie inside (0, 1)."""
    for rho in (tolerance.rho_min, tolerance.rho_max):
        if 0.0 < rho < 1.0:
            ax.plot(rho, 1.0, "D", color=colour, ms=4.5, mec="white", mew=0.6, zorder=3)


def simulated_gain(df: pd.DataFrame) -> pd.DataFrame:
    """The simulated gain of recognition decisions, one row per (m, p, rho) of a sweep.

    Parameters
    ----------
    df : pandas.DataFrame
        The summary of a sweep over ``errors.correlation`` (and optionally ``swarm.size``
        and ``errors.recognition``, nothing else).

    Returns
    -------
    pandas.DataFrame
        Columns ``m``, ``p``, ``rho``, ``gain``, ``gain_lo``, ``gain_hi``: ``(1 - e)/(1 -
        p)`` of the recognition decision error e and of its 95% interval's ends, sorted.

    Raises
    ------
    InputError
        The sweep does not vary the correlation, lacks the recognition columns, or varies
        another key (its cells would fall on the same point).
    """
    import pandas as pd

    kind = "correlation"
    x = _x_column(df, [CORRELATION_KEY], kind, f"the error correlation ({CORRELATION_KEY})")
    _require(df, ["swarm_size", "recognition_error", _ERROR, f"{_ERROR}_lo", f"{_ERROR}_hi"], kind)
    other = [
        c
        for c in df.columns
        if ("." in c or c == "model")
        and c not in (x, *_CURVE_KEYS)
        and df[c].nunique(dropna=False) > 1
    ]
    if other:
        raise InputError(
            f"{kind}: the sweep also varies {', '.join(other)}; the figure has one point "
            f"per swarm.size, errors.recognition and {x}"
        )
    p = df["recognition_error"].to_numpy(dtype=float)
    if np.any(p >= 1.0):
        raise InputError(f"{kind}: errors.recognition = 1 has no gain (1 - p = 0)")
    out = pd.DataFrame(
        {
            "m": df["swarm_size"].to_numpy(dtype=int),
            "p": p,
            "rho": df[x].to_numpy(dtype=float),
            # a higher error is a lower gain: the interval's ends swap
            "gain": (1.0 - df[_ERROR].to_numpy(dtype=float)) / (1.0 - p),
            "gain_lo": (1.0 - df[f"{_ERROR}_hi"].to_numpy(dtype=float)) / (1.0 - p),
            "gain_hi": (1.0 - df[f"{_ERROR}_lo"].to_numpy(dtype=float)) / (1.0 - p),
        }
    )
    return out.sort_values(["p", "m", "rho"], ignore_index=True)


def _draw_panel(
    ax: Axes, p: float, ms: Sequence[int], tie: str, points: pd.DataFrame | None
) -> None:
    """One panel: the theory curve of each m, its limit, and the simulated points."""
    from mavsim.theory_beyond import correlated_gain, max_correlation

    rho = np.linspace(0.0, 1.0, _RHO_POINTS)
    for i, m in enumerate(ms):
        colour = PALETTE[i % len(PALETTE)]
        tolerance = max_correlation(m, p, tie)
        ax.plot(rho, correlated_gain(m, p, rho, tie), color=colour, label=_label(m, tolerance))
        _mark_limits(ax, tolerance, colour)
        if points is not None:
            mine = points[(points["m"] == m) & np.isclose(points["p"], p)]
            gain = mine["gain"].to_numpy(dtype=float)
            ax.errorbar(
                mine["rho"].to_numpy(dtype=float),
                gain,
                yerr=[gain - mine["gain_lo"].to_numpy(), mine["gain_hi"].to_numpy() - gain],
                fmt="o",
                color=colour,
                ms=3.5,
                lw=0.9,
                capsize=2,
            )
    ax.axhline(1.0, color="0.4", lw=0.8, ls=":")
    # room for the points swept at rho = 0 and 1
    ax.set_xlim(*((-0.02, 1.02) if points is not None else (0.0, 1.0)))
    ax.set_xlabel("error correlation ρ (errors.correlation)")
    ax.set_title(f"p = {p:g} (ties: {tie})")
    # below the panel: the curves fill it from rho = 0 to 1
    ax.legend(
        loc="upper center",
        bbox_to_anchor=(0.5, -0.2),
        ncols=2,
        title="m MAVs beat one MAV for",
        title_fontsize="small",
    )


def _sizes_and_ps(
    points: pd.DataFrame | None,
    m_values: Sequence[int] | None,
    p_values: Sequence[float] | None,
) -> tuple[list[int], list[float]]:
    """The curves' m and the panels' p: given, or the sweep's; checked."""
    if points is not None:
        if m_values is not None or p_values is not None:
            raise InputError(
                "correlation: with a sweep the swarm sizes and p are the sweep's "
                "(swarm.size, errors.recognition); give m_values and p_values only without one"
            )
        return sorted({int(m) for m in points["m"]}), sorted({float(p) for p in points["p"]})
    ms = sorted({int(m) for m in (m_values or (3, 4, 5, 7, 11, 51))})
    ps = sorted({float(p) for p in (p_values or (0.1, 0.3))})
    if not ms or ms[0] < 1 or ms[-1] > MAX_M:
        raise InputError(
            f"correlation: swarm sizes must be in 1..{MAX_M}, got {list(m_values or [])}"
        )
    if not ps or not all(0.0 < p < 1.0 for p in ps):
        raise InputError(
            f"correlation: error probabilities p must be in (0, 1), got {list(p_values or [])}"
        )
    return ms, ps


def correlation_figure(
    m_values: Sequence[int] | None = None,
    p_values: Sequence[float] | None = None,
    *,
    tie: str = "optimistic",
    summary: pd.DataFrame | None = None,
    title: str | None = None,
) -> Figure:
    """The fractional gain against the error correlation rho, one panel per p.

    Parameters
    ----------
    m_values : sequence of int, optional
        Swarm sizes, one curve each (default 3, 4, 5, 7, 11, 51; the sweep's with
        `summary`).
    p_values : sequence of float, optional
        Mean error probabilities of one MAV, in (0, 1), one panel each (default 0.1 and
        0.3; the sweep's with `summary`).
    tie : {"optimistic", "random", "pessimistic"}
        Tie policy of the closed form.
    summary : pandas.DataFrame, optional
        The summary of a sweep over ``errors.correlation``: its simulated gains are drawn
        as points with 95% intervals (see :func:`simulated_gain`).
    title : str, optional
        Figure title.

    Returns
    -------
    Figure

    Raises
    ------
    InputError
        Bad sizes, probabilities or tie policy; `m_values` or `p_values` with a sweep; a
        sweep that does not fit (:func:`simulated_gain`).
    """
    from mavsim.theory import TIE_POLICIES

    if tie not in TIE_POLICIES:
        raise InputError(
            f"correlation: tie policy {tie!r} has no closed form; use one of "
            + ", ".join(TIE_POLICIES)
        )
    points = simulated_gain(summary) if summary is not None else None
    ms, ps = _sizes_and_ps(points, m_values, p_values)
    with plot_style():
        fig = new_figure(3.6 * len(ps), 3.0)
        axes = fig.subplots(1, len(ps), sharey=True, squeeze=False)[0]
        for ax, p in zip(axes, ps, strict=True):
            _draw_panel(ax, p, ms, tie, points)
        axes[0].set_ylabel("fractional gain $(1-p_m)/(1-p)$")
        if title:
            fig.suptitle(title)
    return fig
