"""Named random streams: reproducible, independent, stable seeds for sweep cells."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import REPO

from mavsim.sim.streams import (
    MAX_REPLICATION,
    SHARED_KEY,
    STREAM_ID,
    Streams,
    cell_seed,
    plan_stream,
)

NAMES = (
    "advice",
    "recognition",
    "radio",
    "mission",
    "landmarks",
    "ties",
    "faults",
    "correlation",
    "byzantine",
    "unequal",
)


def test_stream_names_are_the_contract():
    assert tuple(STREAM_ID) == NAMES
    assert len(set(STREAM_ID.values())) == len(NAMES)
    # The numbers are part of reproducibility: renumbering would change every record.
    assert dict(STREAM_ID) == {name: i for i, name in enumerate(NAMES)}
    with pytest.raises(TypeError):
        STREAM_ID["advice"] = 9  # type: ignore[index]


def test_stream_is_the_seed_sequence_of_the_contract():
    # Built independently from the documented recipe.
    for name in NAMES:
        ss = np.random.SeedSequence(12345, spawn_key=(7, STREAM_ID[name]))
        expected = np.random.Generator(np.random.PCG64(ss)).random(5)
        np.testing.assert_array_equal(Streams(12345, 7).get(name).random(5), expected)


def test_same_seed_and_replication_give_same_draws():
    a, b = Streams(42, 3), Streams(42, 3)
    for name in NAMES:
        np.testing.assert_array_equal(a.get(name).random(100), b.get(name).random(100))


def test_different_replication_or_seed_gives_different_draws():
    base = Streams(42, 3).get("advice").random(20)
    assert not np.array_equal(base, Streams(42, 4).get("advice").random(20))
    assert not np.array_equal(base, Streams(43, 3).get("advice").random(20))


def test_get_is_cached_and_draws_continue():
    s = Streams(1, 0)
    g = s.get("ties")
    assert s.get("ties") is g
    first = g.random(3)
    again = Streams(1, 0).get("ties").random(6)
    np.testing.assert_array_equal(np.concatenate([first, s.get("ties").random(3)]), again)


def test_names_are_independent():
    s = Streams(2024, 0)
    draws = {name: s.get(name).random(20_000) for name in NAMES}
    for i, a in enumerate(NAMES):
        for b in NAMES[i + 1 :]:
            assert not np.array_equal(draws[a][:10], draws[b][:10])
            # Pearson correlation of independent uniforms: sd 1/sqrt(n) = 0.007.
            r = np.corrcoef(draws[a], draws[b])[0, 1]
            assert abs(r) < 0.035, (a, b, r)


def test_using_one_stream_does_not_change_another():
    busy = Streams(99, 5)
    busy.get("radio").random(10_000)
    busy.get("advice").integers(0, 10, size=333)
    fresh = Streams(99, 5)
    np.testing.assert_array_equal(busy.get("mission").random(50), fresh.get("mission").random(50))


def test_unknown_name_rejected():
    with pytest.raises(ValueError, match="unknown random stream 'weather'"):
        Streams(1, 0).get("weather")
    with pytest.raises(ValueError, match="allowed: advice"):
        plan_stream(1, "weather")


@pytest.mark.parametrize("rep", [-1, MAX_REPLICATION + 1, 1.5, True])
def test_bad_replication_rejected(rep):
    with pytest.raises(ValueError, match="replication"):
        Streams(1, rep)


@pytest.mark.parametrize("seed", [-1, 2.0, "1"])
def test_bad_seed_rejected(seed):
    with pytest.raises(ValueError, match="seed"):
        Streams(seed, 0)


def test_numpy_integers_accepted():
    a = Streams(np.int64(5), np.int32(2)).get("advice").random(3)
    np.testing.assert_array_equal(a, Streams(5, 2).get("advice").random(3))


def test_shared_stream_ignores_replication_and_differs_from_replication_streams():
    a = Streams(7, 0).shared("mission").random(10)
    b = Streams(7, 123).shared("mission").random(10)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, plan_stream(7, "mission").random(10))
    # Fresh each call: starts from the beginning.
    s = Streams(7, 0)
    s.shared("mission").random(4)
    np.testing.assert_array_equal(s.shared("mission").random(10), a)
    for rep in (0, 1, SHARED_KEY - 1):
        assert not np.array_equal(a, Streams(7, rep).get("mission").random(10))
    assert not np.array_equal(a, plan_stream(8, "mission").random(10))


def test_cell_seed_is_stable_and_distinguishes_cells():
    k1 = "errors.recognition=0.1;swarm.size=5"
    k2 = "errors.recognition=0.1;swarm.size=7"
    assert cell_seed(12345, k1) == cell_seed(12345, k1)
    assert cell_seed(12345, k1) != cell_seed(12345, k2)
    assert cell_seed(12345, k1) != cell_seed(12346, k1)
    seeds = {cell_seed(1, f"swarm.size={m}") for m in range(1000)}
    assert len(seeds) == 1000
    assert all(0 <= s < 2**63 for s in seeds)
    # A mapping is canonicalised: key order does not matter.
    assert cell_seed(3, {"a": 1, "b": 2.5}) == cell_seed(3, {"b": 2.5, "a": 1})
    assert cell_seed(3, {"a": 1, "b": 2.5}) == cell_seed(3, '{"a":1,"b":2.5}')
    Streams(cell_seed(1, k1), 0).get("advice")  # usable as a root seed


def test_cell_seed_does_not_depend_on_the_process():
    # Python's hash() is randomised per process; cell_seed must not be.
    code = "from mavsim.sim.streams import cell_seed; print(cell_seed(12345, 'swarm.size=5'))"
    outs = set()
    for hashseed in ("1", "2"):
        env = dict(os.environ, PYTHONHASHSEED=hashseed)
        out = subprocess.run(
            [sys.executable, "-c", code],
            capture_output=True,
            text=True,
            env=env,
            cwd=REPO,
            check=True,
        )
        outs.add(int(out.stdout))
    assert outs == {cell_seed(12345, "swarm.size=5")}
