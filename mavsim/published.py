"""The original Java MAVSIM's published results, cell by cell, against mavsim's sweeps.

The package carries the per-cell summary of the runs behind the paper's Figures 5 and 6
(``mavsim/data/published_v2.json``, its origin in ``mavsim/data/README.md``): for each map,
p = q and swarm size m, the number of runs, mean and sample standard deviation of the
round accuracy and of the per-MAV energy (W·m). :func:`compare` sets a sweep summary of
the ``mavsim-java`` model beside them, one two-sample z score per cell and metric
(docs/compat.md).
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from typing import TYPE_CHECKING, Any

from mavsim.analysis import Z95

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "METRICS",
    "CellComparison",
    "Stat",
    "compare",
    "count_within",
    "energy_saving",
    "published_cells",
    "published_origin",
    "welch_z",
]

#: Compared metrics: name -> (published key, summary column, label).
METRICS: dict[str, tuple[str, str, str]] = {
    "accuracy": ("acc", "round_accuracy", "round accuracy"),
    "energy": ("energy", "energy_wm_per_mav", "energy per MAV"),
}

_FILE = "published_v2.json"


@dataclass(frozen=True)
class Stat:
    """A sample mean with its spread.

    Attributes
    ----------
    n : int
        Number of runs.
    mean, sd : float
        Their mean and sample standard deviation (ddof = 1).
    """

    n: int
    mean: float
    sd: float

    @property
    def se(self) -> float:
        """Standard error of the mean, ``sd / sqrt(n)``."""
        return self.sd / math.sqrt(self.n) if self.n > 0 else math.nan


@dataclass(frozen=True)
class CellComparison:
    """One cell and metric: the published and the simulated mean, and their z score."""

    map: str
    p: float
    m: int
    metric: str
    published: Stat
    simulated: Stat
    z: float


@functools.cache
def _load() -> dict[str, Any]:
    text = resources.files("mavsim").joinpath("data", _FILE).read_text(encoding="utf-8")
    data: dict[str, Any] = json.loads(text)
    return data


def published_origin() -> str:
    """Where the published table comes from (the file's ``origin`` field)."""
    return str(_load()["origin"])


def published_cells() -> dict[tuple[str, float, int], dict[str, Stat]]:
    """Every published cell: ``(map, p, m) -> {"accuracy": Stat, "energy": Stat}``."""
    out: dict[tuple[str, float, int], dict[str, Stat]] = {}
    for cell in _load()["cells"].values():
        key = (str(cell["map"]), round(float(cell["p"]), 6), int(cell["m"]))
        out[key] = {
            name: Stat(int(cell[k]["n"]), float(cell[k]["mean"]), float(cell[k]["sd"]))
            for name, (k, _col, _label) in METRICS.items()
        }
    return out


def welch_z(simulated: Stat, published: Stat) -> float:
    """``(simulated - published) / sqrt(se_s^2 + se_p^2)``, the two-sample z score.

    Two samples without spread (e.g. every run perfectly accurate in both) agree when
    their means are equal (z = 0) and differ infinitely otherwise.
    """
    diff = simulated.mean - published.mean
    se = math.hypot(simulated.se, published.se)
    if se > 0:
        return diff / se
    return 0.0 if diff == 0 else math.copysign(math.inf, diff)


def _simulated_stat(row: Mapping[str, Any], column: str) -> Stat:
    """The mean and sd of one summary row's metric, the sd from its 95% interval."""
    n = int(row["replications"])
    mean = float(row[column])
    half = (float(row[f"{column}_hi"]) - float(row[f"{column}_lo"])) / 2.0
    sd = half / Z95 * math.sqrt(n) if math.isfinite(half) else 0.0
    return Stat(n, mean, sd)


def compare(map_name: str, summary: pd.DataFrame) -> list[CellComparison]:
    """Every published cell of `map_name` that `summary` (a mavsim-java sweep) has.

    Parameters
    ----------
    map_name : str
        ``grid10``, ``grid25``, ``carleton``, ``paris`` or ``unicamp``.
    summary : DataFrame
        Rows with ``swarm_size``, ``recognition_error``, ``replications`` and the
        metric columns with their ``_lo``/``_hi`` 95% bounds.

    Returns
    -------
    list of CellComparison
        Sorted by metric, p, then m.
    """
    table = published_cells()
    out = []
    for _, row in summary.iterrows():
        key = (map_name, round(float(row["recognition_error"]), 6), int(row["swarm_size"]))
        if key not in table:
            continue
        for name, (_k, column, _label) in METRICS.items():
            sim = _simulated_stat(row, column)
            pub = table[key][name]
            out.append(CellComparison(key[0], key[1], key[2], name, pub, sim, welch_z(sim, pub)))
    order = list(METRICS)
    return sorted(out, key=lambda c: (order.index(c.metric), c.p, c.m))


def count_within(comparisons: Iterable[CellComparison], metric: str, z_max: float) -> int:
    """How many cells of `metric` have ``|z| <= z_max``."""
    return sum(1 for c in comparisons if c.metric == metric and abs(c.z) <= z_max)


def energy_saving(cells: Mapping[int, Stat], m_values: Sequence[int]) -> tuple[int, float, float]:
    """The largest energy saving ``1 - E(m) / E(1)`` over `m_values`, with its SE.

    Parameters
    ----------
    cells : mapping
        Swarm size -> per-MAV energy of one map and p (must hold m = 1).
    m_values : sequence of int
        The swarm sizes to consider (m = 1 left out).

    Returns
    -------
    (m, saving, se) : tuple
        The m of the largest saving, the saving (a fraction), and its standard error by
        the delta method (independent samples).
    """
    base = cells[1]
    best: tuple[int, float, float] = (1, 0.0, 0.0)
    for m in m_values:
        if m == 1 or m not in cells:
            continue
        e = cells[m]
        ratio = e.mean / base.mean
        se = ratio * math.hypot(e.se / e.mean, base.se / base.mean)
        if best[0] == 1 or 1.0 - ratio > best[1]:
            best = (m, 1.0 - ratio, se)
    return best
