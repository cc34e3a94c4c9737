"""The paper's closed-form tables: the fractional gain, its optimum, the m = 5 erratum."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Sequence

#: Swarm sizes of Figure 3 and Table 2 (the paper's m = 2..21).
FIGURE3_M: tuple[int, ...] = tuple(range(2, 22))

#: Values printed in the paper that this report checks. Only values known for certain are
#: quoted; the tables give mavsim's values for every other entry.
PAPER_PRINTED: dict[str, dict[int, float]] = {"optimum_gain": {5: 1.1917}}

#: p values of the fractional-gain table.
GAIN_P_VALUES: tuple[float, ...] = (0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5)


def gain_table(
    m_values: Sequence[int] = range(2, 8),
    p_values: Sequence[float] = GAIN_P_VALUES,
    tie: str = "optimistic",
) -> list[dict[str, Any]]:
    """Fractional gain ``(1 - p_m)/(1 - p)`` for each p (rows) and m (columns ``m=2``...).

    Returns
    -------
    list of dict
        One row per p: ``{"p": p, "m=2": g, ...}``.
    """
    from mavsim import theory

    rows = []
    for p in p_values:
        row: dict[str, Any] = {"p": float(p)}
        for m in m_values:
            row[f"m={m}"] = float(theory.fractional_gain(int(m), float(p), tie=tie))
        rows.append(row)
    return rows


def optimum_table(m_values: Sequence[int] = range(2, 22)) -> list[dict[str, Any]]:
    """The optimum of the gain for each m, with optimistic ties and with a fair coin.

    Returns
    -------
    list of dict
        One row per m: ``m``, ``p_opt``, ``gain_opt``, ``p_m_at_opt`` (the paper's
        optimistic ties), ``gain_opt_fair`` (fair-coin ties, equal to m - 1's for even m),
        ``paper_gain`` (the printed value, where known, else None).
    """
    from mavsim import theory

    printed = PAPER_PRINTED["optimum_gain"]
    rows = []
    for m in m_values:
        opt = theory.optimal_error(int(m))
        fair = theory.optimal_error(int(m), tie="random")
        rows.append(
            {
                "m": int(m),
                "p_opt": opt.p_opt,
                "gain_opt": opt.gain_opt,
                "p_m_at_opt": opt.majority_error_at_opt,
                "gain_opt_fair": fair.gain_opt,
                "paper_gain": printed.get(int(m)),
            }
        )
    return rows


def m5_derivative() -> dict[str, Any]:
    """The m = 5 derivative of the gain, exactly, and the paper's sign slip.

    With optimistic ties the gain is g(p) = (1 - p_5)/(1 - p)
    = sum_{i=3}^{5} C(5, i) (1-p)^(i-1) p^(5-i), a polynomial; its derivative factors as
    (p - 1)(24 p^2 - 3 p - 1). The paper prints the quadratic factor as 24p^2 - 3p + 1,
    which has no real root, yet quotes the root of 24p^2 - 3p - 1.

    Returns
    -------
    dict
        ``derivative`` (coefficients, increasing powers), ``quotient`` and ``remainder``
        of its division by 24p^2 - 3p - 1, ``root`` (the root in (0, 1/2)),
        ``root_closed_form`` ((3 + sqrt(105))/48), ``printed_discriminant`` (of
        24p^2 - 3p + 1: negative, no real root).
    """
    from numpy.polynomial import Polynomial

    one_minus, p = Polynomial([1.0, -1.0]), Polynomial([0.0, 1.0])
    gain = Polynomial([0.0])
    for i in range(3, 6):
        gain = gain + math.comb(5, i) * one_minus ** (i - 1) * p ** (5 - i)
    deriv = gain.deriv()
    quotient, remainder = divmod(deriv, Polynomial([-1.0, -3.0, 24.0]))
    roots = [complex(r) for r in deriv.roots()]
    roots_in = [r.real for r in roots if abs(r.imag) < 1e-12 and 0.0 < r.real < 0.5]
    return {
        "derivative": [float(c) for c in deriv.coef],
        "quotient": [float(c) for c in quotient.coef],
        "remainder": [float(c) for c in np.atleast_1d(remainder.coef)],
        "root": float(roots_in[0]),
        "root_closed_form": (3.0 + math.sqrt(105.0)) / 48.0,
        "printed_discriminant": 3.0**2 - 4.0 * 24.0 * 1.0,
    }


def write_csv(rows: Sequence[dict[str, Any]], path: Path) -> Path:
    """Write `rows` (one dict per row, the first row's keys as header) as CSV at `path`."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return path
