"""The ``connectivity`` figure: mission success under partial connectivity, per quorum rule.

The input is a sweep summary over ``decision.quorum`` and at least one of ``radio.range_m``
and ``swarm.size``. One panel per swept key:

- against radio range, at the largest swept m: where the range leaves MAVs out of each
  other's reach, the paper's ``planned`` quorum collapses toward one MAV alone, while
  ``heard`` keeps a majority of what arrives;
- against m, at the middle swept range: a growing swarm outgrows its radio.

The ideal-radio closed form ``((1 - p_m)(1 - q_m))^k`` is drawn dashed (it needs the plan
length k, from the sweep's manifest), one MAV alone ``((1-p)(1-q))^k`` dotted.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from mavsim.errors import InputError

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["connectivity_figure"]

QUORUM_KEY = "decision.quorum"
X_KEYS = ("radio.range_m", "swarm.size")
_SUCCESS = "mission_success"


def _varies(df: pd.DataFrame, key: str) -> bool:
    return key in df.columns and df[key].nunique(dropna=True) > 1


def _panel_rows(df: pd.DataFrame, x: str) -> tuple[pd.DataFrame, str]:
    """The rows of the panel against `x`: the other x key held at its panel value."""
    other = X_KEYS[1] if x == X_KEYS[0] else X_KEYS[0]
    rows, note = df, ""
    if other in df.columns and df[other].nunique(dropna=True) > 1:
        # against range: the largest m; against m: the middle swept range, where the
        # radio reaches some of the swarm but not all of it
        values = np.sort(df[other].dropna().unique())
        held = values[-1] if other == "swarm.size" else values[len(values) // 2]
        rows = df[df[other] == held]
        note = f"m = {int(held)}" if other == "swarm.size" else f"range = {float(held):g} m"
    return rows, note


def _ideal(ax: Axes, rows: pd.DataFrame, x: str, k: int | None, tie: str) -> bool:
    """Dashed ideal-radio success and dotted one-MAV success; True if drawn."""
    from mavsim import theory

    if k is None or tie not in theory.TIE_POLICIES:
        return False
    first = rows.iloc[0]
    p, q = float(first["recognition_error"]), float(first["advice_error"])
    if x == "swarm.size":
        ms = np.unique(rows["swarm_size"].to_numpy(dtype=int))
        ax.plot(ms, theory.plan_success(k, ms, p, q, tie=tie), "--", color="0.2", lw=1.1)
    else:
        m = int(first["swarm_size"])
        ax.axhline(float(theory.plan_success(k, m, p, q, tie=tie)), color="0.2", ls="--", lw=1.1)
    ax.axhline(float(theory.plan_success(k, 1, p, q)), color="0.35", ls=":", lw=1.0)
    return True


def connectivity_figure(
    df: pd.DataFrame,
    *,
    segments: int | None = None,
    tie: str = "optimistic",
    title: str | None = None,
) -> Figure:
    """Mission success against radio range and against m, one curve per quorum rule.

    Parameters
    ----------
    df : pandas.DataFrame
        A sweep summary over ``decision.quorum`` and ``radio.range_m`` and/or
        ``swarm.size``.
    segments : int, optional
        Plan length k, for the ideal-radio closed form (none drawn without it).
    tie : str
        Tie policy of the closed form.
    title : str, optional
        Figure title.

    Returns
    -------
    Figure

    Raises
    ------
    InputError
        The sweep does not vary the quorum, or neither radio range nor swarm size.
    """
    import matplotlib as mpl
    from matplotlib.lines import Line2D

    from mavsim.style import AXIS_LABELS, PALETTE, new_figure, plot_style

    kind = "connectivity"
    if QUORUM_KEY not in df.columns:
        raise InputError(
            f"{kind}: the sweep does not vary {QUORUM_KEY}; sweep it, e.g. over "
            f"{QUORUM_KEY}=planned,alive,heard"
        )
    xs = [x for x in X_KEYS if _varies(df, x)]
    if not xs:
        raise InputError(
            f"{kind}: the sweep varies neither radio.range_m nor swarm.size; sweep one, "
            "e.g. radio.range_m=2,5,20"
        )
    if _SUCCESS not in df.columns:
        raise InputError(f"{kind}: the summary lacks column {_SUCCESS}")
    with plot_style():
        fig = new_figure(4.0 * len(xs) + 1.8, 3.2)
        axes = fig.subplots(1, len(xs), squeeze=False)[0]
        drawn = False
        for ax, x in zip(axes, xs, strict=True):
            rows, note = _panel_rows(df, x)
            for i, (quorum, part) in enumerate(rows.groupby(QUORUM_KEY, sort=True)):
                part = part.sort_values(x)
                colour = PALETTE[i % len(PALETTE)]
                xv = part[x].to_numpy(dtype=float)
                ax.fill_between(
                    xv,
                    part[f"{_SUCCESS}_lo"].to_numpy(dtype=float),
                    part[f"{_SUCCESS}_hi"].to_numpy(dtype=float),
                    color=colour,
                    alpha=0.18,
                    lw=0,
                )
                ax.plot(xv, part[_SUCCESS].to_numpy(dtype=float), "o-", color=colour, label=quorum)
            drawn = _ideal(ax, rows, x, segments, tie) or drawn
            if x == "radio.range_m" and rows[x].min() > 0 and rows[x].max() / rows[x].min() >= 20:
                ax.set_xscale("log")
            ax.set_xlabel(AXIS_LABELS.get(x, x))
            ax.set_ylabel("mission success")
            ax.set_ylim(0.0, 1.02)
            if note:
                ax.set_title(note, fontsize="medium")
        handles, labels = axes[0].get_legend_handles_labels()
        handles.append(mpl.patches.Patch(color="0.5", alpha=0.25, lw=0))
        labels.append("95% interval")
        if drawn:
            handles += [
                Line2D([], [], color="0.2", ls="--", lw=1.1),
                Line2D([], [], color="0.35", ls=":", lw=1.0),
            ]
            labels += ["ideal radio (closed form)", "one MAV alone"]
        axes[-1].legend(
            handles, labels, loc="upper left", bbox_to_anchor=(1.02, 1.0), title="quorum"
        )
        if title:
            fig.suptitle(title)
    return fig
