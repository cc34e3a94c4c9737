"""``REPORT.md`` of the reproduction: the tables, the published cells, the differences.

Every number the report computes (closed forms, sweep summaries, z scores, counts,
savings, timings) is printed by the one formatter, :mod:`mavsim.fmt`, with the digits of
its metric as ``mavsim run`` and ``mavsim sweep`` print them: rates and gains to 4
significant digits, energies as quantities (scaled to kJ or MW·m first), counts with
thousands separators, the given p, m and seed as given. A percentage keeps the digits of
the rate it scales. The fixed prose of the differences quotes the paper's printed values
as the paper prints them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from mavsim.fmt import Kind, format_interval, format_metric, format_number, metric_kind
from mavsim.paper.maps import M_VALUES, MAPS, P_VALUES, REPLICATIONS, SEED, PaperMap
from mavsim.paper.tables import m5_derivative

if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence
    from pathlib import Path

    import pandas as pd

#: Fewer replications than this make a smoke run: its z scores are no evidence either way,
#: so the report claims no agreement.
SMOKE_BELOW = 50


@dataclass(frozen=True)
class ReportInputs:
    """Everything ``REPORT.md`` states: the run's options, its maps, tables and sweeps.

    Attributes
    ----------
    quick : bool
        ``--quick`` was given.
    replications : int
        Replications per cell.
    maps : sequence of PaperMap
        The maps swept.
    skipped : dict
        Map name -> why it was left out.
    ties : dict
        Map name -> the ``mavsim-java`` sweeps' ``decision.tie_break``.
    shared : Path or None
        The shared reference data folder, if found.
    gain_rows, opt_rows : sequence of dict
        :func:`mavsim.paper.gain_table` and :func:`mavsim.paper.optimum_table`.
    summaries : dict
        ``(model, map) -> DataFrame`` of the sweeps (``mavsim-java``, ``paper``,
        ``paper-reroute``).
    segments : dict
        Map name -> the ``paper`` model's plan length k.
    figures : sequence of Path
        The figure files.
    wall_s : float
        Wall time of the run (s).
    reps_run, reps_total : int
        Replications simulated by this run, and in all (resumed sweeps included).
    seed : int
        Root seed of every sweep.
    """

    quick: bool
    replications: int
    maps: Sequence[PaperMap]
    skipped: Mapping[str, str]
    ties: Mapping[str, str]
    shared: Path | None
    gain_rows: Sequence[dict[str, Any]]
    opt_rows: Sequence[dict[str, Any]]
    summaries: Mapping[tuple[str, str], pd.DataFrame]
    segments: Mapping[str, int]
    figures: Sequence[Path]
    wall_s: float
    reps_run: int
    reps_total: int
    seed: int = SEED

    @property
    def smoke(self) -> bool:
        """Too few replications (or ``--quick``) to claim agreement either way."""
        return self.quick or self.replications < SMOKE_BELOW


# --------------------------------------------------------------- numbers and tables
def _given(value: Any) -> str:
    """A value the reproduction was given (p, m, k, a seed), as given."""
    return format_number(value, "param")


def _count(value: Any) -> str:
    return format_number(value, "count")


def _percent(fraction: float) -> str:
    """A fraction as a percentage, with the digits of the rate it scales."""
    return format_number(100.0 * fraction, "rate") + "%"


def md_table(
    rows: Sequence[Mapping[str, Any]],
    columns: Sequence[str],
    kinds: Mapping[str, Kind] | None = None,
) -> str:
    """Rows as a Markdown table; numbers formatted by :func:`mavsim.fmt.format_number`.

    Parameters
    ----------
    rows : sequence of mappings
        Column -> value; strings are shown as they are (cells formatted already).
    columns : sequence of str
        The columns, also the headers.
    kinds : mapping, optional
        Kinds that override :func:`mavsim.fmt.metric_kind` of a column's name.
    """
    chosen = dict(kinds or {})

    def cell(column: str, value: Any) -> str:
        return format_number(value, chosen.get(column) or metric_kind(column))

    head = "| " + " | ".join(columns) + " |"
    rule = "|" + "|".join("---:" for _ in columns) + "|"
    body = ["| " + " | ".join(cell(c, r.get(c)) for c in columns) + " |" for r in rows]
    return "\n".join([head, rule, *body])


def _ci(metric: str, value: float, lo: float, hi: float) -> str:
    """``value [lo, hi]`` in the digits of `metric`; ``-`` if the value is unknown."""
    if not math.isfinite(value):
        return "-"
    interval = format_interval(metric, lo, hi)
    return f"{format_metric(metric, value)} {interval}".rstrip()


def _pm(stat: Any, scale: float, kind: Kind) -> str:
    """``mean ± SE`` of a :class:`mavsim.published.Stat`, divided by `scale`."""
    return f"{format_number(stat.mean / scale, kind)} ± {format_number(stat.se / scale, kind)}"


# ---------------------------------------------------------------------- map tables
def _cell(frame: pd.DataFrame, m: Any, p: Any) -> pd.Series:
    return frame[(frame["swarm_size"] == m) & (frame["recognition_error"] == p)].iloc[0]


def map_tables(java: pd.DataFrame | None, paper: pd.DataFrame) -> tuple[list[str], int, int]:
    """Markdown tables of Figures 5 and 6 for one map; theory agreement counts."""
    ps = sorted(paper["recognition_error"].unique())
    err_p, err_j, en_rows = [], [], []
    inside = total = 0
    for m in sorted(paper["swarm_size"].unique()):
        ep: dict[str, Any] = {"m": int(m)}
        ej: dict[str, Any] = {"m": int(m)}
        en: dict[str, Any] = {"m": int(m)}
        for p in ps:
            pr = _cell(paper, m, p)
            th = float(pr["segment_error_theory"])
            lo, hi = float(pr["segment_error_lo"]), float(pr["segment_error_hi"])
            text = _ci("segment_error", float(pr["segment_error"]), lo, hi)
            if math.isfinite(th):
                total += 1
                inside += int(lo - 1e-12 <= th <= hi + 1e-12)
                text += f" ({format_metric('segment_error_theory', th)})"
            ep[f"p = q = {_given(p)}"] = text
            kj = float(pr["energy_j_per_mav"]) / 1e3
            en[f"paper p={_given(p)} (kJ)"] = format_number(kj, "quantity")
            if java is not None:
                _java_cells(ej, en, _cell(java, m, p), p)
        err_p.append(ep)
        err_j.append(ej)
        en_rows.append(en)
    parts = [
        "Figure 5, paper model: segment error, simulated [95% interval] (closed form):",
        "",
        md_table(err_p, list(err_p[0])),
        "",
    ]
    if java is not None:
        parts += [
            "Figure 5, mavsim-java model: round error 1 - round accuracy [95% interval], "
            "and the error of the landmark rounds alone (the votes; every other round "
            "follows the shortest path and cannot err, which dilutes the round metric):",
            "",
            md_table(err_j, list(err_j[0])),
            "",
        ]
    parts += [
        "Figure 6: energy per MAV (java: d·P(s) in MW·m; paper: E = P(s) d / s in kJ):",
        "",
        md_table(en_rows, list(en_rows[0])),
        "",
    ]
    return parts, inside, total


def _java_cells(err: dict[str, Any], energy: dict[str, Any], jr: pd.Series, p: float) -> None:
    """The ``mavsim-java`` cells of one (m, p): round error, landmark error, energy."""
    err[f"p = q = {_given(p)}"] = _ci(
        "round_error",
        1.0 - float(jr["round_accuracy"]),
        max(0.0, 1.0 - float(jr["round_accuracy_hi"])),
        min(1.0, 1.0 - float(jr["round_accuracy_lo"])),
    )
    # the java engine counts its landmark votes as advice decisions
    lm = float(jr["advice_decision_error"])
    err[f"at landmarks, p = {_given(p)}"] = format_metric("advice_decision_error", lm)
    mwm = float(jr["energy_wm_per_mav"]) / 1e6
    energy[f"java p={_given(p)} (MW·m)"] = format_number(mwm, "quantity")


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


# ------------------------------------------------------------- the published runs
def _comparison_tables(name: str, comps: Sequence[Any]) -> list[str]:
    """Per metric, an m x p table: published mean ± SE, simulated mean ± SE, z."""
    from mavsim import published

    lines: list[str] = []
    for metric, (_k, _col, label) in published.METRICS.items():
        # accuracy is a rate; the original's energy a quantity, shown in MW·m
        kind: Kind = "rate" if metric == "accuracy" else "quantity"
        scale = 1.0 if metric == "accuracy" else 1e6
        unit = "" if metric == "accuracy" else ", MW·m"
        rows = []
        for m in M_VALUES:
            row: dict[str, Any] = {"m": m}
            for p in P_VALUES:
                c = next((c for c in comps if c.metric == metric and c.m == m and c.p == p), None)
                if c is None:
                    continue
                row[f"published p={_given(p)}"] = _pm(c.published, scale, kind)
                row[f"mavsim p={_given(p)}"] = _pm(c.simulated, scale, kind)
                row[f"z p={_given(p)}"] = format_number(c.z, "rate")
            rows.append(row)
        lines += [f"{name}, {label}{unit}, mean ± SE:", "", md_table(rows, list(rows[0])), ""]
    return lines


def _agreement_row(pmap: PaperMap, tie: str, comps: Sequence[Any]) -> dict[str, Any]:
    """One map's row of the agreement counts: cells within |z| <= 3 and <= 4, per metric."""
    from mavsim import published

    row: dict[str, Any] = {
        "map": pmap.name,
        "terrain": "original file" if pmap.source == "legacy" else "regenerated grid",
        "tie_break": tie,
    }
    for metric in published.METRICS:
        n = _count(sum(1 for c in comps if c.metric == metric))
        row[f"{metric} |z|<=3"] = f"{_count(published.count_within(comps, metric, 3))}/{n}"
        row[f"{metric} |z|<=4"] = f"{_count(published.count_within(comps, metric, 4))}/{n}"
    return row


def _published_section(inp: ReportInputs) -> list[str]:
    """Every published cell of the original beside mavsim's, with z scores and counts."""
    from mavsim import published

    lines = [
        "## The original's published runs, cell by cell",
        "",
        "The original Java MAVSIM's per-run results behind the paper's Figures 5 and 6 "
        "(100 runs per cell) ship with mavsim as `mavsim/data/published_v2.json`. Each "
        f"cell of the `mavsim-java` sweeps ({_count(inp.replications)} replications) is "
        "set beside its published cell: z = (mavsim - published) / sqrt(SE_mavsim^2 + "
        "SE_published^2).",
        "",
        f"Origin of the table: {published.published_origin()}",
        "",
    ]
    every: list[Any] = []
    per_map: list[dict[str, Any]] = []
    for pmap in inp.maps:
        comps = published.compare(pmap.name, inp.summaries[("mavsim-java", pmap.name)])
        every += comps
        row = _agreement_row(pmap, inp.ties[pmap.name], comps)
        per_map.append(row)
        lines += [f"### {pmap.name} ({row['terrain']}, tie_break {inp.ties[pmap.name]})", ""]
        lines += _comparison_tables(pmap.name, comps)
    if inp.skipped:
        lines += ["Maps skipped:", ""]
        lines += [f"- {name}: {why}" for name, why in inp.skipped.items()]
        lines.append("")
    if inp.smoke:
        lines += [
            f"**Smoke run** ({_count(inp.replications)} replications per cell): the tables "
            "show that every step works, not that mavsim agrees with the original; no "
            f"agreement is claimed (run without `--quick` for {_count(REPLICATIONS)} "
            "replications per cell).",
            "",
        ]
        return lines
    lines += ["### Agreement counts", "", md_table(per_map, list(per_map[0])), ""]
    for metric in published.METRICS:
        n = _count(sum(1 for c in every if c.metric == metric))
        within3 = _count(published.count_within(every, metric, 3))
        within4 = _count(published.count_within(every, metric, 4))
        lines.append(
            f"- {metric}: {within3} of {n} cells within |z| <= 3, {within4} of {n} within "
            "|z| <= 4."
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


# ------------------------------------------------------------------------ energy
def _saving(fraction: float, se: float) -> str:
    """A saving and its standard error, in percent."""
    return f"{_percent(fraction)} ± {format_number(100.0 * se, 'rate')}"


def _saving_section(inp: ReportInputs) -> list[str]:
    """The paper's "about 35%" energy saving, from the published runs and from mavsim."""
    from mavsim import published

    table = published.published_cells()
    rows = []
    for pmap in inp.maps:
        java = inp.summaries[("mavsim-java", pmap.name)]
        for p in P_VALUES:
            row: dict[str, Any] = {"map": pmap.name, "p = q": _given(p)}
            pub = {m: table[(pmap.name, p, m)]["energy"] for m in M_VALUES}
            m_b, save, se = published.energy_saving(pub, M_VALUES)
            row["published: best m"] = _given(m_b)
            row["published saving"] = _saving(save, se)
            sim = {
                int(r["swarm_size"]): published._simulated_stat(r, "energy_wm_per_mav")
                for _, r in java[np.isclose(java["recognition_error"], p)].iterrows()
            }
            m_b, save, se = published.energy_saving(sim, M_VALUES)
            row["mavsim: best m"] = _given(m_b)
            row["mavsim saving"] = _saving(save, se)
            rows.append(row)
    lines = [
        '## The paper\'s "about 35%" energy saving',
        "",
        "The paper says a swarm saves about 35% of the energy of a single MAV. Below, the "
        "largest saving 1 - E(m)/E(1) over m in {3, ..., 30} of the per-MAV energy "
        "(± SE, delta method), from the published runs and from mavsim's `mavsim-java` "
        f"sweeps. {_published_saving_summary()}",
        "",
        md_table(rows, list(rows[0])),
        "",
    ]
    if inp.smoke:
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
        f"Over all five maps the published runs save at most {_percent(s_t)} ({top}, "
        f"p = {_given(p_t)}, m = {_given(m_t)}), {verdict} 35%, and on {low} at most "
        f"{_percent(s_l)} (p = {_given(p_l)}; {format_number(s_l / se_l, 'rate')} SE from "
        "no saving at all)."
    )


def _kj(frame: pd.DataFrame) -> str:
    """The first row's energy per MAV, in kJ."""
    return format_number(float(frame["energy_j_per_mav"].iloc[0]) / 1e3, "quantity")


def _recovery_section(inp: ReportInputs) -> list[str]:
    """Energy per MAV of the paper model under abort and under reroute."""
    rows = []
    for pmap in inp.maps:
        ab = inp.summaries[("paper", pmap.name)]
        rr = inp.summaries[("paper-reroute", pmap.name)]
        for p in P_VALUES:
            row: dict[str, Any] = {"map": pmap.name, "p = q": _given(p)}
            for m in (1, 5, 30):
                a = ab[(ab["swarm_size"] == m) & np.isclose(ab["recognition_error"], p)]
                r = rr[(rr["swarm_size"] == m) & np.isclose(rr["recognition_error"], p)]
                if a.empty or r.empty:
                    continue
                row[f"abort m={m} (kJ)"] = _kj(a)
                row[f"reroute m={m} (kJ)"] = _kj(r)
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
        md_table(rows, list(rows[0])),
        "",
    ]


# ------------------------------------------------------------------ the closed forms
def _erratum_section() -> list[str]:
    d = m5_derivative()
    remainder = max(abs(c) for c in d["remainder"])
    root, root_closed = (
        format_metric("p_opt", d["root"]),
        format_metric("p_opt", d["root_closed_form"]),
    )
    return [
        "## The m = 5 derivative (sign slip)",
        "",
        "For m = 5 with ties counted correct the gain is the polynomial "
        "g(p) = 1 + p + p^2 - 9p^3 + 6p^4, whose derivative is "
        "g'(p) = 1 + 2p - 27p^2 + 24p^3 = (p - 1)(24p^2 - 3p - 1) (remainder of the "
        f"division: {format_number(remainder, 'rate')}). The paper prints the "
        "quadratic factor as 24p^2 - 3p + 1, which has no real root (discriminant "
        f"{format_number(d['printed_discriminant'], 'rate')}), yet quotes the root of "
        f"24p^2 - 3p - 1: p = (3 + sqrt(105))/48 = {root_closed} (the root of g' found "
        f"numerically: {root}). The sign "
        "of the constant term slipped; the root, and Table 2's optimum, are right.",
        "",
    ]


def _theory_tables(inp: ReportInputs) -> list[str]:
    """Tables 1 and 2 (closed forms), the m = 5 erratum."""
    opt_show = []
    for r in inp.opt_rows:
        row = dict(r)
        pv = row.pop("paper_gain")
        row["paper"] = pv
        row["difference"] = (row["gain_opt"] - pv) if pv is not None else None
        opt_show.append(row)
    return [
        "## Table 1: fractional gain (1 - p_m)/(1 - p), m = 2..7 (closed form)",
        "",
        "Ties count as correct (the paper's formula). The paper's printed entries of this "
        "table are not quoted here (only values known for certain are). The same numbers come "
        "from `mavsim theory --m 2-7 --p ...`; `tables/gain.csv` holds them unrounded.",
        "",
        md_table(inp.gain_rows, list(inp.gain_rows[0])),
        "",
        "## Table 2: the optimum of the gain, m = 2..21",
        "",
        "`p_opt` maximises (1 - p_m)/(1 - p) on (0, 1/2] (root of the exact derivative); "
        "`gain_opt_fair` is the optimum with fair-coin ties. `paper` is the printed value "
        "where this report knows it for certain, `difference` = mavsim - paper.",
        "",
        md_table(opt_show, list(opt_show[0])),
        "",
        "m = 2 with optimistic ties has gain 1 + p, maximal at the boundary p = 1/2; "
        "with fair ties m = 2 gains nothing (its optimum is undefined, shown as -).",
        "",
        *_erratum_section(),
    ]


# ---------------------------------------------------------------------- the report
def _header(inp: ReportInputs) -> list[str]:
    from mavsim import __version__

    mode = "quick run (`--quick`)" if inp.quick else "smoke run" if inp.smoke else "full run"
    reps = _count(inp.replications)
    lines = [
        "# mavsim: the paper reproduced",
        "",
    ]
    if inp.smoke:
        lines += [
            f"> **Smoke run** ({reps} replications per cell): every artefact is "
            "produced from real sweeps, but too few replications to claim agreement with "
            "the paper or the original; the counts of agreement are left out.",
            "",
        ]
    lines += [
        "Barbeau, Garcia-Alfaro, Kranakis and Santos, *GPS-Free, Error Tolerant Path "
        "Planning for Swarms of Micro Aerial Vehicles with Quality Amplification*, "
        "Sensors 21(14):4731, 2021.",
        "",
        f"- mavsim {__version__}; {mode}; {reps} replications per cell; root seed "
        f"{_given(inp.seed)}" + (" (the bundled scenarios')." if inp.seed == SEED else "."),
        f"- {_count(inp.reps_total)} replications in all; {_count(inp.reps_run)} simulated "
        f"by this run in {format_metric('wall_s', inp.wall_s)} s, the others read back from "
        "the sweep folders in `sweeps*/`.",
        "- Maps: "
        + ", ".join(f"{m.name} ({m.source})" for m in inp.maps)
        + (
            "; original Java MAVSIM files from the shared reference data."
            if inp.shared
            else "; the shared reference data was not found, so only the regenerated grids ran."
        ),
    ]
    if inp.skipped:
        lines.append("- Skipped: " + "; ".join(f"{n} ({why})" for n, why in inp.skipped.items()))
    lines += [
        f"- Swarm sizes m in {{{', '.join(_given(m) for m in M_VALUES)}}}, p = q in "
        f"{{{', '.join(_given(p) for p in P_VALUES)}}}.",
        "",
    ]
    return lines


_FIGURES_TEXT = (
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
    "random numbers); only the plans' geometry, hence the energy, differs."
)


def _maps_section(inp: ReportInputs) -> list[str]:
    """The tables of Figures 5 and 6 of every map, and the closed form's agreement."""
    agree = agree_total = 0
    lines = ["## Tables of Figures 5 and 6, map by map", ""]
    for pmap in inp.maps:
        java = inp.summaries.get(("mavsim-java", pmap.name))
        parts, inside, total = map_tables(java, inp.summaries[("paper", pmap.name)])
        agree += inside
        agree_total += total
        lines += [
            f"### {pmap.name} ({pmap.source}; paper model plans of k = "
            f"{_given(inp.segments[pmap.name])} segments)",
            "",
            *parts,
        ]
    if agree_total and not inp.smoke:
        lines += [
            "## Agreement of the paper model with its closed form",
            "",
            f"In {_count(agree)} of {_count(agree_total)} cells "
            f"({_percent(agree / agree_total)}) the closed-form segment error lies inside "
            "the simulated 95% interval (about 95% is expected by chance alone).",
            "",
        ]
    return lines


def render_report(inp: ReportInputs) -> str:
    """The text of ``REPORT.md``."""
    lines = _header(inp)
    lines += _theory_tables(inp)
    lines += ["## Figures", ""]
    lines += [f"- [{f.name}](figures/{f.name})" for f in inp.figures]
    lines += ["", _FIGURES_TEXT, ""]
    lines += _published_section(inp)
    lines += _maps_section(inp)
    lines += _saving_section(inp)
    lines += _recovery_section(inp)
    lines.append(_DIFFERENCES)
    return "\n".join(lines)
