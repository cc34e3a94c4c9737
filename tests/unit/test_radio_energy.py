"""``energy.radio``: its keys, the messages the paper DES counts, and the energy columns.

The message counts are checked against small cases counted by hand: on a k-segment path
every MAV of a group that never splits reads 2k times (advice and recognition), and each
reading is one broadcast (its sender pays ``send_j``) and one reception per copy the radio
delivers (its receiver pays ``receive_j``). With ``send_j = 1`` and ``receive_j = 1000``
the swarm's radio energy, ``m * energy_radio_j_per_mav``, is ``sends + 1000 receptions``
exactly (integers in floating point).
"""

from __future__ import annotations

import math
from dataclasses import astuple
from pathlib import Path
from typing import Any

import pytest

from mavsim.cli import main
from mavsim.errors import ScenarioError
from mavsim.physics.radio_energy import preset_costs_j, radio_costs_j
from mavsim.records import REPLICATION_FIELDS
from mavsim.scenario import load_scenario, replace_dotted, scenario_from_dict, scenario_to_dict
from mavsim.sim import simulate

SEND_J, RECEIVE_J = 1.0, 1000.0
K = 3  # segments: 2k = 6 decisions per MAV


def scenario(m: int, **sections: dict[str, Any]) -> Any:
    """A small error-free paper scenario (ideal radio) with send 1 J and receive 1000 J."""
    data: dict[str, Any] = {
        "terrain": {"kind": "grid", "rows": 6, "cols": 6, "spacing_m": 100.0},
        "mission": {"kind": "path", "segments": K},
        "swarm": {"size": m},
        "errors": {"recognition": 0.0, "advice": 0.0},
        "energy": {"radio": {"send_j": SEND_J, "receive_j": RECEIVE_J}},
        "run": {"seed": 7, "replications": 3},
    }
    for name, values in sections.items():
        data[name] = {**data.get(name, {}), **values}
    return scenario_from_dict(data)


def swarm_radio_j(record: Any) -> float:
    return record.energy_radio_j_per_mav * record.swarm_size


# ------------------------------------------------------------------ the keys


def test_keys_round_trip_and_sweep_as_dotted_keys() -> None:
    s = scenario(3)
    assert s.energy.radio.send_j == SEND_J
    assert s.energy.radio.receive_j == RECEIVE_J
    assert scenario_from_dict(scenario_to_dict(s)) == s
    # a sweep cell sets the nested key by its dotted name
    cell = replace_dotted(s, {"energy.radio.send_j": 0.25})
    assert cell.energy.radio.send_j == 0.25
    assert cell.energy.radio.receive_j == RECEIVE_J
    # the flat dotted spelling in a file names the same key
    flat = scenario_from_dict({"energy.radio.receive_j": 2.0})
    assert flat.energy.radio.receive_j == 2.0


def test_default_is_off() -> None:
    s = scenario_from_dict({})
    assert s.energy.radio.preset is None
    assert radio_costs_j(s.energy.radio) == (0.0, 0.0)


@pytest.mark.parametrize(
    ("radio", "key", "says"),
    [
        ({"send_j": -1.0}, "energy.radio.send_j", "-1.0 is out of range; allowed: a number >= 0"),
        ({"receive_j": ".inf"}, "energy.radio.receive_j", "is not a finite number"),
        ({"preset": "wifi"}, "energy.radio.preset", "allowed: feeney2001, cc2420 or null"),
        ({"sendj": 1}, "energy.radio.sendj", "did you mean energy.radio.send_j?"),
        ({"preset": "cc2420", "send_j": 0.1}, "energy.radio.send_j", "0 with a preset"),
        ({"preset": "cc2420", "message_bytes": 128}, "energy.radio.message_bytes", "at most 127"),
        ({"message_bytes": 0}, "energy.radio.message_bytes", "out of range"),
    ],
)
def test_bad_values_name_the_dotted_key(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], radio: dict[str, Any], key: str, says: str
) -> None:
    body = "\n".join(f"    {k}: {v}" for k, v in radio.items())
    path = tmp_path / "s.yaml"
    path.write_text(f"energy:\n  radio:\n{body}\n", encoding="utf-8")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert f"{key}: " in str(info.value)
    assert says in str(info.value)
    # the command line: one line naming the file and the key, exit 2, no traceback
    out = tmp_path / "run"
    assert main(["run", str(path), "-r", "1", "--quiet", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert key in err[0]
    assert says in err[0]
    assert "Traceback" not in err[0]
    assert not out.exists()  # nothing half-written


def test_override_names_the_key(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    path.write_text("swarm:\n  size: 3\n", encoding="utf-8")
    code = main(["run", str(path), "-r", "1", "--quiet", "--set", "energy.radio.send_j=.nan"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1
    assert "energy.radio.send_j" in err[0]
    assert "not a finite number" in err[0]


def test_java_model_refuses_radio_energy() -> None:
    with pytest.raises(ScenarioError, match=r"energy\.radio\.send_j: radio energy is counted"):
        scenario_from_dict(
            {"model": "mavsim-java", "energy": {"radio": {"send_j": 0.1}}, "swarm": {"size": 3}}
        )


def test_presets_follow_the_published_numbers() -> None:
    # Feeney and Nilsson 2001, broadcast: send 1.9 uJ/byte + 266 uJ, receive 0.5 + 56
    send, receive = preset_costs_j("feeney2001", 100)
    assert send == pytest.approx(456e-6)
    assert receive == pytest.approx(106e-6)
    # CC2420: 17.4 / 18.8 mA at 3 V, 32 us per byte, 6 header bytes on air
    send, receive = preset_costs_j("cc2420", 26)
    assert send == pytest.approx(17.4e-3 * 3 * 32 * 32e-6)
    assert receive == pytest.approx(18.8e-3 * 3 * 32 * 32e-6)
    s = scenario_from_dict({"energy": {"radio": {"preset": "feeney2001", "message_bytes": 100}}})
    assert radio_costs_j(s.energy.radio) == preset_costs_j("feeney2001", 100)


# ------------------------------------------------------------------ hand-counted messages


@pytest.mark.parametrize("engine", ["des", "fast"])
@pytest.mark.parametrize("m", [1, 2, 3])
def test_ideal_radio_counts_by_hand(engine: str, m: int) -> None:
    # each of the 2k decisions: m broadcasts, m (m - 1) receptions (a lone MAV still sends)
    res = simulate(scenario(m), engine=engine)
    assert res.engine == engine
    for r in res.records:
        assert r.success_all
        assert r.group_decisions == 2 * K
        sends, receptions = 2 * K * m, 2 * K * m * (m - 1)
        assert swarm_radio_j(r) == sends * SEND_J + receptions * RECEIVE_J
        assert r.messages_delivered == receptions
        # exactly known without errors: 2k (send_j + (m - 1) receive_j) per MAV
        assert r.energy_radio_j_per_mav_theory == 2 * K * (SEND_J + (m - 1) * RECEIVE_J)
        assert r.energy_radio_j_per_mav == pytest.approx(r.energy_radio_j_per_mav_theory)


def test_radio_energy_is_added_to_the_energy_columns() -> None:
    on = simulate(scenario(3), engine="des").records
    off = simulate(
        scenario(3, energy={"radio": {"send_j": 0.0, "receive_j": 0.0}}), engine="des"
    ).records
    for a, b in zip(on, off, strict=True):
        assert a.energy_j_per_mav == pytest.approx(b.energy_j_per_mav + a.energy_radio_j_per_mav)
        assert a.energy_j_swarm == pytest.approx(b.energy_j_swarm + swarm_radio_j(a))
        assert a.energy_j_per_mav_theory == pytest.approx(
            b.energy_j_per_mav_theory + a.energy_radio_j_per_mav_theory
        )
        assert b.energy_radio_j_per_mav == 0.0
        assert b.energy_radio_j_per_mav_theory == 0.0


def test_lost_messages_are_not_received() -> None:
    # loss 1: every copy is lost; each MAV still broadcasts, nobody receives
    res = simulate(scenario(3, radio={"loss": 1.0}), engine="des")
    for r in res.records:
        assert r.messages_sent == 2 * K * 6
        assert r.messages_delivered == 0
        assert swarm_radio_j(r) == 2 * K * 3 * SEND_J
        assert math.isnan(r.energy_radio_j_per_mav_theory)  # the radio is not ideal


def test_out_of_range_copies_are_not_received() -> None:
    # a line of 3 MAVs 2 m apart, range 3 m: the two ends (4 m) do not hear each other, so
    # each decision has 4 receptions (0-1, 1-0, 1-2, 2-1) instead of 6
    res = simulate(
        scenario(3, radio={"model": "disk", "range_m": 3.0}, swarm={"formation": "line"}),
        engine="des",
    )
    for r in res.records:
        assert r.messages_delivered == 2 * K * 4
        assert r.messages_lost == 2 * K * 2
        assert swarm_radio_j(r) == 2 * K * 3 * SEND_J + 2 * K * 4 * RECEIVE_J


def test_radio_energy_drains_the_battery() -> None:
    flight = simulate(
        scenario(3, energy={"radio": {"send_j": 0.0, "receive_j": 0.0}}), engine="des"
    ).records[0]
    # the battery holds the flight and hover energy and a little more, not the messages
    battery = scenario(3, swarm={"battery_j": flight.energy_j_per_mav + 1.0})
    r = simulate(battery, range(1), engine="des").records[0]
    assert r.mavs_battery_out == 3
    assert not r.success_any
    # without radio energy the same battery suffices
    free = replace_dotted(battery, {"energy.radio.send_j": 0.0, "energy.radio.receive_j": 0.0})
    assert simulate(free, range(1), engine="des").records[0].success_all


# ------------------------------------------------------------------ off changes nothing


def test_off_leaves_every_other_column_as_before() -> None:
    base = scenario(5, energy={"radio": {"send_j": 0.0, "receive_j": 0.0}}, errors={
        "recognition": 0.2, "advice": 0.2})  # fmt: skip
    default = scenario_from_dict({**scenario_to_dict(base), "energy": {"model": "difranco2016"}})
    for engine in ("des", "fast"):
        a = simulate(base, engine=engine).records
        b = simulate(default, engine=engine).records
        assert [astuple(x) for x in a] == [astuple(x) for x in b]
        assert all(x.energy_radio_j_per_mav == 0.0 for x in a)
    assert REPLICATION_FIELDS[-2:] == ("energy_radio_j_per_mav", "energy_radio_j_per_mav_theory")


def test_java_records_have_no_radio_energy() -> None:
    s = load_scenario(Path(__file__).resolve().parents[2] / "scenarios" / "java-grid10.yaml")
    for engine in ("des", "fast"):
        r = simulate(s, range(1), engine=engine).records[0]
        assert math.isnan(r.energy_radio_j_per_mav)


def test_summary_and_run_text_report_it(capsys: pytest.CaptureFixture[str]) -> None:
    from mavsim.analysis import summarize

    s = scenario(3)
    summary = summarize(simulate(s, engine="des").records, s)
    entry = summary["energy_radio_j_per_mav"]
    assert entry["mean"] == pytest.approx(2 * K * (SEND_J + 2 * RECEIVE_J))
    assert entry["theory"] == pytest.approx(entry["mean"])
    off = scenario_from_dict({})
    assert summarize(simulate(off, range(2), engine="des").records, off)[
        "energy_radio_j_per_mav"
    ]["theory"] is None  # fmt: skip


def test_replay_counts_the_message_energy() -> None:
    from mavsim import replay

    s = scenario(3, errors={"recognition": 0.2, "advice": 0.2}, decision={"on_error": "reroute"})
    plain = simulate(s, [1], engine="des").records[0]
    flight = replay.reconstruct(s, 1)
    # the observer changes nothing (NaN equal to NaN)
    for got, want in zip(astuple(flight.record), astuple(plain), strict=True):
        assert got == want or (got != got and want != want), (got, want)
    assert plain.energy_radio_j_per_mav > 0
    end = float(flight.energy_pieces[:, 1].max())
    assert flight.energy_j(end) == pytest.approx(plain.energy_j_swarm)
    instants = flight.energy_pieces[flight.energy_pieces[:, 0] == flight.energy_pieces[:, 1]]
    assert instants[:, 2].sum() == pytest.approx(swarm_radio_j(plain))


CONFIGS = {
    "disk-loss": {"radio": {"model": "disk", "range_m": 3.0, "loss": 0.3, "latency_s": 2.0}},
    "backtrack": {"decision": {"on_error": "backtrack"}},
    "merge": {"decision": {"on_error": "reroute", "merge": True, "tie_break": "random"}},
    "merge-lossy": {
        "decision": {"on_error": "reroute", "merge": True, "tie_break": "random"},
        "radio": {"loss": 0.2},
    },
}


@pytest.mark.parametrize("config", sorted(CONFIGS))
def test_every_delivered_copy_is_paid_once(config: str) -> None:
    # receive_j = 1, send_j = 0: the swarm's radio energy is the number of receptions,
    # which is every copy the radio delivered (late ones too), merges included
    from mavsim.models.paper.des import Replication
    from mavsim.sim.prepare import prepare

    changes = {
        "swarm": {"size": 7, "formation": "line"},
        "errors": {"recognition": 0.3, "advice": 0.3, "alternatives": "neighbours"},
        "energy": {"radio": {"send_j": 0.0, "receive_j": 1.0}},
        **CONFIGS[config],
    }
    s = scenario(7, **changes)
    prepared = prepare(s)
    merges = 0
    for r in range(8):
        rep = Replication(prepared, s, r)
        record = rep.run()
        merges += rep.merges
        assert swarm_radio_j(record) == pytest.approx(record.messages_delivered, abs=1e-9)
        assert record.messages_delivered + record.messages_lost == record.messages_sent
    if config.startswith("merge"):
        assert merges > 0  # the re-broadcast to newcomers is exercised


def test_every_reading_is_one_broadcast() -> None:
    # send_j = 1, receive_j = 0: one send per reading (no merges, no Byzantine MAVs)
    s = scenario(
        5,
        errors={"recognition": 0.3, "advice": 0.3},
        decision={"on_error": "backtrack"},
        energy={"radio": {"send_j": 1.0, "receive_j": 0.0}},
    )
    for r in simulate(s, range(6), engine="des").records:
        assert swarm_radio_j(r) == r.advice_readings + r.recognition_readings
