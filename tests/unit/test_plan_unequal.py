"""``mavsim plan`` with MAVs of unequal accuracy.

A per-MAV list of error probabilities names each MAV, so it fixes the swarm size that the
planner is asked to choose: planning it as if every MAV erred with the list's mean would
be a silently wrong answer, so it is refused. A distribution serves any swarm size and is
planned at its mean, with a note that its draws last a whole replication.
"""

from __future__ import annotations

import json

import pytest
from conftest import SCENARIOS

from mavsim import plan as planner
from mavsim.cli import main
from mavsim.errors import InputError
from mavsim.scenario import load_scenario

ARGV = ["plan", str(SCENARIOS / "grid10.yaml"), "--k", "10", "--target", "0.8"]


def test_a_per_mav_list_is_refused_by_the_library() -> None:
    scn = load_scenario(
        SCENARIOS / "grid10.yaml", ["swarm.size=3", "errors.recognition=[0.05, 0.1, 0.3]"]
    )
    with pytest.raises(InputError, match=r"^errors\.recognition: a list of 3 per-MAV values"):
        planner.inputs_from_scenario(scn)


def test_a_per_mav_list_is_an_input_error_of_the_cli(capsys: pytest.CaptureFixture[str]) -> None:
    argv = [*ARGV, "--set", "swarm.size=3", "--set", "errors.advice=[0.1, 0.1, 0.2]"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "errors.advice: a list of 3 per-MAV values fixes the swarm at 3 MAVs" in err
    assert "Traceback" not in err


def test_a_distribution_is_planned_at_its_mean_with_a_note(
    capsys: pytest.CaptureFixture[str],
) -> None:
    dist = "errors.recognition={dist: beta, mean: 0.1, sd: 0.05}"
    assert main([*ARGV, "--set", dist, "--format", "json"]) == 0
    with_dist = json.loads(capsys.readouterr().out)
    assert main([*ARGV, "--set", "errors.recognition=0.1", "--format", "json"]) == 0
    at_mean = json.loads(capsys.readouterr().out)
    assert with_dist["inputs"]["p"] == pytest.approx(0.1)
    assert with_dist["m"] == at_mean["m"]
    assert any("errors.recognition is a distribution" in n for n in with_dist["notes"])
