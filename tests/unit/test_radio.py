"""Radio models: propagation, loss, blackouts, counters and the order of random draws."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from mavsim.physics.radio import (
    RADIO_MODELS,
    log_distance_range_m,
    log_distance_rx_dbm,
    make_radio,
)
from mavsim.scenario import BlackoutSpec, RadioSpec

NS3 = {"tx_power_dbm": 16.0206, "exponent": 3.0, "reference_m": 1.0, "reference_loss_db": 46.6777}


def rng(seed: int = 0) -> np.random.Generator:
    return np.random.default_rng(seed)


def line(*xs: float) -> np.ndarray:
    return np.array([[x, 0.0] for x in xs])


def test_models():
    assert RADIO_MODELS == ("ideal", "disk", "log_distance")
    with pytest.raises(ValueError, match="unknown model"):
        make_radio(RadioSpec(model="wifi"), None)


def test_ideal_always_delivers_and_counts():
    radio = make_radio(RadioSpec(), None)
    assert radio.range_m == math.inf
    assert radio.delivered((0, 0), (1e6, 1e6), 0.0)
    ok = radio.deliver_many((0, 0), line(1, 1e3, 1e9), 5.0)
    assert ok.tolist() == [True, True, True]
    assert radio.counts() == (4, 4, 0)
    assert (radio.sent, radio.delivered_count, radio.lost) == (4, 4, 0)


def test_disk_range_is_inclusive():
    radio = make_radio(RadioSpec(model="disk", range_m=50.0), None)
    assert radio.range_m == 50.0
    ok = radio.deliver_many(
        (10.0, 10.0), np.array([[10, 60], [10, 60.001], [40, 50], [-30, 10]]), 0
    )
    # distances 50, 50.001, 50 (3-4-5 triangle), 40
    assert ok.tolist() == [True, False, True, True]
    assert radio.counts() == (4, 3, 1)
    assert not radio.delivered((0, 0), (0, 51), 1.0)


def test_log_distance_formula_matches_ns3():
    # ns-3 LogDistancePropagationLossModel at 100 m: 16.0206 - 46.6777 - 30 log10(100).
    assert log_distance_rx_dbm(100.0, **NS3) == pytest.approx(16.0206 - 46.6777 - 60.0)
    # Below the reference distance the reference loss applies.
    assert log_distance_rx_dbm(0.25, **NS3) == pytest.approx(16.0206 - 46.6777)
    assert log_distance_rx_dbm(0.0, **NS3) == pytest.approx(16.0206 - 46.6777)
    rx = log_distance_rx_dbm(np.array([1.0, 10.0, 1000.0]), **NS3)
    np.testing.assert_allclose(rx, 16.0206 - 46.6777 - 30 * np.array([0.0, 1.0, 3.0]))


def test_log_distance_range_with_defaults():
    expected = 10 ** ((16.0206 + 101.0 - 46.6777) / 30.0)
    radio = make_radio(RadioSpec(model="log_distance"), None)
    assert radio.range_m == pytest.approx(expected, rel=1e-12)
    assert radio.range_m == pytest.approx(221.19, abs=0.01)
    ok = radio.deliver_many((0, 0), line(0.5, 100, expected * 0.999, expected * 1.001, 400), 0.0)
    assert ok.tolist() == [True, True, True, False, False]
    # No margin even at the reference distance: nothing ever arrives.
    assert log_distance_range_m(rx_sensitivity_dbm=0.0, **NS3) == 0.0


def test_log_distance_range_follows_exponent_and_power():
    spec = RadioSpec(
        model="log_distance",
        exponent=2.0,
        tx_power_dbm=20.0,
        rx_sensitivity_dbm=-90.0,
        reference_m=2.0,
    )
    radio = make_radio(spec, None)
    assert radio.range_m == pytest.approx(2.0 * 10 ** ((20 + 90 - 46.6777) / 20.0))


def test_shadowing_delivery_probability():
    sigma = 6.0
    spec = RadioSpec(model="log_distance", shadowing_sigma_db=sigma)
    radio = make_radio(spec, rng(11))
    # At a distance with a mean margin of one sigma, P(delivery) = Phi(1).
    margin_db = sigma
    d = 10 ** ((16.0206 + 101.0 - 46.6777 - margin_db) / 30.0)
    n = 40_000
    ok = radio.deliver_many((0, 0), np.tile([d, 0.0], (n, 1)), 0.0)
    p = stats.norm.cdf(1.0)
    assert abs(ok.mean() - p) < 4 * math.sqrt(p * (1 - p) / n)
    # At the median range half of the messages pass.
    ok = radio.deliver_many((0, 0), np.tile([radio.range_m, 0.0], (n, 1)), 0.0)
    assert abs(ok.mean() - 0.5) < 4 * math.sqrt(0.25 / n)
    assert radio.counts() == (2 * n, radio.delivered_count, 2 * n - radio.delivered_count)


@pytest.mark.parametrize("loss", [0.1, 0.5, 0.9])
def test_loss_probability(loss):
    radio = make_radio(RadioSpec(loss=loss), rng(3))
    n = 20_000
    ok = radio.deliver_many((0, 0), np.zeros((n, 2)), 0.0)
    assert abs(ok.mean() - (1 - loss)) < 4 * math.sqrt(loss * (1 - loss) / n)
    assert radio.lost == n - int(ok.sum())


def test_loss_one_delivers_nothing():
    radio = make_radio(RadioSpec(model="disk", loss=1.0), rng())
    assert not radio.deliver_many((0, 0), np.zeros((100, 2)), 0.0).any()
    assert radio.counts() == (100, 0, 100)


def test_loss_applies_after_propagation():
    radio = make_radio(RadioSpec(model="disk", range_m=10.0, loss=0.5), rng(5))
    out = radio.deliver_many((0, 0), np.tile([20.0, 0.0], (1000, 1)), 0.0)
    assert not out.any()


def test_blackouts():
    radio = make_radio(RadioSpec(), None, [BlackoutSpec(start_s=10.0, end_s=20.0), (30.0, 31.0)])
    assert radio.blackouts == ((10.0, 20.0), (30.0, 31.0))
    times = [9.999, 10.0, 15.0, 19.999, 20.0, 30.5, 31.0]
    got = [radio.delivered((0, 0), (1, 0), t) for t in times]
    assert got == [True, False, False, False, True, False, True]
    assert radio.counts() == (7, 3, 4)
    assert radio.blacked_out == 4
    assert not radio.deliver_many((0, 0), line(1, 2, 3), 12.0).any()
    assert radio.lost == 7


def test_bad_blackout_rejected():
    with pytest.raises(ValueError, match="ends before it starts"):
        make_radio(RadioSpec(), None, [(5.0, 1.0)])
    # An empty window is no blackout.
    assert make_radio(RadioSpec(), None, [(5.0, 5.0)]).blackouts == ()


def test_latency_and_loss_properties():
    radio = make_radio(RadioSpec(latency_s=0.02, loss=0.1), rng())
    assert radio.latency_s == 0.02
    assert radio.loss == 0.1


def test_random_radio_needs_a_generator():
    with pytest.raises(ValueError, match="radio"):
        make_radio(RadioSpec(loss=0.1), None)
    with pytest.raises(ValueError, match="radio"):
        make_radio(RadioSpec(model="log_distance", shadowing_sigma_db=2.0), None)


SPECS = [
    RadioSpec(loss=0.3),
    RadioSpec(model="disk", range_m=30.0, loss=0.2),
    RadioSpec(model="log_distance", shadowing_sigma_db=8.0),
    RadioSpec(model="log_distance", shadowing_sigma_db=8.0, loss=0.25),
]


@pytest.mark.parametrize("spec", SPECS)
def test_deliver_many_equals_one_at_a_time(spec):
    g = rng(21)
    receivers = g.uniform(-300, 300, size=(200, 2))
    batch = make_radio(spec, rng(8)).deliver_many((1.0, 2.0), receivers, 3.0)
    single = make_radio(spec, rng(8))
    one = [single.delivered((1.0, 2.0), r, 3.0) for r in receivers]
    assert batch.tolist() == one
    assert 0 < sum(one) < len(one)


@pytest.mark.parametrize("spec", SPECS)
def test_draws_per_message_are_fixed(spec):
    draws = int(spec.loss > 0) + int(spec.shadowing_sigma_db > 0 and spec.model == "log_distance")
    g = rng(4)
    radio = make_radio(spec, g, [(1.0, 2.0)])
    radio.deliver_many((0, 0), rng(1).uniform(0, 500, size=(17, 2)), 0.0)
    radio.deliver_many((0, 0), line(1, 2, 3), 1.5)  # blacked out: still draws
    reference = rng(4)
    reference.random(20 * draws)
    assert g.random() == reference.random()


def test_blackout_does_not_shift_later_draws():
    spec = RadioSpec(model="disk", range_m=100.0, loss=0.5)
    receivers = rng(2).uniform(0, 120, size=(50, 2))
    with_b = make_radio(spec, rng(9), [(0.0, 1.0)])
    without = make_radio(spec, rng(9))
    with_b.deliver_many((0, 0), receivers, 0.5)
    without.deliver_many((0, 0), receivers, 0.5)
    assert (
        with_b.deliver_many((0, 0), receivers, 2.0).tolist()
        == without.deliver_many((0, 0), receivers, 2.0).tolist()
    )


def test_same_seed_same_outcomes():
    spec = RadioSpec(model="log_distance", shadowing_sigma_db=4.0, loss=0.1)
    receivers = rng(2).uniform(0, 300, size=(100, 2))
    a = make_radio(spec, rng(5)).deliver_many((0, 0), receivers, 0.0)
    b = make_radio(spec, rng(5)).deliver_many((0, 0), receivers, 0.0)
    c = make_radio(spec, rng(6)).deliver_many((0, 0), receivers, 0.0)
    assert a.tolist() == b.tolist()
    assert a.tolist() != c.tolist()


def test_empty_broadcast():
    radio = make_radio(RadioSpec(loss=0.5), rng())
    assert radio.deliver_many((0, 0), np.empty((0, 2)), 0.0).shape == (0,)
    assert radio.counts() == (0, 0, 0)
