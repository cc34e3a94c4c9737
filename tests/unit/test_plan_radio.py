"""``mavsim plan`` counts the radio: each MAV pays ``2k (send_j + (m - 1) receive_j)``.

With ``energy.radio`` on, the plan table's energies, its battery check and its
``min-energy`` answer include the vote messages, so the most frugal swarm is the radio
crossover of :func:`mavsim.theory_beyond.radio_crossover` (when it lies within max_m).
"""

from __future__ import annotations

import json
from dataclasses import replace

import pytest
from conftest import SCENARIOS

from mavsim import plan as planner
from mavsim.cli import main
from mavsim.errors import InputError
from mavsim.scenario import load_scenario

BASE = planner.PlanInputs(p=0.3, q=0.3, k=10, length_m=6000.0, tie="random")


def test_the_table_adds_each_mavs_messages_by_hand() -> None:
    radio = replace(BASE, radio_send_j=100.0, radio_receive_j=40.0)
    flight, hover = planner.mission_energy_j(BASE)
    for row in planner.plan_table(radio, 30):
        expected = flight + hover + 2 * 10 * (100.0 + (row.m - 1) * 40.0)
        assert row.energy_j_per_mav == pytest.approx(expected, rel=1e-12)
        assert row.energy_j_swarm == pytest.approx(row.m * expected, rel=1e-12)
    free = planner.plan_table(BASE, 30)
    assert [r.energy_j_per_mav for r in free] == [flight + hover] * 30


@pytest.mark.parametrize("cost_j", [0.0, 100.0, 1000.0])
def test_the_most_frugal_swarm_is_the_radio_crossover(cost_j: float) -> None:
    inputs = replace(BASE, radio_send_j=cost_j, radio_receive_j=cost_j)
    result = planner.plan(inputs, 0.01, max_m=400, objective="min-energy")
    crossover = planner.radio_crossover_for(BASE, cost_j, cost_j)
    assert result.m == crossover.m
    best = min(planner.plan_table(inputs, 400), key=lambda r: (r.energy_j_per_success, r.m))
    assert best.m == crossover.m
    assert best.energy_j_per_success == pytest.approx(crossover.energy_j_per_success, rel=1e-9)


def test_a_battery_the_radio_outgrows_is_named() -> None:
    flight, hover = planner.mission_energy_j(BASE)
    # enough for a lone MAV's mission and messages, not for the sizes that reach the target
    inputs = replace(
        BASE, radio_send_j=50.0, radio_receive_j=50.0, battery_j=flight + hover + 20 * 50.0 * 3
    )
    result = planner.plan(inputs, 0.9, max_m=101)
    assert not result.feasible
    assert result.reason is not None
    assert "reaches the target, but each of its MAVs needs" in result.reason
    assert "radio" in result.reason
    assert "swarm.battery_j" in result.reason


def test_the_radio_costs_come_from_the_scenario() -> None:
    scn = load_scenario(
        SCENARIOS / "grid10.yaml", ["energy.radio.send_j=3.5", "energy.radio.receive_j=1.25"]
    )
    inputs = planner.inputs_from_scenario(scn)
    assert (inputs.radio_send_j, inputs.radio_receive_j) == (3.5, 1.25)
    preset = load_scenario(SCENARIOS / "grid10.yaml", ["energy.radio.preset=feeney2001"])
    assert planner.inputs_from_scenario(preset).radio_send_j > 0


def test_negative_radio_costs_are_refused() -> None:
    with pytest.raises(InputError, match=r"^energy\.radio\.receive_j: -1\.0"):
        replace(BASE, radio_receive_j=-1.0)


def test_the_cli_table_counts_the_radio(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["plan", str(SCENARIOS / "grid10.yaml"), "--k", "10", "--target", "0.8"]
    assert main([*argv, "--format", "json"]) == 0
    free = json.loads(capsys.readouterr().out)
    assert main([*argv, "--set", "energy.radio.send_j=200", "--format", "json"]) == 0
    paid = json.loads(capsys.readouterr().out)
    extra = [
        b["energy_j_per_mav"] - a["energy_j_per_mav"]
        for a, b in zip(free["table"], paid["table"], strict=True)
    ]
    assert extra == pytest.approx([2 * 10 * 200.0] * len(extra))
    assert main([*argv, "--set", "energy.radio.send_j=200"]) == 0
    assert "counts flight, hover and radio" in capsys.readouterr().out
