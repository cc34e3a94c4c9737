"""The ``energy-vs-m`` figure: energy per MAV, for the swarm and per success against m."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from mavsim.errors import InputError
from mavsim.plot.summary import _curves, _legend, _require, _series, _x_column, _x_ticks
from mavsim.style import AXIS_LABELS, PALETTE, new_figure, plot_style

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes

__all__ = [
    "ENERGY_QUANTITIES",
    "ON_ERROR_NOTES",
    "draw_energy_vs_m",
    "energy_vs_m_figure",
    "has_radio_energy",
    "radio_crossover_m",
]


def _energy_unit(values: np.ndarray, base: str = "J") -> tuple[float, str]:
    top = float(np.nanmax(np.abs(values))) if np.isfinite(values).any() else 0.0
    if top >= 1e6:
        return 1e6, f"M{base}"
    if top >= 1e4:
        return 1e3, f"k{base}"
    return 1.0, base


#: Energy quantities of :func:`draw_energy_vs_m`: name -> axis label.
ENERGY_QUANTITIES: dict[str, str] = {
    "energy_j_per_mav": "energy per MAV",
    "energy_j_swarm": "energy of the swarm",
    "per_success": "energy per successful mission",
    "energy_wm_per_mav": "d·P(s) per MAV, not joules",
}
#: The unit of each energy quantity (the mavsim-java model's is the original's W·m).
_ENERGY_BASE_UNITS: dict[str, str] = {"energy_wm_per_mav": "W·m"}


def draw_energy_vs_m(
    ax: Axes, df: pd.DataFrame, quantity: str = "energy_j_per_mav", *, legend: bool = True
) -> tuple[float, str]:
    """Draw one energy quantity of :data:`ENERGY_QUANTITIES` against swarm size on ``ax``.

    ``per_success`` is the swarm's mean energy divided by the mission success rate: what
    a planner pays, on average, for one mission that arrives (failed attempts repeated).
    Its band combines the two intervals conservatively (``E_lo / S_hi`` to ``E_hi / S_lo``).
    Returns the scale and unit of the y axis, e.g. ``(1e3, "kJ")``.
    """
    kind = "energy-vs-m"
    if quantity not in ENERGY_QUANTITIES:
        raise InputError(
            f"{kind}: unknown quantity {quantity!r}; allowed: {', '.join(ENERGY_QUANTITIES)}"
        )
    _require(df, ["swarm_size", quantity if quantity != "per_success" else "energy_j_swarm"], kind)
    if quantity == "per_success":
        _require(df, ["mission_success"], kind)
    x = _x_column(df, ["swarm_size", "swarm.size"], kind, "the swarm size (swarm.size)")
    curves = _curves(df, x)
    series = []
    for curve in curves:
        r = curve.rows
        if quantity == "per_success":
            e, elo, ehi, _ = _series(r, "energy_j_swarm", False)
            s, slo, shi, _ = _series(r, "mission_success", False)
            with np.errstate(divide="ignore", invalid="ignore"):
                v = np.where(s > 0, e / s, np.nan)
                lo = np.where(shi > 0, elo / shi, np.nan)
                hi = np.where(slo > 0, ehi / slo, np.nan)
            th = np.full(len(v), np.nan)  # a ratio of two estimates: no closed form kept
        else:
            v, lo, hi, th = _series(r, quantity, False)
        series.append((r[x].to_numpy(dtype=float), v, lo, hi, th))
    base = _ENERGY_BASE_UNITS.get(quantity, "J")
    scale, unit = _energy_unit(np.concatenate([s[1] for s in series]), base)
    radio = has_radio_energy(df)
    for i, (curve, (xs, v, lo, hi, th)) in enumerate(zip(curves, series, strict=True)):
        colour = PALETTE[i % len(PALETTE)]
        ax.fill_between(xs, lo / scale, hi / scale, color=colour, alpha=0.18, lw=0)
        ax.plot(xs, v / scale, "o-", color=colour, label=curve.label)
        if np.isfinite(th).any():  # the closed form, dashed as for the errors
            ax.plot(xs, th / scale, "--", color=colour, lw=1.0)
        if radio and quantity == "energy_j_per_mav":
            _draw_radio_part(ax, curve.rows, xs, scale, colour)
        if radio and quantity == "per_success":
            _mark_crossover(ax, xs, v, scale, colour)
    ax.set_xlabel(AXIS_LABELS["swarm_size"])
    ax.set_ylabel(f"{ENERGY_QUANTITIES[quantity]} ({unit})")
    ax.set_ylim(bottom=0.0)
    _x_ticks(ax, df[x].to_numpy(dtype=float))
    if legend:
        _legend(ax, False, loc="best")
    return scale, unit


def has_radio_energy(df: pd.DataFrame) -> bool:
    """The summary has radio energy (``energy.radio`` was on in some cell)."""
    col = "energy_radio_j_per_mav"
    return col in df.columns and bool((df[col].fillna(0.0) > 0).any())


def radio_crossover_m(xs: np.ndarray, per_success: np.ndarray) -> int | None:
    """The crossover in the data: the smallest m of least energy per successful mission.

    None when that least value is at the largest m measured (the energy may still fall
    beyond it) or nothing succeeded.
    """
    ok = np.isfinite(per_success)
    if not ok.any():
        return None
    order = np.argsort(xs, kind="stable")
    xs, v = np.asarray(xs)[order], np.asarray(per_success)[order]
    i = int(np.nanargmin(np.where(np.isfinite(v), v, np.nan)))
    return None if i == len(xs) - 1 else int(xs[i])


def _draw_radio_part(
    ax: Axes, rows: pd.DataFrame, xs: np.ndarray, scale: float, colour: str
) -> None:
    """The radio part of the energy per MAV, dotted (``energy_radio_j_per_mav``)."""
    v, _, _, th = _series(rows, "energy_radio_j_per_mav", False)
    ax.plot(xs, v / scale, ":", marker=".", color=colour, label="radio part", gid="radio-energy")
    if np.isfinite(th).any():
        ax.plot(xs, th / scale, "--", color=colour, lw=0.8, gid="radio-energy-theory")


def _mark_crossover(
    ax: Axes, xs: np.ndarray, per_success: np.ndarray, scale: float, colour: str
) -> None:
    """A star at the radio crossover (:func:`radio_crossover_m`), or a note of its absence."""
    m = radio_crossover_m(xs, per_success)
    if m is None:
        ax.annotate(
            f"no crossover up to m = {int(np.nanmax(xs))}",
            xy=(0.02, 0.95),
            xycoords="axes fraction",
            fontsize="small",
            va="top",
            gid="radio-no-crossover",
        )
        return
    v = float(per_success[list(xs).index(m)])
    ax.axvline(m, color=colour, lw=0.8, ls=":", gid="radio-crossover-line")
    ax.plot(
        [m],
        [v / scale],
        "*",
        ms=11,
        color=colour,
        label=f"crossover m = {m}",
        gid="radio-crossover",
    )


def _only_wm(df: pd.DataFrame) -> bool:
    """The summary has energy in W·m only (a ``mavsim-java`` sweep)."""
    return (
        "energy_wm_per_mav" in df.columns
        and bool(df["energy_wm_per_mav"].notna().any())
        and ("energy_j_per_mav" not in df.columns or bool(df["energy_j_per_mav"].isna().all()))
    )


#: Why energy per MAV moves with m and p under each ``decision.on_error`` (docs/metrics.md).
ON_ERROR_NOTES: dict[str, str] = {
    "abort": "lost groups stop flying: energy per MAV rises with m, falls with p",
    "backtrack": "wrong turns are flown back: errors add energy",
    "reroute": "wrong turns add detours: errors add energy",
}


def energy_vs_m_figure(
    df: pd.DataFrame,
    *,
    per_success: bool = True,
    title: str | None = None,
    on_error: str | None = None,
) -> Figure:
    """Energy per MAV, for the swarm, and per successful mission against swarm size.

    The closed form (``M_theory``, where it holds) is dashed. With radio energy
    (``energy_radio_j_per_mav`` above 0) the first panel adds its radio part, dotted, and
    the per-success panel marks the crossover (:func:`radio_crossover_m`) with a star and
    legends it, or says that none lies within the swept sizes. The figure states the
    ``decision.on_error`` policy that produced it (a column of `df` when swept, else
    `on_error`), since under ``abort`` the energy per MAV falls with the error rate.

    Parameters
    ----------
    df : pandas.DataFrame
        A sweep summary over ``swarm.size``.
    per_success : bool
        Add the third panel (energy per successful mission), when any mission succeeded.
    title : str, optional
        Figure title.
    on_error : str, optional
        The sweep's ``decision.on_error`` (from its manifest) when not a grid column.

    Returns
    -------
    Figure
    """
    quantities = ["energy_j_per_mav", "energy_j_swarm"]
    if _only_wm(df):  # the mavsim-java model: the original's W·m, no joules
        quantities = ["energy_wm_per_mav"]
    elif (
        per_success
        and "mission_success" in df.columns
        and bool((df["mission_success"].fillna(0) > 0).any())
    ):
        quantities.append("per_success")
    with plot_style():
        fig = new_figure(2.6 * len(quantities) + 0.4, 2.8)
        axes = fig.subplots(1, len(quantities), squeeze=False)[0]
        for i, (ax, quantity) in enumerate(zip(axes, quantities, strict=True)):
            # the crossover star is legended on its own panel
            draw_energy_vs_m(ax, df, quantity, legend=i == 0 or quantity == "per_success")
        note = _on_error_note(df, on_error)
        if title or note:
            fig.suptitle("\n".join(t for t in (title, note) if t), fontsize="medium")
    return fig


def _on_error_note(df: pd.DataFrame, on_error: str | None) -> str | None:
    """``decision.on_error: abort (why ...)``, or None when unknown."""
    if "decision.on_error" in df.columns:
        return "decision.on_error swept: " + ", ".join(
            str(v) for v in dict.fromkeys(df["decision.on_error"].tolist())
        )
    if on_error is None:
        return None
    why = ON_ERROR_NOTES.get(on_error)
    return f"decision.on_error: {on_error}" + (f" ({why})" if why else "")
