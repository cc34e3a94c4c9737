"""Per-MAV error probabilities in the scenario: the forms, their checks and the CLI's exit 2.

``errors.recognition`` and ``errors.advice`` may be a number, a list of one value per MAV
or ``{dist: beta, mean, sd}`` (docs/model.md 3.3); every bad form is one problem naming
the dotted key and what is allowed.
"""

from __future__ import annotations

from typing import Any

import pytest

from mavsim.cli import main
from mavsim.errors import ScenarioError
from mavsim.scenario import replace_dotted, scenario_from_dict, scenario_hash, scenario_to_dict
from mavsim.theory import majority_error
from mavsim.theory_beyond import poisson_binomial_majority_error, weighted_vote_error

LIST5 = [0.05, 0.1, 0.2, 0.3, 0.4]
BETA = {"dist": "beta", "mean": 0.2, "sd": 0.1}


def _problems(data: dict[str, Any]) -> list[str]:
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data)
    return [f"{p.key}: {p.message}" for p in info.value.problems]


def test_a_list_and_a_distribution_are_read_and_round_trip() -> None:
    from mavsim.scenario.spec import ErrorDist, PerMavErrors

    s = scenario_from_dict(
        {"swarm": {"size": 5}, "errors": {"recognition": LIST5, "advice": BETA}}
    )
    assert isinstance(s.errors.recognition, PerMavErrors)
    assert tuple(s.errors.recognition) == tuple(LIST5)
    assert s.errors.advice == ErrorDist("beta", 0.2, 0.1)
    # float() is the MAVs' mean: what summaries list as p and q
    assert float(s.errors.recognition) == pytest.approx(0.21)
    assert float(s.errors.advice) == 0.2
    d = scenario_to_dict(s)
    assert d["errors"]["recognition"] == LIST5
    assert d["errors"]["advice"] == BETA
    assert scenario_from_dict(d) == s
    # a list of equal values is another scenario than the number (it has its own hash)
    flat = scenario_from_dict({"swarm": {"size": 5}, "errors": {"recognition": 0.2}})
    listed = replace_dotted(flat, {"errors.recognition": [0.2] * 5})
    assert scenario_hash(flat) != scenario_hash(listed)


def test_a_distribution_serves_a_sweep_over_the_swarm_size() -> None:
    from mavsim.scenario.spec import ErrorDist

    s = scenario_from_dict({"errors": {"recognition": BETA}, "sweep": {"swarm.size": [3, 5, 7]}})
    assert s.sweep["swarm.size"] == (3, 5, 7)
    assert replace_dotted(s, {"swarm.size": 7}).errors.recognition == ErrorDist("beta", 0.2, 0.1)


@pytest.mark.parametrize(
    ("data", "expected"),
    [
        (
            {"errors": {"recognition": [0.1, 0.2]}},
            "errors.recognition: a list of 2 values for a swarm of 5 MAVs (swarm.size); "
            "allowed: exactly swarm.size values, one per MAV",
        ),
        (
            {"errors": {"advice": [0.1, 0.2, 1.5, 0.1, 0.1]}},
            "errors.advice[2]: 1.5 is out of range; allowed: a number in [0, 1]",
        ),
        (
            {"errors": {"recognition": [0.1, "x", 0.1, 0.1, 0.1]}},
            "errors.recognition[1]: wrong type: got 'x'; allowed: a number in [0, 1]",
        ),
        (
            {"errors": {"recognition": []}},
            "errors.recognition: an empty list; allowed: a number in [0, 1]; a list of",
        ),
        (
            {"errors": {"recognition": {"dist": "gamma", "mean": 0.1, "sd": 0.05}}},
            "errors.recognition.dist: 'gamma' is not a valid choice; allowed: beta",
        ),
        (
            {"errors": {"recognition": {"dist": "beta", "mean": 0.1, "sd": 0.31}}},
            "errors.recognition: no Beta distribution has mean 0.1 and sd 0.31 (sd^2 must be "
            "below mean (1 - mean) = 0.09)",
        ),
        (
            {"errors": {"recognition": {"dist": "beta", "mean": 0.1, "sd": 0}}},
            "errors.recognition.sd: 0 is out of range; allowed: a number > 0",
        ),
        (
            {"errors": {"recognition": {"dist": "beta", "mean": 0.1}}},
            "errors.recognition: a distribution without sd; allowed:",
        ),
        (
            {"errors": {"recognition": {"dist": "beta", "mean": 0.1, "sd": 0.05, "x": 1}}},
            "errors.recognition.x: unknown key 'x'",
        ),
        (
            {"errors": {"recognition": "high"}},
            "errors.recognition: wrong type: got 'high'; allowed: a number in [0, 1]; a list "
            "of swarm.size numbers in [0, 1] (MAV i errs with the i-th); or {dist: beta, "
            "mean: M, sd: S} with 0 < sd and sd^2 < M (1 - M)",
        ),
        (
            {"errors": {"recognition": LIST5}, "sweep": {"swarm.size": [3, 5]}},
            "errors.recognition: a list of 5 per-MAV values needs a fixed swarm.size, but "
            "sweep.swarm.size sweeps it",
        ),
        (
            {"sweep": {"errors.recognition": [LIST5]}},
            "sweep.errors.recognition[0]: wrong type: got a list; allowed: a number in [0, 1]",
        ),
        (
            {"errors": {"recognition": LIST5, "correlation": 0.3}},
            "errors.recognition: a per-MAV list of error probabilities with correlated errors "
            "(errors.correlation) has no defined semantics or closed form",
        ),
        (
            {"errors": {"advice": BETA}, "swarm": {"byzantine": 1}},
            "errors.advice: a distribution of error probabilities with Byzantine MAVs "
            "(swarm.byzantine) has no defined semantics or closed form",
        ),
        (
            {"errors": {"advice": LIST5, "advice_scope": "shared"}},
            "errors.advice: a per-MAV list of error probabilities with a shared sign",
        ),
        (
            {"model": "mavsim-java", "errors": {"recognition": BETA}},
            "errors.recognition: a distribution of error probabilities is simulated by model "
            "paper only, not mavsim-java; allowed here: a number in [0, 1]",
        ),
    ],
)
def test_each_bad_form_is_one_problem_naming_the_key(data: dict[str, Any], expected: str) -> None:
    problems = _problems(data)
    assert len(problems) == 1, problems
    assert problems[0].startswith(expected), problems[0]


def test_the_command_line_exits_2_with_one_line(tmp_path, capsys) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(
        "swarm:\n  size: 3\nerrors:\n  recognition: [0.1, 0.2, 0.3, 0.4]\n", encoding="utf-8"
    )
    assert main(["validate", str(path)]) == 2
    out = capsys.readouterr()
    assert "Traceback" not in out.out + out.err
    lines = [line for line in out.out.splitlines() if line.strip()]  # the problems
    assert len(lines) == 1, out.out
    assert f"{path}:4:16: errors.recognition: a list of 4 values for a swarm of 3" in lines[0]
    # an override is checked the same way, and nothing runs
    assert main(["run", str(path), "--set", "swarm.size=4", "--set", "errors.advice=[2]"]) == 2
    err = capsys.readouterr()
    assert "errors.advice" in err.out + err.err
    assert "Traceback" not in err.out + err.err


def test_theory_table_unequal_prints_the_two_closed_forms(capsys) -> None:
    assert (
        main(["theory", "--table", "unequal", "--p", "0.05,0.1,0.2,0.3,0.4", "--format", "json"])
        == 0
    )
    import json

    (row,) = json.loads(capsys.readouterr().out)
    assert row["m"] == 5
    assert row["p_mean"] == pytest.approx(0.21)
    assert row["majority_error"] == pytest.approx(
        poisson_binomial_majority_error(LIST5), rel=1e-12
    )
    assert row["weighted_error"] == pytest.approx(
        weighted_vote_error(LIST5, "optimistic"), rel=1e-12
    )
    assert row["equal_p_majority_error"] == pytest.approx(majority_error(5, 0.21), rel=1e-12)
    assert row["weighted_error"] < row["majority_error"] < row["equal_p_majority_error"]
    # --m does not apply: the list is the swarm
    assert main(["theory", "--table", "unequal", "--p", "0.1,0.2", "--m", "3"]) == 2
    err = capsys.readouterr()
    assert "--m applies only to --table errors" in err.out + err.err
