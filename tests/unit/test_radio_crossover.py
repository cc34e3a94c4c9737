"""The radio crossover: its closed form against brute force, and where plot and plan show it.

``J(m) = m (mission_j + 2k (send_j + (m - 1) receive_j)) / success(m)`` is the swarm's
expected energy per successful mission; the crossover is the smallest m of least J over
all m >= 1. Brute force evaluates J at every m up to a size far past any minimum (J grows
at least linearly in m) and takes the first argmin.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mavsim import plan as planner
from mavsim import plot
from mavsim.batch import run_sweep
from mavsim.cli import main
from mavsim.errors import InputError
from mavsim.plot.energy_vs_m import radio_crossover_m
from mavsim.scenario import replace_dotted, scenario_from_dict
from mavsim.theory import plan_success
from mavsim.theory_beyond import energy_per_success_j, radio_crossover

BRUTE_M = 4000


def brute(k: int, p: float, q: float, tie: str, mission_j: float, s_j: float, r_j: float) -> int:
    """The first m of least J among m = 1..BRUTE_M, every size evaluated."""
    ms = np.arange(1, BRUTE_M + 1)
    success = np.asarray(plan_success(k, ms, p, q, tie), dtype=float)
    swarm_j = ms * (mission_j + 2 * k * (s_j + (ms - 1) * r_j))
    j = np.where(success > 0, swarm_j / np.where(success > 0, success, 1.0), np.inf)
    best = int(np.argmin(j))  # numpy returns the first of equal minima
    assert best < BRUTE_M - 1  # the minimum lies well inside the range searched
    return int(ms[best])


@pytest.mark.parametrize(
    ("k", "p", "q", "tie", "mission_j", "send_j", "receive_j"),
    [
        (10, 0.3, 0.3, "random", 30_000.0, 100.0, 100.0),
        (10, 0.3, 0.3, "random", 30_000.0, 0.0, 0.0),
        (10, 0.3, 0.3, "random", 30_000.0, 1000.0, 1000.0),
        (20, 0.35, 0.25, "random", 50_000.0, 0.0, 5.0),
        (5, 0.1, 0.1, "optimistic", 30_000.0, 3.3e-4, 7.2e-5),
        (8, 0.4, 0.1, "pessimistic", 10_000.0, 50.0, 20.0),
        (3, 0.0, 0.0, "random", 1_000.0, 1.0, 1.0),
    ],
)
def test_crossover_is_the_brute_force_argmin(
    k: int, p: float, q: float, tie: str, mission_j: float, send_j: float, receive_j: float
) -> None:
    c = radio_crossover(lambda m: plan_success(k, m, p, q, tie), k, mission_j, send_j, receive_j)
    assert c.m == brute(k, p, q, tie, mission_j, send_j, receive_j)
    assert c.m_without_radio == brute(k, p, q, tie, mission_j, 0.0, 0.0)
    expected = energy_per_success_j(c.m, plan_success(k, c.m, p, q, tie), mission_j, 2 * k,
                                    send_j, receive_j)  # fmt: skip
    assert c.energy_j_per_success == pytest.approx(expected)
    # the radio can only pull the crossover down (its cost grows with m)
    assert c.m <= c.m_without_radio
    assert c.energy_j_per_success >= c.energy_j_per_success_without_radio


def test_costly_radio_moves_the_crossover() -> None:
    def success(m: Any) -> Any:
        return plan_success(10, m, 0.3, 0.3, "random")

    free = radio_crossover(success, 10, 30_000.0, 0.0, 0.0)
    costly = radio_crossover(success, 10, 30_000.0, 100.0, 100.0)
    assert costly.m < free.m  # (17 against 23)


def test_energy_per_success_by_hand() -> None:
    # 3 MAVs, 2 decisions, 100 J each, send 1 J, receive 0.5 J, success 1/2
    assert energy_per_success_j(3, 0.5, 100.0, 2, 1.0, 0.5) == pytest.approx(
        3 * (100 + 2 * (1 + 2 * 0.5)) / 0.5
    )
    assert energy_per_success_j(3, 0.0, 100.0, 2, 1.0, 0.5) == math.inf
    with pytest.raises(InputError, match="send_j"):
        energy_per_success_j(3, 0.5, 100.0, 2, -1.0, 0.5)


def test_no_success_has_no_crossover() -> None:
    with pytest.raises(InputError, match="succeeds"):
        radio_crossover(lambda m: np.zeros(len(m)), 3, 100.0, 1.0, 1.0, limit=1000)


def test_planner_crossover_uses_its_own_success_and_energy() -> None:
    inputs = planner.PlanInputs(p=0.3, q=0.3, k=10, length_m=1000.0, tie="random")
    c = planner.radio_crossover_for(inputs, 0.0, 0.0)
    # with the radio free it is the planner's own least energy per success, over all m
    table = planner.plan_table(inputs, 200)
    least = min(table, key=lambda r: (r.energy_j_per_success, r.m))
    assert c.m == c.m_without_radio == least.m
    assert c.energy_j_per_success == pytest.approx(least.energy_j_per_success)


# ------------------------------------------------------------------ mavsim plan


def test_plan_names_the_crossover(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["plan", "--p", "0.3", "--q", "0.3", "--k", "10", "--target", "0.5", "--tie"]
    args += ["random", "--length-m", "1000", "--set", "energy.radio.send_j=100"]
    args += ["--set", "energy.radio.receive_j=100"]
    assert main(args) == 0
    out = " ".join(capsys.readouterr().out.split())  # the line is wrapped at 100 columns
    inputs = planner.PlanInputs(p=0.3, q=0.3, k=10, length_m=1000.0, tie="random")
    c = planner.radio_crossover_for(inputs, 100.0, 100.0)
    assert c.m < c.m_without_radio
    assert f"crossover m = {c.m}:" in out
    assert f"with the radio free m = {c.m_without_radio}" in out
    assert main([*args, "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["radio_crossover"]["m"] == c.m
    assert data["radio_crossover"]["m_without_radio"] == c.m_without_radio


def test_plan_without_radio_energy_says_nothing(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", "--p", "0.1", "--q", "0.1", "--k", "5", "--target", "0.9"]) == 0
    assert "crossover" not in capsys.readouterr().out


# ------------------------------------------------------------------ plot energy-vs-m

BASE: dict[str, Any] = {
    "terrain": {"kind": "grid", "rows": 10, "cols": 10, "spacing_m": 100.0},
    "mission": {"kind": "path", "segments": 5},
    "errors": {"recognition": 0.3, "advice": 0.3},
    "run": {"seed": 99, "engine": "fast"},
}


def m_sweep(tmp_path: Path, radio: dict[str, float]) -> Any:
    sc = scenario_from_dict({**BASE, "energy": {"radio": radio}})
    out = tmp_path / "sweep"
    run_sweep(sc, {"swarm.size": [1, 3, 5, 7, 9]}, out_dir=out, replications=200, workers=1)
    return plot.load_summary(out)


def gids(ax: Any) -> set[str]:
    return {a.get_gid() for a in [*ax.lines, *ax.texts] if a.get_gid()}


def test_plot_draws_the_radio_part_and_marks_the_crossover(tmp_path: Path) -> None:
    df = m_sweep(tmp_path, {"send_j": 300.0, "receive_j": 300.0})
    fig = plot.energy_vs_m_figure(df)
    per_mav, _, per_success = fig.axes
    scale = {"(J)": 1.0, "(kJ)": 1e3, "(MJ)": 1e6}
    # the radio part of the energy per MAV, dotted, with its closed form
    radio = next(ln for ln in per_mav.lines if ln.get_gid() == "radio-energy")
    rows = df.sort_values("swarm_size")
    s0 = scale[per_mav.get_ylabel().split()[-1]]
    np.testing.assert_allclose(
        np.asarray(radio.get_ydata(), dtype=float), rows["energy_radio_j_per_mav"] / s0
    )
    assert "radio-energy-theory" in gids(per_mav)
    # the star sits at the least energy per successful mission of the data
    star = next(ln for ln in per_success.lines if ln.get_gid() == "radio-crossover")
    ratio = (rows["energy_j_swarm"] / rows["mission_success"]).to_numpy()
    m_data = radio_crossover_m(rows["swarm_size"].to_numpy(), ratio)
    assert m_data is not None
    assert m_data < int(rows["swarm_size"].max())
    assert np.asarray(star.get_xdata()).tolist() == [m_data]
    s2 = scale[per_success.get_ylabel().split()[-1]]
    assert np.asarray(star.get_ydata(), dtype=float)[0] == pytest.approx(
        ratio[list(rows["swarm_size"]).index(m_data)] / s2
    )
    legend = per_success.get_legend()
    assert legend is not None
    assert f"crossover m = {m_data}" in [t.get_text() for t in legend.texts]


def test_plot_without_radio_energy_draws_no_radio(tmp_path: Path) -> None:
    df = m_sweep(tmp_path, {"send_j": 0.0, "receive_j": 0.0})
    fig = plot.energy_vs_m_figure(df)
    assert not any(g.startswith("radio") for ax in fig.axes for g in gids(ax))


def test_crossover_in_data_at_the_edge_is_none() -> None:
    xs = np.array([1.0, 3.0, 5.0])
    assert radio_crossover_m(xs, np.array([3.0, 2.0, 1.0])) is None  # may fall further
    assert radio_crossover_m(xs, np.array([3.0, 1.0, 2.0])) == 3
    assert radio_crossover_m(xs, np.array([np.nan, np.nan, np.nan])) is None


def test_sweep_over_the_radio_cost(tmp_path: Path) -> None:
    sc = replace_dotted(
        scenario_from_dict({**BASE, "errors": {"recognition": 0.0, "advice": 0.0}}),
        {"swarm.size": 3},
    )
    out = tmp_path / "cost"
    run_sweep(sc, {"energy.radio.send_j": [0.0, 2.0]}, out_dir=out, replications=5, workers=1)
    df = plot.load_summary(out).sort_values("energy.radio.send_j")
    # error-free, k = 5: 10 decisions, one send each per MAV
    assert df["energy_radio_j_per_mav"].tolist() == pytest.approx([0.0, 20.0])
    assert df["energy_radio_j_per_mav_theory"].iloc[1] == pytest.approx(20.0)
