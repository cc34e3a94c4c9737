"""The paper reproduced end to end: tables, figures and a report (``mavsim paper``).

(Over 800 lines on purpose: the paper end to end, in the order it is read, one function
per table, figure and report section.)

Barbeau, Garcia-Alfaro, Kranakis and Santos, "GPS-Free, Error Tolerant Path Planning for
Swarms of Micro Aerial Vehicles with Quality Amplification", Sensors 21(14):4731, 2021.
:func:`reproduce` writes into one folder:

- ``tables/``: the fractional gain ``(1 - p_m)/(1 - p)`` for m = 2..7 and the optimum
  (the p maximising the gain, by root finding) for m = 2..21, from :mod:`mavsim.theory`;
- ``figures/figure3.png``: the gain against p for m = 2..21, odd and even m in two panels;
- ``figures/figure5-<map>.png`` and ``figure6-<map>.png``: error and energy against the
  swarm size m in {1, 3, 5, 7, 10, 15, 20, 30} for p = q in {0.1, 0.2, 0.3}, from sweeps
  of the ``mavsim-java`` model (the original program) on the original maps, the published
  means of the original's runs drawn as points beside them (:mod:`mavsim.published`), and
  the same sweeps of the ``paper`` model (abort, and reroute for the energy);
- ``sweeps/``: the sweep folders (reusable: a second run resumes them);
- ``REPORT.md``: every table beside the values the paper prints, where they are known,
  every published cell beside the simulated one (z scores), and the differences explained.

The original maps are the Java MAVSIM files in ``<shared>/mavsim-java`` (``shared`` is
``$MAVSIM_SHARED_DATA``, else ``../shared/data`` next to the repository); without them the
sweeps run on the bundled 10 x 10 and 25 x 25 grids, which the original also used.
"""

from __future__ import annotations

import functools
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from mavsim.analysis import Z95
from mavsim.errors import InputError

if TYPE_CHECKING:
    import pandas as pd

    from mavsim.scenario import Scenario

__all__ = [
    "MAPS",
    "M_VALUES",
    "PAPER_PRINTED",
    "P_VALUES",
    "PaperMap",
    "PaperResult",
    "gain_table",
    "optimum_table",
    "paper_maps",
    "reproduce",
    "shared_data_dir",
]

#: Swarm sizes of the paper's Figures 5 and 6.
M_VALUES: tuple[int, ...] = (1, 3, 5, 7, 10, 15, 20, 30)

#: Error probabilities p = q of Figures 5 and 6.
P_VALUES: tuple[float, ...] = (0.1, 0.2, 0.3)

#: Replications per cell of a full run (the published runs have 100), and of ``--quick``.
REPLICATIONS = 200
QUICK_REPLICATIONS = 10

#: Fewer replications than this make a smoke run: its z scores are no evidence either way,
#: so the report claims no agreement.
SMOKE_BELOW = 50

#: Swarm sizes of Figure 3 and Table 2 (the paper's m = 2..21).
FIGURE3_M: tuple[int, ...] = tuple(range(2, 22))

#: The original maps (docs/model.md 3.4).
MAPS: tuple[str, ...] = ("grid10", "grid25", "carleton", "paris", "unicamp")

#: Maps of ``--quick``: the smallest grid and the smallest street map.
QUICK_MAPS: tuple[str, ...] = ("grid10", "unicamp")

#: Values printed in the paper that this report checks. Only values known for certain are
#: quoted; the tables give mavsim's values for every other entry.
PAPER_PRINTED: dict[str, dict[int, float]] = {"optimum_gain": {5: 1.1917}}

#: p values of the fractional-gain table.
GAIN_P_VALUES: tuple[float, ...] = (0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5)

#: Plan length k of the ``paper`` model's missions (shorter where a map's landmark graph
#: has no k-hop shortest path).
PAPER_SEGMENTS = 5

#: Root seed of every sweep of the reproduction: the bundled scenarios' (scenarios/*.yaml).
SEED = 20210714


# ----------------------------------------------------------------------------- theory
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


# ------------------------------------------------------------------------------- maps
def shared_data_dir() -> Path | None:
    """The shared reference data folder, or None when absent.

    ``$MAVSIM_SHARED_DATA`` (the data folder, or its ``mavsim-java`` subfolder) wins;
    otherwise ``../shared/data`` relative to the repository that holds this package.
    """
    env = os.environ.get("MAVSIM_SHARED_DATA")
    if env:
        root = Path(env).expanduser()
        if root.name == "mavsim-java":
            root = root.parent
        return root if (root / "mavsim-java").is_dir() else None
    root = Path(__file__).resolve().parents[1].parent / "shared" / "data"
    return root if (root / "mavsim-java").is_dir() else None


@dataclass(frozen=True)
class PaperMap:
    """One map of the reproduction.

    Attributes
    ----------
    name : str
        ``grid10``, ``grid25``, ``carleton``, ``paris`` or ``unicamp``.
    terrain : dict
        The scenario's ``terrain`` section.
    java_landmarks, paper_landmarks : dict
        The ``landmarks`` sections of the two models: the original drew 25% of grid nodes
        per run and used the marked landmarks of the street maps; the ``paper`` model's
        plans on grids use every node as a landmark (the paper's grid).
    source : str
        ``"legacy"`` (the original files) or ``"bundled"`` (a generated grid).
    """

    name: str
    terrain: dict[str, Any]
    java_landmarks: dict[str, Any]
    paper_landmarks: dict[str, Any]
    source: str


def paper_maps(shared: Path | None, names: Sequence[str] | None = None) -> list[PaperMap]:
    """The maps to sweep: the original files when ``shared`` holds them, else the grids."""
    grid_java = {"select": "random", "fraction": 0.25, "per_replication": True}
    out = []
    for name in names or MAPS:
        if name not in MAPS:
            raise InputError(f"paper: unknown map {name!r}; allowed: {', '.join(MAPS)}")
        is_grid = name.startswith("grid")
        folder = shared / "mavsim-java" / name if shared else None
        if folder is not None and (folder / "vertices.txt").is_file():
            terrain: dict[str, Any] = {"kind": "legacy", "file": str(folder)}
            source = "legacy"
        elif is_grid:
            n = int(name[4:])
            terrain = {"kind": "grid", "rows": n, "cols": n, "spacing_m": 100.0}
            source = "bundled"
        else:
            continue  # a street map needs the original file
        java_lm = grid_java if is_grid else {"select": "file"}
        paper_lm = {"select": "all"} if is_grid else {"select": "file"}
        out.append(PaperMap(name, terrain, java_lm, paper_lm, source))
    return out


def skipped_maps(shared: Path | None, names: Sequence[str] | None = None) -> dict[str, str]:
    """The maps of `names` that :func:`paper_maps` leaves out, each with the reason."""
    ran = {m.name for m in paper_maps(shared, names)}
    where = shared / "mavsim-java" if shared else None
    reason = (
        f"its original file {where}/<map>/vertices.txt is missing"
        if where
        else "a street map needs the original's files (the shared reference data "
        "mavsim-java/<map>/, found through $MAVSIM_SHARED_DATA or ../shared/data), which "
        "were not found"
    )
    return {n: reason for n in (names or MAPS) if n not in ran}


def _java_scenario(pmap: PaperMap, p: float, replications: int, seed: int = SEED) -> Scenario:
    from mavsim.scenario import scenario_from_dict

    return scenario_from_dict(
        {
            "name": f"paper-java-{pmap.name}",
            "model": "mavsim-java",
            "terrain": pmap.terrain,
            "landmarks": pmap.java_landmarks,
            "errors": {"recognition": p, "advice": p},
            "run": {"replications": replications, "seed": seed},
        },
        source=f"<paper:{pmap.name}>",
    )


def _paper_segments(pmap: PaperMap, seed: int = SEED) -> int:
    """The plan length of the ``paper`` model on this map: 5, or the landmark diameter."""
    import networkx as nx

    from mavsim.scenario import scenario_from_dict
    from mavsim.sim.streams import plan_stream
    from mavsim.terrain import load_terrain
    from mavsim.terrain.landmarks import build_landmark_graph, select_landmarks

    scn = scenario_from_dict({"terrain": pmap.terrain, "landmarks": pmap.paper_landmarks})
    terrain = load_terrain(scn.terrain)
    marks = select_landmarks(terrain, scn.landmarks, plan_stream(seed, "landmarks"))
    lg = build_landmark_graph(terrain, marks, "straight")
    if lg.graph.number_of_nodes() < 2:
        raise InputError(f"paper: map {pmap.name} has fewer than two landmarks")
    return max(1, min(PAPER_SEGMENTS, int(nx.diameter(lg.graph))))


def _paper_scenario(
    pmap: PaperMap,
    p: float,
    replications: int,
    segments: int,
    on_error: str = "abort",
    seed: int = SEED,
) -> Scenario:
    from mavsim.scenario import scenario_from_dict

    return scenario_from_dict(
        {
            "name": f"paper-paper-{pmap.name}" + ("" if on_error == "abort" else f"-{on_error}"),
            "model": "paper",
            "terrain": pmap.terrain,
            "landmarks": pmap.paper_landmarks,
            "mission": {"kind": "path", "segments": segments, "flight": "straight"},
            "swarm": {"speed_mps": 5.0},
            "errors": {
                "recognition": p,
                "advice": p,
                "alternatives": "binary",
                "advice_scope": "per_mav",
            },
            "decision": {"rule": "majority", "tie_break": "optimistic", "on_error": on_error},
            "radio": {"model": "ideal"},
            "energy": {"model": "difranco2016"},
            "run": {"replications": replications, "seed": seed},
        },
        source=f"<paper:{pmap.name}>",
    )


# ----------------------------------------------------------------------------- sweeps
@dataclass
class PaperResult:
    """What :func:`reproduce` wrote.

    Attributes
    ----------
    out_dir : Path
        The output folder.
    report : Path
        ``REPORT.md``.
    figures, tables : list of Path
        Every figure and table file.
    summaries : dict
        ``(model, map) -> DataFrame``: the sweep summaries behind Figures 5 and 6.
    wall_s : float
        Wall time (s).
    """

    out_dir: Path
    report: Path
    figures: list[Path] = field(default_factory=list)
    tables: list[Path] = field(default_factory=list)
    summaries: dict[tuple[str, str], pd.DataFrame] = field(default_factory=dict)
    wall_s: float = 0.0
    replications_run: int = 0
    replications_total: int = 0


def _sweep_over_m(
    make: Callable[[float], Scenario],
    folder: Path,
    replications: int,
    m_values: Sequence[int],
    p_values: Sequence[float],
    workers: int | None,
    counts: dict[str, int],
) -> pd.DataFrame:
    """One sweep over m per p = q (the grid is a product, p = q is not), concatenated.

    ``counts["run"]`` and ``counts["total"]`` are increased by the replications simulated
    now and by all replications of the sweeps (resumed ones included).
    """
    import pandas as pd

    from mavsim import batch

    frames = []
    for p in p_values:
        scn = make(p)
        out = folder / f"p{p:g}"
        result = batch.run_sweep(
            scn,
            {"swarm.size": tuple(int(m) for m in m_values)},
            replications=replications,
            out_dir=out,
            workers=workers,
            resume=(out / batch.MANIFEST_FILE).is_file(),
        )
        if not result.ok:
            lines = "; ".join(batch.iter_failures(result))
            raise InputError(f"paper: sweep {out} failed: {lines}")
        df = result.summary.copy()
        df["errors.recognition"] = p
        df["errors.advice"] = p
        frames.append(df)
        counts["run"] = counts.get("run", 0) + int(result.replications_run)
        counts["total"] = counts.get("total", 0) + int(df["replications"].sum())
    return pd.concat(frames, ignore_index=True)


def _draw_published(ax: Any, name: str, what: str, scale: float = 1.0) -> bool:
    """The published means of map `name` as points (95% error bars), coloured per p.

    Colours follow the simulated curves (one per p, in increasing p). Returns whether
    the map has published cells.
    """
    from mavsim import plot, published

    table = published.published_cells()
    drawn = False
    for i, p in enumerate(P_VALUES):
        cells = [(m, table.get((name, round(p, 6), m))) for m in M_VALUES]
        xs = [m for m, c in cells if c is not None]
        if not xs:
            continue
        stats = [c["accuracy" if what == "error" else "energy"] for _m, c in cells if c]
        ys = np.array([1.0 - st.mean if what == "error" else st.mean for st in stats]) / scale
        err = np.array([Z95 * st.se for st in stats]) / scale
        colour = plot.PALETTE[i % len(plot.PALETTE)]
        ax.errorbar(xs, ys, yerr=err, fmt="D", ms=4.5, mfc="white", color=colour, capsize=2)
        drawn = True
    if drawn:
        from matplotlib.lines import Line2D

        handles, labels = ax.get_legend_handles_labels()
        handles.append(Line2D([], [], marker="D", ls="", mfc="white", color="0.3"))
        labels.append("published (original's runs)")
        ax.legend(handles, labels, loc="best", fontsize="small")
    return drawn


def _figure5(java: pd.DataFrame, paper: pd.DataFrame, pmap: PaperMap, path: Path) -> Path:
    """Figure 5 of one map: mavsim-java round error with the published points | paper."""
    from mavsim import plot

    with plot.plot_style():
        fig = plot.new_figure(7.4, 3.0)
        axes = fig.subplots(1, 2)
        plot.draw_error_vs_m(axes[0], java, "round-error")
        _draw_published(axes[0], pmap.name, "error")
        axes[0].set_title(f"mavsim-java model (original), {pmap.name}")
        plot.draw_error_vs_m(axes[1], paper, "segment")
        axes[1].set_title(f"paper model (majority), {pmap.name}, k = {_k_of(paper)}")
        fig.suptitle("Figure 5: decision error against swarm size, p = q")
    return plot.save_figure(fig, path)


def _figure6(
    java: pd.DataFrame,
    paper: pd.DataFrame,
    reroute: pd.DataFrame,
    pmap: PaperMap,
    path: Path,
) -> Path:
    """Figure 6 of one map: mavsim-java energy with published points | paper abort, reroute."""
    from mavsim import plot

    with plot.plot_style():
        fig = plot.new_figure(10.5, 3.0)
        axes = fig.subplots(1, 3)
        scale, unit = plot.draw_energy_vs_m(axes[0], java, "energy_wm_per_mav", legend=False)
        axes[0].set_ylabel(f"energy per MAV, d·P(s) ({unit})")
        if not _draw_published(axes[0], pmap.name, "energy", scale):
            axes[0].legend(loc="best", fontsize="small")
        axes[0].set_title(f"mavsim-java model, {pmap.name}")
        k = _k_of(paper)
        plot.draw_energy_vs_m(axes[1], paper, "energy_j_per_mav")
        axes[1].set_title(f"paper model, abort, k = {k}")
        plot.draw_energy_vs_m(axes[2], reroute, "energy_j_per_mav", legend=False)
        axes[2].set_title(f"paper model, reroute, k = {k}")
        fig.suptitle("Figure 6: energy per MAV against swarm size, p = q")
    return plot.save_figure(fig, path)


def _k_of(paper: pd.DataFrame) -> int:
    return int(paper["segments"].iloc[0]) if "segments" in paper.columns else PAPER_SEGMENTS


# ---------------------------------------------------------------------------- report
def _md_table(rows: Sequence[dict[str, Any]], columns: Sequence[str], fmt: str = ".4f") -> str:
    def cell(v: Any) -> str:
        if v is None:
            return "-"
        if isinstance(v, float | np.floating):
            return "-" if not math.isfinite(float(v)) else format(float(v), fmt)
        return str(v)

    head = "| " + " | ".join(columns) + " |"
    rule = "|" + "|".join("---:" for _ in columns) + "|"
    body = ["| " + " | ".join(cell(r.get(c)) for c in columns) + " |" for r in rows]
    return "\n".join([head, rule, *body])


def _write_csv(rows: Sequence[dict[str, Any]], path: Path) -> Path:
    import csv

    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return path


def _ci(v: float, lo: float, hi: float, fmt: str = ".4f") -> str:
    if not math.isfinite(v):
        return "-"
    return f"{v:{fmt}} [{lo:{fmt}}, {hi:{fmt}}]"


def _map_tables(java: pd.DataFrame | None, paper: pd.DataFrame) -> tuple[list[str], int, int]:
    """Markdown tables of Figures 5 and 6 for one map; theory agreement counts."""
    ps = sorted(paper["recognition_error"].unique())
    err_p, err_j, en_rows = [], [], []
    inside = total = 0
    for m in sorted(paper["swarm_size"].unique()):
        ep: dict[str, Any] = {"m": int(m)}
        ej: dict[str, Any] = {"m": int(m)}
        en: dict[str, Any] = {"m": int(m)}
        for p in ps:
            pr = paper[(paper["swarm_size"] == m) & (paper["recognition_error"] == p)].iloc[0]
            th = float(pr["segment_error_theory"])
            lo, hi = float(pr["segment_error_lo"]), float(pr["segment_error_hi"])
            text = _ci(float(pr["segment_error"]), lo, hi)
            if math.isfinite(th):
                total += 1
                inside += int(lo - 1e-12 <= th <= hi + 1e-12)
                text += f" ({th:.4f})"
            ep[f"p = q = {p:g}"] = text
            en[f"paper p={p:g} (kJ)"] = f"{pr['energy_j_per_mav'] / 1e3:.1f}"
            if java is not None:
                jr = java[(java["swarm_size"] == m) & (java["recognition_error"] == p)].iloc[0]
                ej[f"p = q = {p:g}"] = _ci(
                    1.0 - float(jr["round_accuracy"]),
                    max(0.0, 1.0 - float(jr["round_accuracy_hi"])),
                    min(1.0, 1.0 - float(jr["round_accuracy_lo"])),
                )
                # the java engine counts its landmark votes as advice decisions
                ej[f"at landmarks, p = {p:g}"] = f"{float(jr['advice_decision_error']):.4f}"
                en[f"java p={p:g} (MW·m)"] = f"{jr['energy_wm_per_mav'] / 1e6:.3f}"
        err_p.append(ep)
        err_j.append(ej)
        en_rows.append(en)
    parts = [
        "Figure 5, paper model: segment error, simulated [95% interval] (closed form):",
        "",
        _md_table(err_p, list(err_p[0])),
        "",
    ]
    if java is not None:
        parts += [
            "Figure 5, mavsim-java model: round error 1 - round accuracy [95% interval], "
            "and the error of the landmark rounds alone (the votes; every other round "
            "follows the shortest path and cannot err, which dilutes the round metric):",
            "",
            _md_table(err_j, list(err_j[0])),
            "",
        ]
    parts += [
        "Figure 6: energy per MAV (java: d·P(s) in MW·m; paper: E = P(s) d / s in kJ):",
        "",
        _md_table(en_rows, list(en_rows[0])),
        "",
    ]
    return parts, inside, total


_DIFFERENCES = """\
## Why the numbers differ from the paper's, and from the original program's

- **The m = 5 optimum (erratum).** The paper prints a maximum fractional gain of 1.1917
  for m = 5. Its own formula, (1 - p_m)/(1 - p) with
  p_m = 1 - sum_{i=ceil(m/2)}^{m} C(m,i) (1-p)^i p^(m-i), has its maximum 1.1978 at
  p = 0.27598 (found by root finding on the exact derivative); the printed value is an
  arithmetic slip, not a different model. Table 2 shows both.
- **Ties count as correct for even m.** With m even, m/2 votes against m/2 is a tie; the
  formula's sum starts at i = ceil(m/2) = m/2, so a tie counts as a correct decision. This
  is why even swarms look better than the odd swarm one larger in Figure 3 and Table 2
  (m = 4: gain 1.3796 at p = 0.46248, against 1.125 for m = 3). With a fair coin breaking
  ties (`decision.tie_break: random`) p_{2d} = p_{2d-1} exactly, and the even-m advantage
  disappears (column `gain_opt_fair`). The `paper` model sweeps here use optimistic ties,
  so they match the printed formula.
- **The original program's rule is plurality, not majority.** At a landmark of degree
  d >= 3 the Java MAVSIM swarm moves to the most voted neighbour, with ties broken at
  random; a value needs no ceil(m/2) quorum. A single MAV votes correctly with probability
  (1-p)(1-q) + pq/(d-1), so the swarm's accuracy is the plurality formula
  (`mavsim.theory.plurality_accuracy`), not 1 - p_m.
- **Per-MAV advice.** In the original each MAV draws its own advice (correct next hop with
  probability 1 - q, else a random other neighbour) and then follows it with probability
  1 - p: recognition and advice errors are two stages of one vote per landmark, not two
  separate votes, so the paper's segment error 1 - (1-p_m)(1-q_m) does not apply to it.
- **The round metric is diluted.** The original reports the fraction of all rounds (one
  street edge per round) whose move is the shortest-path next hop; rounds between
  landmarks cannot go wrong and count as correct. On street maps most rounds are between
  landmarks, so its round error is far below the per-decision error of the paper model,
  for the same p (left panels of Figure 5 against right panels).
- **Energy without division by s, of one MAV.** The original's energy is
  d (0.95 s^2 - 20.4 s + 130) summed over the edges flown at s = 5 m/s: a power P(s) in
  watts times a distance in metres, without the division by s that turns it into joules
  (E = P(s) d / s), reported for one MAV rather than the swarm. The left panels of
  Figure 6 plot that quantity (W·m) as the original did; the right panels plot the
  `paper` model's physical energy per MAV in joules (DiFranco 2016 power model), which
  also includes hovering during vote windows. Multiply by m for the swarm.
"""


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


def _pm(stat: Any, scale: float, fmt: str) -> str:
    return f"{stat.mean / scale:{fmt}} ± {stat.se / scale:{fmt}}"


def _comparison_tables(name: str, comps: Sequence[Any]) -> list[str]:
    """Per metric, an m x p table: published mean ± SE, simulated mean ± SE, z."""
    from mavsim import published

    lines: list[str] = []
    for metric, (_k, _col, label) in published.METRICS.items():
        scale, fmt = (1.0, ".5f") if metric == "accuracy" else (1e6, ".3f")
        unit = "" if metric == "accuracy" else ", MW·m"
        rows = []
        for m in M_VALUES:
            row: dict[str, Any] = {"m": m}
            for p in P_VALUES:
                c = next((c for c in comps if c.metric == metric and c.m == m and c.p == p), None)
                if c is None:
                    continue
                row[f"published p={p:g}"] = _pm(c.published, scale, fmt)
                row[f"mavsim p={p:g}"] = _pm(c.simulated, scale, fmt)
                row[f"z p={p:g}"] = f"{c.z:+.1f}"
            rows.append(row)
        lines += [f"{name}, {label}{unit}, mean ± SE:", "", _md_table(rows, list(rows[0])), ""]
    return lines


def _published_section(
    maps: Sequence[PaperMap],
    summaries: dict[tuple[str, str], pd.DataFrame],
    ties: dict[str, str],
    skipped: dict[str, str],
    smoke: bool,
    replications: int,
) -> list[str]:
    """Every published cell of the original beside mavsim's, with z scores and counts."""
    from mavsim import published

    lines = [
        "## The original's published runs, cell by cell",
        "",
        "The original Java MAVSIM's per-run results behind the paper's Figures 5 and 6 "
        "(100 runs per cell) ship with mavsim as `mavsim/data/published_v2.json`. Each "
        f"cell of the `mavsim-java` sweeps ({replications} replications) is set beside "
        "its published cell: z = (mavsim - published) / sqrt(SE_mavsim^2 + "
        "SE_published^2).",
        "",
        f"Origin of the table: {published.published_origin()}",
        "",
    ]
    every: list[Any] = []
    per_map: list[dict[str, Any]] = []
    for pmap in maps:
        comps = published.compare(pmap.name, summaries[("mavsim-java", pmap.name)])
        every += comps
        row: dict[str, Any] = {
            "map": pmap.name,
            "terrain": "original file" if pmap.source == "legacy" else "regenerated grid",
            "tie_break": ties[pmap.name],
        }
        for metric in published.METRICS:
            n = sum(1 for c in comps if c.metric == metric)
            row[f"{metric} |z|<=3"] = f"{published.count_within(comps, metric, 3)}/{n}"
            row[f"{metric} |z|<=4"] = f"{published.count_within(comps, metric, 4)}/{n}"
        per_map.append(row)
        lines += [f"### {pmap.name} ({row['terrain']}, tie_break {ties[pmap.name]})", ""]
        lines += _comparison_tables(pmap.name, comps)
    if skipped:
        lines += ["Maps skipped:", ""]
        lines += [f"- {name}: {why}" for name, why in skipped.items()]
        lines.append("")
    if smoke:
        lines += [
            f"**Smoke run** ({replications} replications per cell): the tables show that "
            "every step works, not that mavsim agrees with the original; no agreement is "
            "claimed (run without `--quick` for 200 replications per cell).",
            "",
        ]
        return lines
    lines += ["### Agreement counts", "", _md_table(per_map, list(per_map[0])), ""]
    for metric in published.METRICS:
        n = sum(1 for c in every if c.metric == metric)
        lines.append(
            f"- {metric}: {published.count_within(every, metric, 3)} of {n} cells within "
            f"|z| <= 3, {published.count_within(every, metric, 4)} of {n} within |z| <= 4."
        )
    lines += [
        "",
        "On the original's files the `mavsim-java` preset breaks vote ties in the "
        "original's HashMap order (`tie_break: legacy_hash`); elsewhere with a fair coin "
        "(`random`). The order is not neutral where 3-way ties are frequent (carleton, "
        "m = 3..7): see docs/compat.md.",
        "",
    ]
    return lines


def _saving_section(
    maps: Sequence[PaperMap], summaries: dict[tuple[str, str], pd.DataFrame], smoke: bool
) -> list[str]:
    """The paper's "about 35%" energy saving, from the published runs and from mavsim."""
    from mavsim import published

    table = published.published_cells()
    rows = []
    for pmap in maps:
        java = summaries[("mavsim-java", pmap.name)]
        for p in P_VALUES:
            row: dict[str, Any] = {"map": pmap.name, "p = q": f"{p:g}"}
            pub = {m: table[(pmap.name, p, m)]["energy"] for m in M_VALUES}
            m_b, save, se = published.energy_saving(pub, M_VALUES)
            row["published: best m"] = m_b
            row["published saving"] = f"{100 * save:.1f}% ± {100 * se:.1f}"
            sim = {
                int(r["swarm_size"]): published._simulated_stat(r, "energy_wm_per_mav")
                for _, r in java[np.isclose(java["recognition_error"], p)].iterrows()
            }
            m_b, save, se = published.energy_saving(sim, M_VALUES)
            row["mavsim: best m"] = m_b
            row["mavsim saving"] = f"{100 * save:.1f}% ± {100 * se:.1f}"
            rows.append(row)
    lines = [
        '## The paper\'s "about 35%" energy saving',
        "",
        "The paper says a swarm saves about 35% of the energy of a single MAV. Below, the "
        "largest saving 1 - E(m)/E(1) over m in {3, ..., 30} of the per-MAV energy "
        "(± SE, delta method), from the published runs and from mavsim's `mavsim-java` "
        f"sweeps. {_published_saving_summary()}",
        "",
        _md_table(rows, list(rows[0])),
        "",
    ]
    if smoke:
        lines += ["(Smoke run: the mavsim column is not evidence either way.)", ""]
    return lines


def _published_saving_summary() -> str:
    """The largest saving of the published runs, and the smallest map's, in one sentence."""
    from mavsim import published

    table = published.published_cells()
    best: dict[str, tuple[float, float, float, int]] = {}
    for name in MAPS:
        for p in P_VALUES:
            energy = {m: table[(name, p, m)]["energy"] for m in M_VALUES}
            m, save, se = published.energy_saving(energy, M_VALUES)
            if name not in best or save > best[name][0]:
                best[name] = (save, se, p, m)
    top = max(best, key=lambda n: best[n][0])
    low = min(best, key=lambda n: best[n][0])
    s_t, _se, p_t, m_t = best[top]
    s_l, se_l, p_l, _m = best[low]
    verdict = "short of" if s_t < 0.35 else "reaching"
    return (
        f"Over all five maps the published runs save at most {100 * s_t:.0f}% ({top}, "
        f"p = {p_t:g}, m = {m_t}), {verdict} 35%, and on {low} at most {100 * s_l:.1f}% "
        f"(p = {p_l:g}; {s_l / se_l:.1f} SE from no saving at all)."
    )


def _recovery_section(
    maps: Sequence[PaperMap], summaries: dict[tuple[str, str], pd.DataFrame]
) -> list[str]:
    """Energy per MAV of the paper model under abort and under reroute."""
    rows = []
    for pmap in maps:
        ab = summaries[("paper", pmap.name)]
        rr = summaries[("paper-reroute", pmap.name)]
        for p in P_VALUES:
            row: dict[str, Any] = {"map": pmap.name, "p = q": f"{p:g}"}
            for m in (1, 5, 30):
                a = ab[(ab["swarm_size"] == m) & np.isclose(ab["recognition_error"], p)]
                r = rr[(rr["swarm_size"] == m) & np.isclose(rr["recognition_error"], p)]
                if a.empty or r.empty:
                    continue
                row[f"abort m={m} (kJ)"] = f"{float(a['energy_j_per_mav'].iloc[0]) / 1e3:.1f}"
                row[f"reroute m={m} (kJ)"] = f"{float(r['energy_j_per_mav'].iloc[0]) / 1e3:.1f}"
            rows.append(row)
    return [
        "## The paper model's energy: abort against reroute",
        "",
        "Under `on_error: abort` a group that decides wrongly stops where it is, so a "
        "single MAV (which errs often) flies a short part of the plan and spends little: "
        "the energy per MAV grows with m because more MAVs keep flying, which says "
        "nothing about a saving. Under `reroute` every MAV flies the whole mission: a "
        "wrong decision costs a detour (a new shortest landmark path toward the target), "
        "never an abandoned plan, and each MAV flies on until it believes it is at the "
        "target (it succeeds if it truly is). The energy per MAV is then the cost of one "
        "mission flown to its end, and it falls with m: fewer wrong decisions, fewer "
        "detours. That is the comparison the paper's claim needs; the right panel of "
        "Figure 6 plots it.",
        "",
        _md_table(rows, list(rows[0])),
        "",
    ]


def _erratum_section() -> list[str]:
    d = m5_derivative()
    return [
        "## The m = 5 derivative (sign slip)",
        "",
        "For m = 5 with ties counted correct the gain is the polynomial "
        "g(p) = 1 + p + p^2 - 9p^3 + 6p^4, whose derivative is "
        "g'(p) = 1 + 2p - 27p^2 + 24p^3 = (p - 1)(24p^2 - 3p - 1) (remainder of the "
        f"division: {max(abs(c) for c in d['remainder']):.1g}). The paper prints the "
        "quadratic factor as 24p^2 - 3p + 1, which has no real root (discriminant "
        f"{d['printed_discriminant']:g}), yet quotes the root of 24p^2 - 3p - 1: "
        f"p = (3 + sqrt(105))/48 = {d['root_closed_form']:.5f} (the root of g' found "
        f"numerically: {d['root']:.5f}). The sign of the constant term slipped; the root, "
        "and Table 2's optimum, are right.",
        "",
    ]


def _header(
    *,
    smoke: bool,
    quick: bool,
    replications: int,
    maps: Sequence[PaperMap],
    skipped: dict[str, str],
    shared: Path | None,
    wall_s: float,
    reps_run: int,
    reps_total: int,
    seed: int = SEED,
) -> list[str]:
    from mavsim import __version__

    mode = "quick run (`--quick`)" if quick else "smoke run" if smoke else "full run"
    lines = [
        "# mavsim: the paper reproduced",
        "",
    ]
    if smoke:
        lines += [
            f"> **Smoke run** ({replications} replications per cell): every artefact is "
            "produced from real sweeps, but too few replications to claim agreement with "
            "the paper or the original; the counts of agreement are left out.",
            "",
        ]
    lines += [
        "Barbeau, Garcia-Alfaro, Kranakis and Santos, *GPS-Free, Error Tolerant Path "
        "Planning for Swarms of Micro Aerial Vehicles with Quality Amplification*, "
        "Sensors 21(14):4731, 2021.",
        "",
        f"- mavsim {__version__}; {mode}; {replications} replications per cell; root seed "
        f"{seed}" + (" (the bundled scenarios')." if seed == SEED else "."),
        f"- {reps_total} replications in all; {reps_run} simulated by this run in "
        f"{wall_s:.0f} s, the others read back from the sweep folders in `sweeps*/`.",
        "- Maps: "
        + ", ".join(f"{m.name} ({m.source})" for m in maps)
        + (
            "; original Java MAVSIM files from the shared reference data."
            if shared
            else "; the shared reference data was not found, so only the regenerated grids ran."
        ),
    ]
    if skipped:
        lines.append("- Skipped: " + "; ".join(f"{n} ({why})" for n, why in skipped.items()))
    lines += [
        f"- Swarm sizes m in {{{', '.join(map(str, M_VALUES))}}}, p = q in "
        f"{{{', '.join(f'{p:g}' for p in P_VALUES)}}}.",
        "",
    ]
    return lines


def _report(
    out: Path,
    *,
    quick: bool,
    replications: int,
    maps: Sequence[PaperMap],
    skipped: dict[str, str],
    ties: dict[str, str],
    shared: Path | None,
    gain_rows: Sequence[dict[str, Any]],
    opt_rows: Sequence[dict[str, Any]],
    summaries: dict[tuple[str, str], pd.DataFrame],
    segments: dict[str, int],
    figures: Sequence[Path],
    wall_s: float,
    reps_run: int,
    reps_total: int,
    seed: int = SEED,
) -> str:
    smoke = quick or replications < SMOKE_BELOW
    lines = _header(
        smoke=smoke,
        quick=quick,
        replications=replications,
        maps=maps,
        skipped=skipped,
        shared=shared,
        wall_s=wall_s,
        reps_run=reps_run,
        reps_total=reps_total,
        seed=seed,
    )
    lines += [
        "## Table 1: fractional gain (1 - p_m)/(1 - p), m = 2..7 (closed form)",
        "",
        "Ties count as correct (the paper's formula). The paper's printed entries of this "
        "table are not quoted here (only values known for certain are). The same numbers come "
        "from `mavsim theory --m 2-7 --p ...`; `tables/gain.csv` holds them unrounded.",
        "",
        _md_table(gain_rows, list(gain_rows[0])),
        "",
        "## Table 2: the optimum of the gain, m = 2..21",
        "",
        "`p_opt` maximises (1 - p_m)/(1 - p) on (0, 1/2] (root of the exact derivative); "
        "`gain_opt_fair` is the optimum with fair-coin ties. `paper` is the printed value "
        "where this report knows it for certain, `difference` = mavsim - paper.",
        "",
    ]
    opt_show = []
    for r in opt_rows:
        row = dict(r)
        pv = row.pop("paper_gain")
        row["paper"] = pv
        row["difference"] = (row["gain_opt"] - pv) if pv is not None else None
        opt_show.append(row)
    lines += [
        _md_table(opt_show, list(opt_show[0])),
        "",
        "m = 2 with optimistic ties has gain 1 + p, maximal at the boundary p = 1/2; "
        "with fair ties m = 2 gains nothing (its optimum is undefined, shown as -).",
        "",
        *_erratum_section(),
        "## Figures",
        "",
    ]
    for f in figures:
        lines.append(f"- [{f.name}](figures/{f.name})")
    lines += [
        "",
        "Figure 3 is `figures/figure3.png`: the gain for m = 2..21 as in the paper, odd and "
        "even m in two panels, each optimum marked. In Figures 5 and 6 the left panels are "
        "the `mavsim-java` model (the original program's semantics: synchronous rounds, "
        "plurality of per-MAV votes, a tour of all landmarks; round error = 1 - round "
        "accuracy), with the published means of the original's runs as hollow diamonds "
        "(95% error bars) in the colour of the simulated curve of the same p. The other "
        "panels are the `paper` model (majority votes, Algorithms 1-2; binary "
        "alternatives, ideal radio; segment error = advice or recognition decision wrong, "
        "the closed form 1 - (1 - p_m)(1 - q_m) dashed), with `abort` on error, and in "
        "Figure 6 also with `reroute`. Bands are 95% intervals (Wilson for rates, normal "
        "for means). Each cell draws its own plans (its own seed), which adds plan-length "
        "noise from cell to cell. The paper model's error tables are identical on maps "
        "with the same plan length: a cell's seed depends only on the root seed and the "
        "cell's values, and with binary alternatives no draw depends on the map (common "
        "random numbers); only the plans' geometry, hence the energy, differs.",
        "",
    ]
    lines += _published_section(maps, summaries, ties, skipped, smoke, replications)
    agree = agree_total = 0
    lines += ["## Tables of Figures 5 and 6, map by map", ""]
    for pmap in maps:
        java = summaries.get(("mavsim-java", pmap.name))
        paper = summaries[("paper", pmap.name)]
        parts, inside, total = _map_tables(java, paper)
        agree += inside
        agree_total += total
        lines += [
            f"### {pmap.name} ({pmap.source}; paper model plans of k = {segments[pmap.name]} "
            "segments)",
            "",
            *parts,
        ]
    if agree_total and not smoke:
        lines += [
            "## Agreement of the paper model with its closed form",
            "",
            f"In {agree} of {agree_total} cells ({100 * agree / agree_total:.0f}%) the "
            "closed-form segment error lies inside the simulated 95% interval (about 95% "
            "is expected by chance alone).",
            "",
        ]
    lines += _saving_section(maps, summaries, smoke)
    lines += _recovery_section(maps, summaries)
    lines.append(_DIFFERENCES)
    return "\n".join(lines)


def reproduce(
    out_dir: str | os.PathLike[str],
    *,
    quick: bool = False,
    replications: int | None = None,
    maps: Sequence[str] | None = None,
    workers: int | None = None,
    log: Callable[[str], None] | None = None,
    seed: int = SEED,
) -> PaperResult:
    """Regenerate the paper's tables and figures and write ``REPORT.md`` into `out_dir`.

    Parameters
    ----------
    out_dir : path-like
        Output folder (created); sweeps already in it are resumed.
    quick : bool
        Fewer replications (:data:`QUICK_REPLICATIONS`) and maps (:data:`QUICK_MAPS`).
    replications : int, optional
        Replications per cell (overrides the default of the mode).
    maps : sequence of str, optional
        Maps to sweep (default: all of :data:`MAPS` that are available).
    workers : int, optional
        Worker processes of each sweep (default: all cores).
    log : callable, optional
        Called with one line per step (the CLI prints them on stderr).
    seed : int
        Root seed of every sweep (default :data:`SEED`, the bundled scenarios'); another
        seed sweeps into folders of its own.

    Returns
    -------
    PaperResult
    """
    from mavsim import plot

    t0 = time.perf_counter()
    say = log or (lambda _msg: None)
    out = Path(out_dir)
    default = QUICK_REPLICATIONS if quick else REPLICATIONS
    reps = int(default if replications is None else replications)  # 0 is an error, not unset
    if reps < 1:
        raise InputError(f"replications: {reps}; give at least 1")
    shared = shared_data_dir()
    chosen = paper_maps(shared, maps or (QUICK_MAPS if quick else MAPS))
    if not chosen:
        raise InputError(
            "paper: none of the maps asked for is available; the street maps need the "
            "shared reference data (set MAVSIM_SHARED_DATA)"
        )
    result = PaperResult(out_dir=out, report=out / "REPORT.md")
    tables, figures = out / "tables", out / "figures"

    say("theory tables and Figure 3")
    gain_rows = gain_table()
    opt_rows = optimum_table()
    result.tables += [
        _write_csv(gain_rows, tables / "gain.csv"),
        _write_csv(opt_rows, tables / "optimum.csv"),
    ]
    result.figures.append(plot.save_figure(plot.gain_figure(FIGURE3_M), figures / "figure3.png"))

    sweeps = out / ("sweeps-quick" if quick else "sweeps") / f"r{reps}"
    if seed != SEED:  # resumed sweeps must have been run with the same seed
        sweeps = sweeps.with_name(f"r{reps}-seed{seed}")
    segments: dict[str, int] = {}
    ties: dict[str, str] = {}
    counts: dict[str, int] = {}
    for pmap in chosen:
        k = _paper_segments(pmap, seed)
        segments[pmap.name] = k
        cells = len(M_VALUES) * len(P_VALUES)
        ties[pmap.name] = _java_scenario(pmap, P_VALUES[0], reps, seed).decision.tie_break
        say(f"{pmap.name}: mavsim-java model ({ties[pmap.name]} ties), {cells} cells x {reps}")
        java = _sweep_over_m(
            functools.partial(_java_scenario, pmap, replications=reps, seed=seed),
            sweeps / f"java-{pmap.name}",
            reps,
            M_VALUES,
            P_VALUES,
            workers,
            counts,
        )
        say(f"{pmap.name}: paper model (k = {k}), {cells} cells x {reps}")
        paper = _sweep_over_m(
            functools.partial(_paper_scenario, pmap, replications=reps, segments=k, seed=seed),
            sweeps / f"paper-{pmap.name}",
            reps,
            M_VALUES,
            P_VALUES,
            workers,
            counts,
        )
        say(f"{pmap.name}: paper model with reroute (k = {k}), {cells} cells x {reps}")
        reroute = _sweep_over_m(
            functools.partial(
                _paper_scenario,
                pmap,
                replications=reps,
                segments=k,
                on_error="reroute",
                seed=seed,
            ),
            sweeps / f"paper-reroute-{pmap.name}",
            reps,
            M_VALUES,
            P_VALUES,
            workers,
            counts,
        )
        paper["segments"] = reroute["segments"] = k
        result.summaries[("mavsim-java", pmap.name)] = java
        result.summaries[("paper", pmap.name)] = paper
        result.summaries[("paper-reroute", pmap.name)] = reroute
        result.figures.append(_figure5(java, paper, pmap, figures / f"figure5-{pmap.name}.png"))
        result.figures.append(
            _figure6(java, paper, reroute, pmap, figures / f"figure6-{pmap.name}.png")
        )
        for model, df in (("java", java), ("paper", paper), ("paper-reroute", reroute)):
            path = tables / f"sweep-{model}-{pmap.name}.csv"
            df.to_csv(path, index=False)
            result.tables.append(path)

    result.wall_s = time.perf_counter() - t0
    result.replications_run = counts.get("run", 0)
    result.replications_total = counts.get("total", 0)
    text = _report(
        out,
        quick=quick,
        replications=reps,
        maps=chosen,
        skipped=skipped_maps(shared, maps or (QUICK_MAPS if quick else MAPS)),
        ties=ties,
        shared=shared,
        gain_rows=gain_rows,
        opt_rows=opt_rows,
        summaries=result.summaries,
        segments=segments,
        figures=result.figures,
        wall_s=result.wall_s,
        reps_run=result.replications_run,
        reps_total=result.replications_total,
        seed=seed,
    )
    tmp = result.report.with_suffix(".md.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, result.report)
    say(f"wrote {result.report}")
    return result
