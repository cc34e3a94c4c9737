"""The ``connectivity`` figure of ``mavsim plot``: curves are the summary, references exact."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import SCENARIOS

from mavsim import batch, plot, theory
from mavsim.cli import main
from mavsim.errors import InputError
from mavsim.plot.connectivity import connectivity_figure
from mavsim.scenario import load_scenario


@pytest.fixture(scope="module")
def sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Quorum x disk range x m on grid10, MAVs in a line 2 m apart (p = q = 0.2)."""
    out = tmp_path_factory.mktemp("sweeps") / "connectivity"
    scn = load_scenario(
        SCENARIOS / "grid10.yaml",
        [
            "radio.model=disk",
            "swarm.formation=line",
            "errors.recognition=0.2",
            "errors.advice=0.2",
        ],
    )
    grid = {
        "decision.quorum": ("planned", "heard"),
        "radio.range_m": (1.5, 2.5, 8.5),
        "swarm.size": (3, 5),
    }
    assert batch.run_sweep(scn, grid, replications=12, out_dir=out, workers=1).ok
    return out


def test_curves_are_the_summary_and_references_the_closed_form(sweep: Path) -> None:
    df = plot.load_summary(sweep)
    fig = connectivity_figure(df, segments=5)
    by_range, by_m = fig.axes
    # against range at the largest m (5): one solid curve per quorum, in name order
    for quorum, line in zip(("heard", "planned"), by_range.lines, strict=False):
        rows = df[(df["decision.quorum"] == quorum) & (df["swarm.size"] == 5)]
        rows = rows.sort_values("radio.range_m")
        assert line.get_label() == quorum
        np.testing.assert_array_equal(line.get_ydata(), rows["mission_success"].to_numpy())
    dashed = [ln for ln in by_range.lines if ln.get_linestyle() == "--"]
    assert [float(ln.get_ydata()[0]) for ln in dashed] == [
        pytest.approx(float(theory.plan_success(5, 5, 0.2, 0.2)))
    ]
    dotted = [ln for ln in by_range.lines if ln.get_linestyle() == ":"]
    assert float(dotted[0].get_ydata()[0]) == pytest.approx(0.64**5)
    # against m at the middle range (2.5 m): the ideal radio's success for each m
    assert by_m.get_title() == "range = 2.5 m"
    (ideal,) = [ln for ln in by_m.lines if ln.get_linestyle() == "--"]
    np.testing.assert_allclose(
        ideal.get_ydata(), theory.plan_success(5, np.array([3, 5]), 0.2, 0.2)
    )


def test_heard_repairs_what_planned_loses_in_the_line(sweep: Path) -> None:
    """At 2.5 m each MAV hears its neighbours only: planned never reaches ceil(5/2)."""
    df = plot.load_summary(sweep)
    cell = df[(df["radio.range_m"] == 2.5) & (df["swarm.size"] == 5)]
    ok = dict(zip(cell["decision.quorum"], cell["mission_success"], strict=True))
    assert ok["heard"] > ok["planned"]


def test_a_sweep_without_quorum_or_axis_is_refused(sweep: Path) -> None:
    df = plot.load_summary(sweep)
    with pytest.raises(InputError, match=r"decision\.quorum=planned,alive,heard"):
        connectivity_figure(df.drop(columns=["decision.quorum"]))
    one = df[(df["radio.range_m"] == 2.5) & (df["swarm.size"] == 5)]
    with pytest.raises(InputError, match=r"neither radio\.range_m nor swarm\.size"):
        connectivity_figure(one)


def test_cli_draws_it_with_k_from_the_manifest(sweep: Path, tmp_path: Path) -> None:
    out = tmp_path / "connectivity.png"
    assert main(["plot", str(sweep), "--kind", "connectivity", "-o", str(out)]) == 0
    assert out.stat().st_size > 10_000
