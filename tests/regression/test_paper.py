"""The paper reproduced: theory tables, the erratum, and the end-to-end report."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import HAVE_SHARED
from PIL import Image

from mavsim import paper, theory
from mavsim.cli import main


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
    ):
        assert needle in report, needle
    for name in ["figure3", *(f"figure{n}-{m}" for m in maps for n in (5, 6))]:
        png = out / "figures" / f"{name}.png"
        with Image.open(png) as im:
            assert im.format == "PNG"
            assert min(im.size) > 400
    for table in ("gain", "optimum"):
        assert (out / "tables" / f"{table}.csv").is_file()
    return report


def test_reproduce_smoke(tmp_path: Path) -> None:
    """One map, three replications per cell: every artefact, numbers from real sweeps."""
    result = paper.reproduce(tmp_path, maps=["grid10"], replications=3, workers=1)
    _check_report(tmp_path, ["grid10"])
    java = result.summaries[("mavsim-java", "grid10")]
    model = result.summaries[("paper", "grid10")]
    cells = len(paper.M_VALUES) * len(paper.P_VALUES)
    assert len(java) == len(model) == cells
    assert (java["replications"] == 3).all()
    assert java["round_accuracy"].between(0, 1).all()
    # the closed form exists for the grid's fair ties: plurality accuracy per landmark round
    assert java["round_accuracy_theory"].between(0, 1).all()
    gap = (java["round_accuracy"] - java["round_accuracy_theory"]).abs()
    assert (gap <= java["round_accuracy_hi"] - java["round_accuracy_lo"] + 0.05).all()
    # the paper model's closed form is the segment error of optimistic-tie majorities
    pm = theory.majority_error(model["swarm_size"].to_numpy(), model["recognition_error"])
    np.testing.assert_allclose(model["segment_error_theory"], 1 - (1 - pm) ** 2, rtol=1e-9)
    saved = pd.read_csv(tmp_path / "tables" / "sweep-paper-grid10.csv")
    np.testing.assert_allclose(saved["segment_error"], model["segment_error"])
    assert result.replications_run == result.replications_total == 2 * cells * 3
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
    # the paper model agrees with its closed form in most cells (95% expected)
    found = re.search(
        r"In (\d+) of (\d+) cells .* the closed-form segment error lies inside", report
    )
    assert found is not None
    inside, total = int(found[1]), int(found[2])
    assert total == len(maps) * len(paper.M_VALUES) * len(paper.P_VALUES)
    assert inside >= 0.75 * total


def test_paper_cli_bad_map(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["paper", "--out", str(tmp_path), "--maps", "atlantis"]) == 2
    assert "unknown map 'atlantis'" in capsys.readouterr().err
