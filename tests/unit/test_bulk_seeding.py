"""Bulk seeding: numpy's public state setter by default, the ctypes write only when asked.

Both paths, and the fallback from a ``SeedSequence`` that the transcription no longer
matches, give exactly the draws of :class:`mavsim.sim.streams.Streams`.
"""

from __future__ import annotations

import numpy as np
import pytest

from mavsim.errors import InputError
from mavsim.scenario import scenario_from_dict
from mavsim.sim import bulk, simulate
from mavsim.sim.streams import STREAM_ID, Streams

SEED = 20210714
REPS = [0, 3, 99, 4096]


def _no_ctypes(_bits: object) -> None:
    raise AssertionError("the default path touched the PCG64 layout")


def _assert_streams(b: bulk._BulkStreams) -> None:
    for name in ("advice", "recognition", "mission"):
        block = b.uniforms(name, (2, 3))
        for i, r in enumerate(REPS):
            assert np.array_equal(block[i], Streams(SEED, r).get(name).random((2, 3)))
    got = [g.random() for g in b.each("ties")]
    assert got == [Streams(SEED, r).get("ties").random() for r in REPS]


def test_the_default_path_never_writes_into_the_pcg64_layout(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.delenv(bulk.SEEDING_ENV, raising=False)
    monkeypatch.setattr(bulk, "_pcg64_state_words", _no_ctypes)
    b = bulk._BulkStreams(SEED, REPS)
    assert b.path == "public"
    _assert_streams(b)


def test_a_fast_run_by_default_writes_no_state_in_place(monkeypatch: pytest.MonkeyPatch) -> None:
    """The paper fast engine seeds advice, recognition and mission in bulk."""
    monkeypatch.delenv(bulk.SEEDING_ENV, raising=False)
    monkeypatch.setattr(bulk, "_pcg64_state_words", _no_ctypes)
    scn = scenario_from_dict(
        {
            "terrain": {"kind": "grid", "rows": 5, "cols": 5, "spacing_m": 100.0},
            "mission": {"kind": "path", "segments": 3},
            "swarm": {"size": 5},
            "errors": {"recognition": 0.2, "advice": 0.2},
            "run": {"seed": SEED, "replications": 20},
        }
    )
    public = simulate(scn, engine="fast").records
    monkeypatch.undo()
    monkeypatch.setenv(bulk.SEEDING_ENV, "ctypes")
    assert simulate(scn, engine="fast").records == public


def test_ctypes_is_opt_in_and_gives_the_same_draws(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(bulk.SEEDING_ENV, "ctypes")
    b = bulk._BulkStreams(SEED, REPS)
    assert b.path == "ctypes"
    _assert_streams(b)


def test_an_unknown_numpy_falls_back_to_the_public_path(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(bulk, "_numpy_version", lambda: (3, 1))
    monkeypatch.setattr(bulk, "_pcg64_state_words", _no_ctypes)
    with pytest.warns(RuntimeWarning, match="outside the versions"):
        b = bulk._BulkStreams(SEED, REPS, seeding="ctypes")
    assert b.path == "public"
    _assert_streams(b)


def test_a_failed_layout_check_falls_back_to_the_public_path(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(bulk, "_pcg64_state_words", lambda _bits: None)
    with pytest.warns(RuntimeWarning, match="failed its check"):
        b = bulk._BulkStreams(SEED, REPS, seeding="ctypes")
    assert b.path == "public"
    _assert_streams(b)


def test_a_changed_seed_sequence_is_asked_directly(monkeypatch: pytest.MonkeyPatch) -> None:
    """Were numpy's SeedSequence to change, the transcription's self-check sends every
    state to SeedSequence itself, so the draws stay those of Streams."""

    def wrong(seed: int, reps: list[int], stream_id: int) -> list[tuple[int, int]]:
        return [(1, 1) for _ in reps]

    monkeypatch.setattr(bulk, "_pcg64_states", wrong)
    bulk._transcription_ok.cache_clear()
    try:
        for seeding in bulk.SEEDING_PATHS:
            b = bulk._BulkStreams(SEED, REPS, seeding=seeding)
            assert b.path == "public"  # the in-place path needs the transcription
            _assert_streams(b)
    finally:
        monkeypatch.undo()
        bulk._transcription_ok.cache_clear()
    assert bulk._transcription_ok()  # this numpy's SeedSequence is the transcribed one


def test_an_unknown_seeding_path_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(bulk.SEEDING_ENV, "fastest")
    with pytest.raises(InputError, match=r"MAVSIM_SEEDING: unknown seeding path 'fastest'; "):
        bulk._BulkStreams(SEED, REPS)


def test_every_stream_name_is_seeded() -> None:
    b = bulk._BulkStreams(SEED, [7], seeding="public")
    for name in STREAM_ID:
        assert np.array_equal(b.uniforms(name, (4,))[0], Streams(SEED, 7).get(name).random(4))
