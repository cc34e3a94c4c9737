"""The ``gain`` figure: the fractional gain of majority voting against p (theory only)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from mavsim.errors import InputError
from mavsim.style import PALETTE, new_figure, plot_style

__all__ = ["gain_figure"]


def gain_figure(
    m_values: Sequence[int] = (2, 3, 4, 5, 6, 7),
    tie: str = "optimistic",
    p_max: float = 0.5,
) -> Figure:
    """Fractional gain ``(1 - p_m)/(1 - p)`` against ``p`` (the paper's Figure 3).

    Odd and even swarm sizes go to two panels; each curve's maximum (found by root
    finding, :func:`mavsim.theory.optimal_error`) is marked and annotated.

    Parameters
    ----------
    m_values : sequence of int
        Swarm sizes (>= 2; m = 1 has gain 1 everywhere).
    tie : str
        Tie policy of :func:`mavsim.theory.majority_error`.
    p_max : float
        Right end of the p axis, in (0, 1].

    Returns
    -------
    Figure
    """
    from mavsim import theory

    ms = sorted({int(m) for m in m_values})
    if not ms or ms[0] < 2:
        raise InputError(f"gain: swarm sizes must be >= 2, got {list(m_values)}")
    if not 0.0 < p_max <= 1.0:
        raise InputError(f"gain: p_max must be in (0, 1], got {p_max}")
    p = np.linspace(0.0, p_max, 401)
    odd = [m for m in ms if m % 2 == 1]
    even = [m for m in ms if m % 2 == 0]
    panels = [(name, group) for name, group in (("odd m", odd), ("even m", even)) if group]
    with plot_style():
        fig = new_figure(3.4 * len(panels), 2.8)
        axes = fig.subplots(1, len(panels), sharey=True, squeeze=False)[0]
        for ax, (name, group) in zip(axes, panels, strict=True):
            for i, m in enumerate(group):
                colour = PALETTE[i % len(PALETTE)]
                ax.plot(p, theory.fractional_gain(m, p, tie=tie), color=colour, label=f"m = {m}")
                opt = theory.optimal_error(m, tie=tie)
                if 0.0 < opt.p_opt <= p_max and opt.gain_opt > 1.0:
                    ax.plot(
                        opt.p_opt,
                        opt.gain_opt,
                        "o",
                        color=colour,
                        ms=4.5,
                        mec="white",
                        mew=0.6,
                        zorder=3,
                    )
                    ax.annotate(
                        f"{opt.gain_opt:.4f}",
                        (opt.p_opt, opt.gain_opt),
                        textcoords="offset points",
                        xytext=(0, 4),
                        ha="center",
                        fontsize=6.5,
                        color=colour,
                        annotation_clip=False,
                        bbox={"fc": "white", "ec": "none", "alpha": 0.75, "pad": 0.3},
                    )
            ax.axhline(1.0, color="0.4", lw=0.8, ls=":")
            ax.set_xlim(0.0, p_max)
            ax.set_xlabel("error probability of one MAV, $p$")
            ax.set_title(f"{name} (ties: {tie})")
            ax.legend(loc="upper left")
        axes[0].set_ylabel("fractional gain $(1-p_m)/(1-p)$")
    return fig
