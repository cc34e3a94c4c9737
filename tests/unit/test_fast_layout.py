"""The paper fast kernel's memory layout: replications fastest, results as row-major."""

from __future__ import annotations

import numpy as np

from mavsim.models.paper.fast import _value_weights
from mavsim.sim.bulk import _BulkStreams
from mavsim.sim.rules import vote_weights
from mavsim.sim.streams import Streams
from mavsim.sim.vector import row_counts


def test_uniforms_come_with_the_replications_fastest_in_memory() -> None:
    reps = list(range(30))
    u = _BulkStreams(7, reps).uniforms("recognition", (4, 11))
    assert u.strides[0] == u.itemsize  # one draw of every replication is contiguous
    assert u[:, 2, :].flags.f_contiguous
    want = np.stack([Streams(7, r).get("recognition").random((4, 11)) for r in reps])
    assert np.array_equal(u, want)


def test_vote_weight_sums_do_not_depend_on_the_layout_of_the_readings() -> None:
    # numpy adds a row of floats pairwise in row-major order and one by one in the other:
    # the weighted kernel's sums must be those of the row-major layout whichever it gets
    rng = np.random.default_rng(3)
    m, n_rep, width = 11, 5000, 3
    probs = rng.uniform(0.01, 0.45, m)
    weights = vote_weights(probs)
    value_c = rng.integers(0, width, (n_rep, m))
    on_c = rng.random((n_rep, m)) < 0.9
    value_f, on_f = np.asfortranarray(value_c), np.asfortranarray(on_c)
    certain_c, odds_c = _value_weights(value_c, width, on_c, weights)
    certain_f, odds_f = _value_weights(value_f, width, on_f, weights)
    assert np.array_equal(certain_c, certain_f)
    assert np.array_equal(odds_c, odds_f)  # bit for bit, not approximately
    # and the row-major sums are the ones a plain row-major computation gives
    log_odds = np.broadcast_to(weights[1], (n_rep, m))
    want = np.where((value_c == 1) & on_c, log_odds, 0.0).sum(axis=1)
    assert np.array_equal(odds_c[:, 1], want)


def test_row_counts_equal_numpys_sums_in_every_layout() -> None:
    rng = np.random.default_rng(8)
    for cols in (1, 2, 11, 255, 256, 700):
        x = rng.random((301, cols)) < 0.4
        variants = [
            x,
            np.asfortranarray(x),
            x[::3, ::2],  # strided both ways
            x.T.copy().T,
            np.broadcast_to(x[:, :1], x.shape),  # one column shared by every MAV
            np.ones((5, cols), dtype=bool),  # a full row of up to 700: no byte overflow
            x[:0],
        ]
        for v in variants:
            got = row_counts(v)
            assert got.dtype == np.int64
            assert np.array_equal(got, v.sum(axis=1)), (cols, v.strides)
