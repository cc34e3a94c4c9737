"""The vectorised PCG64 draws of the fast engine's streams equal numpy's generator."""

from __future__ import annotations

import numpy as np
import pytest

from mavsim.sim import bulk
from mavsim.sim.streams import STREAM_ID, Streams


@pytest.mark.parametrize("seed", [0, 20210714, 2**63 - 1])
@pytest.mark.parametrize("count", [1, 5, 300])
def test_vectorised_doubles_equal_numpy(
    monkeypatch: pytest.MonkeyPatch, seed: int, count: int
) -> None:
    monkeypatch.setattr(bulk, "_DRAW_ROWS", 3)  # several row blocks
    reps = [0, 1, 2, 7, 1000, 2**31 - 1, 2**32 - 2]
    for name in ("advice", "recognition", "mission"):
        got = bulk._pcg64_doubles(bulk._pcg64_state_words_of(seed, reps, STREAM_ID[name]), count)
        want = np.stack([Streams(seed, r).get(name).random(count) for r in reps])
        assert np.array_equal(got, want), name


@pytest.mark.parametrize("vectorised", [True, False])
def test_uniforms_equal_streams_on_either_path(
    monkeypatch: pytest.MonkeyPatch, vectorised: bool
) -> None:
    if not vectorised:  # as on a numpy whose PCG64 the transcription does not match
        monkeypatch.setattr(bulk, "_draws_ok", lambda: False)
    reps = list(range(40, 75))
    got = bulk._BulkStreams(99, reps).uniforms("advice", (4, 3))
    want = np.stack([Streams(99, r).get("advice").random((4, 3)) for r in reps])
    assert got.shape == (len(reps), 4, 3)
    assert np.array_equal(got, want)
