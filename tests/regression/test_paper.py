"""The paper reproduced: theory tables, the errata, the published cells, the report."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import HAVE_SHARED
from PIL import Image

from mavsim import paper, plot, published, theory
from mavsim.cli import main
from mavsim.fmt import SIGNIFICANT, format_interval, format_metric, format_number
from mavsim.scenario import load_scenario, replace_dotted
from mavsim.sim import simulate
from mavsim.sim.prepare import Prepared, prepare

REPO = Path(__file__).resolve().parents[2]


def test_gain_table_is_the_closed_form() -> None:
    rows = paper.gain_table()
    assert [r["p"] for r in rows] == list(paper.GAIN_P_VALUES)
    for r in rows:
        for m in range(2, 8):
            assert r[f"m={m}"] == pytest.approx(float(theory.fractional_gain(m, r["p"])))
    # m = 2 with ties counted correct: 1 + p
    assert [r["m=2"] for r in rows] == pytest.approx([1 + r["p"] for r in rows])


def test_optimum_table_and_the_m5_erratum() -> None:
    rows = {r["m"]: r for r in paper.optimum_table()}
    assert sorted(rows) == list(range(2, 22))
    assert rows[3]["p_opt"] == pytest.approx(0.25)
    assert rows[3]["gain_opt"] == pytest.approx(1.125)
    assert rows[4]["p_opt"] == pytest.approx((1 + math.sqrt(10)) / 9)
    assert rows[4]["gain_opt"] == pytest.approx(1.3796, abs=5e-5)
    assert rows[5]["p_opt"] == pytest.approx(0.27598, abs=5e-6)
    assert rows[5]["gain_opt"] == pytest.approx(1.1978, abs=5e-5)
    assert rows[5]["paper_gain"] == 1.1917
    assert rows[7]["gain_opt"] == pytest.approx(1.2487, abs=5e-5)
    # with a fair coin an even swarm is exactly the odd swarm one smaller
    for d in range(2, 11):
        assert rows[2 * d]["gain_opt_fair"] == pytest.approx(rows[2 * d - 1]["gain_opt"])
    assert all(r["paper_gain"] is None for m, r in rows.items() if m != 5)


def test_maps_fall_back_to_the_bundled_grids() -> None:
    maps = paper.paper_maps(None)
    assert [m.name for m in maps] == ["grid10", "grid25"]
    assert all(m.source == "bundled" and m.terrain["kind"] == "grid" for m in maps)
    assert maps[1].terrain["rows"] == 25


def test_shared_data_dir_env(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("MAVSIM_SHARED_DATA", str(tmp_path / "nowhere"))
    assert paper.shared_data_dir() is None
    (tmp_path / "data" / "mavsim-java").mkdir(parents=True)
    monkeypatch.setenv("MAVSIM_SHARED_DATA", str(tmp_path / "data" / "mavsim-java"))
    assert paper.shared_data_dir() == tmp_path / "data"


def test_root_seed_is_the_bundled_scenarios() -> None:
    seeds = {p.name: load_scenario(p).run.seed for p in (REPO / "scenarios").glob("*.yaml")}
    assert seeds
    assert set(seeds.values()) == {paper.SEED}, seeds


def test_m5_derivative_sign_slip() -> None:
    d = paper.m5_derivative()
    # g'(p) = 1 + 2p - 27p^2 + 24p^3 = (p - 1)(24p^2 - 3p - 1)
    np.testing.assert_allclose(d["derivative"], [1, 2, -27, 24], atol=1e-12)
    np.testing.assert_allclose(d["quotient"], [-1, 1], atol=1e-12)
    assert max(abs(c) for c in d["remainder"]) < 1e-12
    assert d["root"] == pytest.approx(0.27598, abs=5e-6)
    assert d["root"] == pytest.approx(d["root_closed_form"], abs=1e-12)
    assert d["root"] == pytest.approx(theory.optimal_error(5).p_opt, abs=1e-9)
    # the printed factor 24p^2 - 3p + 1 has no real root
    assert d["printed_discriminant"] == pytest.approx(9 - 96)
    assert not np.isreal(np.roots([24, -3, 1])).any()


def test_published_table_ships_with_its_origin() -> None:
    cells = published.published_cells()
    assert len(cells) == 120
    assert {k[0] for k in cells} == set(paper.MAPS)
    assert {k[1] for k in cells} == set(paper.P_VALUES)
    assert {k[2] for k in cells} == set(paper.M_VALUES)
    assert all(c[m].n == 100 for c in cells.values() for m in published.METRICS)
    origin = published.published_origin()
    assert "jgalfaro/mirrored-scavesim" in origin
    assert "mavsim_v2/plots/figure5-error-probability/MAP/mPP.txt" in origin
    assert "mavsim_v2/plots/figure6-energy_consumption/MAP/mPP-consumption.txt" in origin
    carleton = cells[("carleton", 0.3, 3)]
    assert carleton["accuracy"].mean == pytest.approx(0.8829, abs=5e-5)
    assert carleton["energy"].mean == pytest.approx(3.85e7, rel=5e-3)


@pytest.mark.shared
def test_published_table_is_the_reference_data(shared_data: Path) -> None:
    raw = json.loads((shared_data / "mavsim-java" / "published-v2.json").read_text())
    cells = published.published_cells()
    assert len(raw) == len(cells)
    for cell in raw.values():
        mine = cells[(cell["map"], cell["p"], cell["m"])]
        assert mine["accuracy"] == published.Stat(**cell["acc"])
        assert mine["energy"] == published.Stat(**cell["energy"])


def test_welch_z() -> None:
    a, b = published.Stat(100, 0.5, 0.1), published.Stat(400, 0.52, 0.2)
    assert published.welch_z(b, a) == pytest.approx(0.02 / math.hypot(0.01, 0.01))
    assert published.welch_z(a, b) == pytest.approx(-published.welch_z(b, a))
    same = published.Stat(100, 1.0, 0.0)
    assert published.welch_z(same, same) == 0.0
    assert published.welch_z(published.Stat(100, 0.9, 0.0), same) == -math.inf


def test_published_energy_saving_is_below_the_claimed_35_percent() -> None:
    cells = published.published_cells()

    def saving(name: str, p: float) -> tuple[int, float, float]:
        energy = {m: cells[(name, p, m)]["energy"] for m in paper.M_VALUES}
        return published.energy_saving(energy, paper.M_VALUES)

    best = max((saving(n, p)[1], n, p) for n in paper.MAPS for p in paper.P_VALUES)
    assert best[1:] == ("grid10", 0.3)
    assert best[0] == pytest.approx(0.29, abs=0.005)
    m, _saving, se = saving("grid10", 0.3)
    assert m == 30
    assert 0 < se < 0.02
    for p in paper.P_VALUES:  # unicamp: a few percent at most, within about 2 SE of none
        _m, s, se = saving("unicamp", p)
        assert s < 0.035
        assert s < 2.5 * se


#: A handful of published cells checked on every run: carleton at m = 3, p = 0.3, where
#: fair ties disagree with the original (z ~ 10), and one cell of each other map.
HANDFUL: tuple[tuple[str, int, float], ...] = (
    ("carleton", 3, 0.3),
    ("carleton", 5, 0.2),
    ("grid10", 5, 0.2),
    ("grid25", 3, 0.3),
    ("paris", 7, 0.1),
    ("unicamp", 3, 0.3),
)
HANDFUL_REPLICATIONS = 100


@pytest.fixture(scope="module")
def prepared_maps() -> dict[str, Prepared]:
    """Each map's prepared terrain and landmark graph, built by its first cell and reused
    by the others (``simulate`` builds its own where :meth:`Prepared.compatible` says no).
    """
    return {}


def _cell_stats(
    prepared_maps: dict[str, Prepared], name: str, m: int, p: float, **over: str
) -> dict[str, published.Stat]:
    (pmap,) = paper.paper_maps(paper.shared_data_dir(), [name])
    assert pmap.source == "legacy"
    scn = paper.java_scenario(pmap, p, HANDFUL_REPLICATIONS)
    scn = replace_dotted(scn, {"swarm.size": m, **over})
    if name not in prepared_maps:
        prepared_maps[name] = prepare(scn)
    recs = simulate(scn, prepared=prepared_maps[name]).records
    out = {}
    for metric, (_k, column, _label) in published.METRICS.items():
        x = np.array([getattr(r, column) for r in recs], dtype=float)
        out[metric] = published.Stat(len(x), float(x.mean()), float(x.std(ddof=1)))
    return out


@pytest.mark.shared
@pytest.mark.parametrize(("name", "m", "p"), HANDFUL)
def test_handful_of_published_cells(
    shared_data: Path, prepared_maps: dict[str, Prepared], name: str, m: int, p: float
) -> None:
    """Each |z| <= 4 (a 6e-5 two-sided chance per metric if mavsim is the original)."""
    pub = published.published_cells()[(name, p, m)]
    sim = _cell_stats(prepared_maps, name, m, p)
    for metric in published.METRICS:
        z = published.welch_z(sim[metric], pub[metric])
        assert abs(z) <= 4, (metric, sim[metric], pub[metric], z)


@pytest.mark.shared
def test_fair_ties_do_not_reproduce_carleton(
    shared_data: Path, prepared_maps: dict[str, Prepared]
) -> None:
    """The same cell with tie_break random: the accuracy is off by many standard errors."""
    pub = published.published_cells()[("carleton", 0.3, 3)]
    sim = _cell_stats(prepared_maps, "carleton", 3, 0.3, **{"decision.tie_break": "random"})
    assert published.welch_z(sim["accuracy"], pub["accuracy"]) > 6


def _check_report(out: Path, maps: list[str]) -> str:
    report = (out / "REPORT.md").read_text()
    for needle in (
        "1.1917",
        "1.1978",
        "Table 1",
        "Table 2",
        "plurality",
        "Per-MAV advice",
        "diluted",
        "without division by s",
        "Ties count as correct",
        "24p^2 - 3p - 1",
        "24p^2 - 3p + 1",
        "about 35%",
        "abort against reroute",
        "jgalfaro/mirrored-scavesim",
        f"root seed {paper.SEED}",
    ):
        assert needle in report, needle
    for name in ["figure3", *(f"figure{n}-{m}" for m in maps for n in (5, 6))]:
        png = out / "figures" / f"{name}.png"
        with Image.open(png) as im:
            assert im.format == "PNG"
            assert min(im.size) > 400
    for table in ("gain", "optimum"):
        assert (out / "tables" / f"{table}.csv").is_file()
    for name in maps:
        assert f"{name}, round accuracy, mean ± SE:" in report
        assert f"{name}, energy per MAV, MW·m, mean ± SE:" in report
    return report


#: A number with a decimal point in a report table (thousands separators allowed), and the
#: mantissa of one in scientific form.
_DECIMAL = re.compile(r"(?<![\w.])-?(\d[\d,]*\.\d+)(?:e[+-]\d+)?")


def _significant_digits(number: str) -> int:
    """Significant digits of a decimal as printed: ``0.0061`` has 2, ``1.0500`` has 5."""
    return len(number.replace(",", "").replace(".", "").lstrip("0"))


def _check_report_numbers(report: str, result: paper.PaperResult) -> None:
    """REPORT.md prints its numbers as mavsim.fmt does, not in formats of its own."""
    rows = [line for line in report.splitlines() if line.startswith("| ")]
    assert rows
    # no table number carries more digits than the formatter gives a rate or quantity
    for line in rows:
        for number in _DECIMAL.findall(line):
            assert _significant_digits(number) <= SIGNIFICANT, (number, line)

    def row(*cells: str) -> str:
        return "| " + " | ".join(cells) + " |"

    for g in paper.gain_table():
        gains = [format_metric(f"m={m}", g[f"m={m}"]) for m in range(2, 8)]
        assert row(format_number(g["p"], "param"), *gains) in rows
    opt = {r["m"]: r for r in paper.optimum_table()}[5]
    printed = paper.PAPER_PRINTED["optimum_gain"][5]
    assert (
        row(
            "5",
            *(format_metric(c, opt[c]) for c in ("p_opt", "gain_opt", "p_m_at_opt")),
            format_metric("gain_opt_fair", opt["gain_opt_fair"]),
            format_metric("paper", printed),
            format_metric("difference", opt["gain_opt"] - printed),
        )
        in rows
    )
    # the paper model's cell at m = 5, p = q = 0.2: rate, interval and closed form
    model = result.summaries[("paper", "grid10")]
    cell = model[(model["swarm_size"] == 5) & np.isclose(model["recognition_error"], 0.2)]
    c = cell.iloc[0]
    seg = (
        f"{format_metric('segment_error', c['segment_error'])} "
        f"{format_interval('segment_error', c['segment_error_lo'], c['segment_error_hi'])} "
        f"({format_metric('segment_error_theory', c['segment_error_theory'])})"
    )
    assert f" | {seg} | " in report
    kj = format_number(c["energy_j_per_mav"] / 1e3, "quantity")
    assert any(line.startswith("| 5 | ") and f" | {kj} |" in line for line in rows), kj
    # the original's published accuracy at m = 5, p = 0.2, beside mavsim's
    acc = published.published_cells()[("grid10", 0.2, 5)]["accuracy"]
    assert f"| {format_number(acc.mean)} ± {format_number(acc.se)} |" in report
    assert f"in {format_metric('wall_s', result.wall_s)} s," in report


def test_reproduce_smoke(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """One map, three replications per cell: every artefact, numbers from real sweeps."""
    figure3_m: list[list[int]] = []
    real_gain_figure = plot.gain_figure

    def recording_gain_figure(m_values: object = (2, 3, 4, 5, 6, 7), **kw: object) -> object:
        figure3_m.append(list(m_values))  # type: ignore[call-overload]
        return real_gain_figure(m_values, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(plot, "gain_figure", recording_gain_figure)
    result = paper.reproduce(tmp_path, maps=["grid10"], replications=3, workers=1)
    report = _check_report(tmp_path, ["grid10"])
    _check_report_numbers(report, result)
    assert figure3_m == [list(range(2, 22))]
    # three replications are a smoke run: no agreement is claimed
    assert "Smoke run" in report
    assert "Agreement counts" not in report
    assert "within |z| <= 4" not in report
    assert "lies inside the simulated 95% interval" not in report
    java = result.summaries[("mavsim-java", "grid10")]
    model = result.summaries[("paper", "grid10")]
    cells = len(paper.M_VALUES) * len(paper.P_VALUES)
    assert len(java) == len(model) == cells
    assert (java["replications"] == 3).all()
    assert java["round_accuracy"].between(0, 1).all()
    if paper.shared_data_dir() is not None:
        # the original's grid10 folder: its HashMap tie order has no closed form
        assert java["round_accuracy_theory"].isna().all()
    else:
        # a regenerated grid with fair ties: plurality accuracy per landmark round
        assert java["round_accuracy_theory"].between(0, 1).all()
        gap = (java["round_accuracy"] - java["round_accuracy_theory"]).abs()
        assert (gap <= java["round_accuracy_hi"] - java["round_accuracy_lo"] + 0.05).all()
    # the paper model's closed form is the segment error of optimistic-tie majorities
    pm = theory.majority_error(model["swarm_size"].to_numpy(), model["recognition_error"])
    np.testing.assert_allclose(model["segment_error_theory"], 1 - (1 - pm) ** 2, rtol=1e-9)
    saved = pd.read_csv(tmp_path / "tables" / "sweep-paper-grid10.csv")
    np.testing.assert_allclose(saved["segment_error"], model["segment_error"])
    # every published cell of the map is compared, both metrics, from the sweep's numbers
    comps = published.compare("grid10", java)
    assert len(comps) == 2 * cells
    row = java[(java["swarm_size"] == 5) & np.isclose(java["recognition_error"], 0.2)].iloc[0]
    acc = next(c for c in comps if c.metric == "accuracy" and c.m == 5 and c.p == 0.2)
    assert acc.simulated.mean == row["round_accuracy"]
    assert acc.simulated.n == 3
    half = float(row["round_accuracy_hi"] - row["round_accuracy_lo"]) / 2
    assert acc.simulated.se == pytest.approx(half / 1.959964)
    # under reroute every MAV flies on until it believes it is at the target; under abort
    # a single MAV stops at its first wrong decision: it spends less and arrives less
    reroute = result.summaries[("paper-reroute", "grid10")]
    one = reroute["swarm_size"] == 1
    assert reroute[one]["energy_j_per_mav"].sum() > 1.2 * model[one]["energy_j_per_mav"].sum()
    assert (reroute[one]["mission_success"].to_numpy() >= model[one]["mission_success"]).all()
    assert result.replications_run == result.replications_total == 3 * cells * 3
    # a second run resumes the sweeps: nothing simulated again, the same numbers
    again = paper.reproduce(tmp_path, maps=["grid10"], replications=3, workers=1)
    assert again.replications_run == 0
    assert again.replications_total == result.replications_total
    pd.testing.assert_frame_equal(again.summaries[("paper", "grid10")], model, check_like=True)


@pytest.mark.slow
def test_paper_quick_cli(tmp_path: Path) -> None:
    out = tmp_path / "paper"
    assert main(["paper", "--out", str(out), "--quick", "--workers", "1"]) == 0
    maps = ["grid10", "unicamp"] if HAVE_SHARED else ["grid10"]
    report = _check_report(out, maps)
    assert "quick run" in report
    assert "Smoke run" in report
    assert "Agreement counts" not in report


def test_fresh_clone_compares_the_regenerated_grids(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Without the original's files: the grids run with fair ties, the rest is skipped."""
    monkeypatch.setenv("MAVSIM_SHARED_DATA", str(tmp_path / "no-such-folder"))
    result = paper.reproduce(tmp_path / "out", replications=2, workers=1)
    report = _check_report(tmp_path / "out", ["grid10", "grid25"])
    assert sorted({name for _model, name in result.summaries}) == ["grid10", "grid25"]
    for name in ("grid10", "grid25"):
        assert f"### {name} (regenerated grid, tie_break random)" in report
    skipped = re.findall(r"^- (carleton|paris|unicamp): (.+)$", report, flags=re.M)
    assert [s[0] for s in skipped] == ["carleton", "paris", "unicamp"]
    assert all("original's files" in why for _name, why in skipped)


@pytest.mark.slow
@pytest.mark.shared
def test_all_published_cells_agree(shared_data: Path, tmp_path: Path) -> None:
    """`mavsim paper` at 200 replications: >= 118 of 120 cells within |z| <= 4 per metric.

    If mavsim were the original, each |z| exceeds 4 with probability 6e-5, so two misses
    among 120 are a generous margin.
    """
    out = tmp_path / "paper"
    assert main(["paper", "--out", str(out), "--workers", "2"]) == 0
    report = (out / "REPORT.md").read_text()
    _check_report(out, list(paper.MAPS))
    assert "Smoke run" not in report
    for metric in published.METRICS:
        found = re.search(
            rf"^- {metric}: (\d+) of (\d+) cells within \|z\| <= 3, (\d+) of \d+ within",
            report,
            flags=re.M,
        )
        assert found is not None, metric
        assert int(found[2]) == 120
        assert int(found[3]) >= 118, found[0]


def test_paper_cli_bad_map(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["paper", "--out", str(tmp_path), "--maps", "atlantis"]) == 2
    assert "unknown map 'atlantis'" in capsys.readouterr().err


@pytest.mark.parametrize("reps", ["0", "-3"])
def test_paper_cli_bad_replications(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], reps: str
) -> None:
    """--replications 0 is refused at once (it used to fall back to a full run)."""
    out = tmp_path / "paper"
    assert main(["paper", "--out", str(out), "--replications", reps]) == 2
    err = capsys.readouterr().err
    assert f"replications: {reps}; give at least 1 (--replications)" in err
    assert "Traceback" not in err
    assert not out.exists()
