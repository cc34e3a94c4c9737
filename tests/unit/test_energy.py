"""Power models: pinned values, E = P(s) d / s, hover, vectorisation, warnings."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from mavsim.errors import InputError
from mavsim.physics.energy import (
    POWER_MODELS,
    MavsimWarning,
    PowerModel,
    SpeedRangeWarning,
    get_power_model,
)


def difranco(s: float) -> float:
    """docs/model.md 3.6, written out term by term."""
    return (
        3.68380646e-3 * s**4
        + 2.25408188e-2 * s**3
        - 6.96241157e-1 * s**2
        + 3.29818812e-1 * s
        + 221.278607
    )


def zeng(v: float) -> float:
    """Zeng et al. 2019 eq. 12 in its published (cancellation-prone) form."""
    p0, pi, u_tip, v0, d0, rho, sol, area = 79.86, 88.63, 120.0, 4.03, 0.6, 1.225, 0.05, 0.503
    blade = p0 * (1 + 3 * v**2 / u_tip**2)
    induced = pi * math.sqrt(math.sqrt(1 + v**4 / (4 * v0**4)) - v**2 / (2 * v0**2))
    parasite = 0.5 * d0 * rho * sol * area * v**3
    return blade + induced + parasite


def test_models_and_names():
    assert POWER_MODELS == ("difranco2016", "zeng2019", "legacy_quadratic")
    for name in POWER_MODELS:
        model = get_power_model(name)
        assert isinstance(model, PowerModel)
        assert model.name == name


def test_unknown_model_is_an_input_error():
    with pytest.raises(InputError, match="allowed: difranco2016, zeng2019, legacy_quadratic"):
        get_power_model("dji")


def test_hover_powers_pinned():
    assert get_power_model("difranco2016").hover_power_w == pytest.approx(221.28, abs=5e-3)
    assert get_power_model("zeng2019").hover_power_w == pytest.approx(168.49, abs=1e-9)
    assert round(get_power_model("zeng2019").hover_power_w, 1) == 168.5
    # The original tool charged nothing for waiting.
    assert get_power_model("legacy_quadratic").hover_power_w == 0.0


@pytest.mark.parametrize("speed", [5.0, 10.0])
def test_difranco_points(speed):
    model = get_power_model("difranco2016")
    assert model.power_w(speed) == pytest.approx(difranco(speed), rel=1e-13)
    assert model.flight_energy_j(1000.0, speed) == pytest.approx(
        difranco(speed) * 1000.0 / speed, rel=1e-13
    )


def test_difranco_values_by_hand():
    # 625 a + 125 b + 25 c + 5 d + e with the docs/model.md coefficients.
    assert get_power_model("difranco2016").power_w(5.0) == pytest.approx(210.6416535, abs=1e-6)


@pytest.mark.parametrize("speed", [5.0, 10.0, 20.0])
def test_zeng_points(speed):
    assert get_power_model("zeng2019").power_w(speed) == pytest.approx(zeng(speed), rel=1e-12)


def test_zeng_is_stable_at_high_speed():
    # The induced term ~ Pi v0 / V; the stable form keeps full relative precision.
    v = 1e4
    model = get_power_model("zeng2019")
    expected_induced = 88.63 * math.sqrt(
        1.0 / (math.sqrt(1 + (v**2 / (2 * 4.03**2)) ** 2) + v**2 / (2 * 4.03**2))
    )
    blade = 79.86 * (1 + 3 * v**2 / 120.0**2)
    parasite = 0.5 * 0.6 * 1.225 * 0.05 * 0.503 * v**3
    assert model.power_w(v) - blade - parasite == pytest.approx(expected_induced, rel=1e-3)


def test_legacy_quadratic_is_the_original_formula():
    model = get_power_model("legacy_quadratic")
    # 0.95 * 25 - 20.4 * 5 + 130 = 51.75 J per metre at 5 m/s.
    assert model.flight_energy_j(1.0, 5.0) == pytest.approx(51.75, rel=1e-15)
    assert model.flight_energy_j(100.0, 5.0) == pytest.approx(5175.0, rel=1e-15)
    # 0.95 * 100 - 204 + 130 = 21 J/m at 10 m/s; no division by the speed.
    assert model.flight_energy_j(250.0, 10.0) == pytest.approx(250 * 21.0, rel=1e-15)
    # power_w is defined so that E = P d / s holds.
    assert model.power_w(5.0) == pytest.approx(5 * 51.75, rel=1e-15)


@pytest.mark.parametrize("name", POWER_MODELS)
def test_energy_is_power_times_time(name):
    model = get_power_model(name)
    for d, s in [(100.0, 5.0), (37.5, 2.5), (1234.0, 12.0)]:
        assert model.flight_energy_j(d, s) == pytest.approx(model.power_w(s) * d / s, rel=1e-12)
    assert model.flight_energy_j(0.0, 5.0) == 0.0
    assert model.hover_energy_j(10.0) == pytest.approx(model.hover_power_w * 10.0)
    assert model.hover_power_w == model.power_w(0.0)


@pytest.mark.parametrize("name", POWER_MODELS)
def test_vectorised_equals_scalar(name):
    model = get_power_model(name)
    speeds = np.array([0.5, 3.0, 5.0, 9.0, 14.0])
    dists = np.array([10.0, 20.0, 0.0, 100.0, 7.0])
    p = model.power_w(speeds)
    e = model.flight_energy_j(dists, speeds)
    assert isinstance(p, np.ndarray)
    assert p.shape == (5,)
    np.testing.assert_allclose(p, [model.power_w(float(s)) for s in speeds], rtol=1e-14)
    np.testing.assert_allclose(
        e,
        [model.flight_energy_j(float(d), float(s)) for d, s in zip(dists, speeds, strict=True)],
        rtol=1e-14,
    )
    # Broadcasting a scalar speed over many legs.
    np.testing.assert_allclose(model.flight_energy_j(dists, 5.0), dists * model.power_w(5.0) / 5)
    np.testing.assert_allclose(
        model.hover_energy_j(np.array([1.0, 2.0])), [model.hover_power_w, 2 * model.hover_power_w]
    )
    assert isinstance(model.power_w(5.0), float)
    assert isinstance(model.flight_energy_j(1.0, 5.0), float)


def test_difranco_warns_outside_its_fit():
    model = get_power_model("difranco2016")
    with pytest.warns(SpeedRangeWarning, match="valid for 0-15 m/s; speed 16 m/s"):
        model.power_w(16.0)
    with pytest.warns(MavsimWarning):
        model.flight_energy_j(np.array([10.0, 100.0]), np.array([5.0, 20.0]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        model.power_w(15.0)
        model.power_w(np.linspace(0, 15, 31))
        get_power_model("zeng2019").power_w(40.0)
        get_power_model("legacy_quadratic").power_w(40.0)


@pytest.mark.parametrize("name", POWER_MODELS)
def test_bad_arguments(name):
    model = get_power_model(name)
    with pytest.raises(ValueError, match="speed must be >= 0"):
        model.power_w(-1.0)
    with pytest.raises(ValueError, match="flight speed must be > 0"):
        model.flight_energy_j(10.0, 0.0)
    with pytest.raises(ValueError, match="distance must be >= 0"):
        model.flight_energy_j(-10.0, 5.0)
    with pytest.raises(ValueError, match="hover time"):
        model.hover_energy_j(-1.0)


def test_difranco_minimum_power_speed_is_inside_the_fit():
    # The fitted curve dips below hover and has its minimum-power speed near 8 m/s.
    model = get_power_model("difranco2016")
    s = np.linspace(0, 15, 1501)
    s_min = s[np.argmin(model.power_w(s))]
    assert 7.0 < s_min < 9.5
    assert model.power_w(s_min) < model.hover_power_w
