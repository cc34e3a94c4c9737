"""Flight and hover power models P(s) and the energy they imply (docs/model.md 3.6).

A power model gives the electrical power P(s) in watts that a MAV draws when flying at
speed s (m/s). Flying a straight leg of length d at speed s takes d / s seconds and costs

    E = P(s) d / s   (J),

and hovering (waiting during a vote window) for t seconds costs P(0) t. The exception is
``legacy_quadratic``, the original Java MAVSIM formula, whose energy for a distance d is
``d (0.95 s^2 - 20.4 s + 130)`` with no division by s; it is exposed with
``power_w(s) = s (0.95 s^2 - 20.4 s + 130)`` so that E = P d / s holds for it too. The
original had no hover cost, so its ``hover_power_w`` is 0.

Models
------
``difranco2016``
    Polynomial fit for a 3DR IRIS+ quadrotor (Di Franco and Buttazzo, 2016); fitted on
    0-15 m/s, so speeds outside that range raise a :class:`SpeedRangeWarning`.
``zeng2019``
    Rotary-wing propulsion power (Zeng, Xu and Zhang, IEEE Trans. Wireless Commun. 18(4),
    2019, eq. 12): blade profile, induced and parasite power.
``legacy_quadratic``
    The original tool's per-metre energy.

All methods accept a float or a numpy array; a float gives a float, an array an array.
"""

from __future__ import annotations

import math
import warnings
from abc import ABC, abstractmethod
from typing import Any, ClassVar, overload

import numpy as np
from numpy.typing import NDArray

from mavsim.errors import InputError, MavsimWarning

FloatArray = NDArray[np.float64]


class SpeedRangeWarning(MavsimWarning):
    """A speed outside the range that a power model was fitted or derived for."""


class PowerModel(ABC):
    """A power model P(s): watts drawn at speed s (m/s).

    Subclasses implement :meth:`_power` on a float64 array; the public methods handle
    scalars, arrays and the speed-range check.

    Attributes
    ----------
    name : str
        The name used in scenarios (``energy.model``).
    valid_speed_range_mps : tuple of float
        Closed interval of speeds the model is valid for; outside it a
        :class:`SpeedRangeWarning` is issued.
    """

    name: ClassVar[str]
    valid_speed_range_mps: ClassVar[tuple[float, float]] = (0.0, math.inf)

    @abstractmethod
    def _power(self, speed_mps: FloatArray) -> FloatArray:
        """P(s) in W for an array of speeds (no validation)."""

    def _check_speed(self, s: FloatArray) -> None:
        if np.any(s < 0) or np.any(np.isnan(s)):
            raise ValueError(f"{self.name}: speed must be >= 0 m/s, got {s.min()!r}")
        lo, hi = self.valid_speed_range_mps
        if np.any(s < lo) or np.any(s > hi):
            warnings.warn(
                f"energy model {self.name} is valid for {lo:g}-{hi:g} m/s; "
                f"speed {float(s.max() if np.any(s > hi) else s.min()):g} m/s is outside",
                SpeedRangeWarning,
                stacklevel=3,
            )

    @overload
    def power_w(self, speed_mps: float) -> float: ...
    @overload
    def power_w(self, speed_mps: NDArray[Any]) -> FloatArray: ...
    def power_w(self, speed_mps: float | NDArray[Any]) -> float | FloatArray:
        """Electrical power drawn at `speed_mps` (W).

        Parameters
        ----------
        speed_mps : float or ndarray
            Speed(s), >= 0.

        Returns
        -------
        float or ndarray
            P(s) in watts, same shape as the input.
        """
        s = np.asarray(speed_mps, dtype=np.float64)
        self._check_speed(s)
        p = self._power(s)
        return float(p) if p.ndim == 0 else p

    @property
    def hover_power_w(self) -> float:
        """Power while hovering, P(0) (W)."""
        return float(self._power(np.asarray(0.0)))

    @overload
    def flight_energy_j(self, distance_m: float, speed_mps: float) -> float: ...
    @overload
    def flight_energy_j(
        self, distance_m: NDArray[Any], speed_mps: NDArray[Any] | float
    ) -> FloatArray: ...
    @overload
    def flight_energy_j(self, distance_m: float, speed_mps: NDArray[Any]) -> FloatArray: ...
    def flight_energy_j(
        self, distance_m: float | NDArray[Any], speed_mps: float | NDArray[Any]
    ) -> float | FloatArray:
        """Energy to fly `distance_m` at `speed_mps`: E = P(s) d / s (J).

        Parameters
        ----------
        distance_m : float or ndarray
            Leg length(s), >= 0.
        speed_mps : float or ndarray
            Cruise speed(s), > 0 (broadcast against `distance_m`).

        Returns
        -------
        float or ndarray
            Energy in joules.

        Raises
        ------
        ValueError
            For a negative distance or a speed <= 0.
        """
        d = np.asarray(distance_m, dtype=np.float64)
        s = np.asarray(speed_mps, dtype=np.float64)
        if np.any(d < 0) or np.any(np.isnan(d)):
            raise ValueError(f"{self.name}: distance must be >= 0 m")
        if np.any(s <= 0):
            raise ValueError(f"{self.name}: flight speed must be > 0 m/s")
        self._check_speed(s)
        e = self._energy_per_m(s) * d
        return float(e) if e.ndim == 0 else e

    def _energy_per_m(self, s: FloatArray) -> FloatArray:
        """Energy per metre at speed s, P(s) / s (J/m)."""
        return self._power(s) / s

    @overload
    def hover_energy_j(self, time_s: float) -> float: ...
    @overload
    def hover_energy_j(self, time_s: NDArray[Any]) -> FloatArray: ...
    def hover_energy_j(self, time_s: float | NDArray[Any]) -> float | FloatArray:
        """Energy to hover for `time_s` seconds: P(0) t (J)."""
        t = np.asarray(time_s, dtype=np.float64)
        if np.any(t < 0):
            raise ValueError(f"{self.name}: hover time must be >= 0 s")
        e = self.hover_power_w * t
        return float(e) if e.ndim == 0 else e

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


class DiFranco2016(PowerModel):
    """3DR IRIS+ polynomial fit (Di Franco and Buttazzo, 2016); hover 221.28 W.

    P(s) = 3.68380646e-3 s^4 + 2.25408188e-2 s^3 - 6.96241157e-1 s^2
           + 3.29818812e-1 s + 221.278607, fitted for 0-15 m/s.
    """

    name = "difranco2016"
    valid_speed_range_mps = (0.0, 15.0)
    #: Coefficients, highest degree first (``numpy.polyval`` order).
    COEFFS: ClassVar[tuple[float, ...]] = (
        3.68380646e-3,
        2.25408188e-2,
        -6.96241157e-1,
        3.29818812e-1,
        221.278607,
    )

    def _power(self, speed_mps: FloatArray) -> FloatArray:
        return np.asarray(np.polyval(self.COEFFS, speed_mps), dtype=np.float64)


class Zeng2019(PowerModel):
    """Rotary-wing propulsion power (Zeng, Xu and Zhang, 2019, eq. 12); hover 168.49 W.

    P(V) = P0 (1 + 3 V^2 / U_tip^2)
           + Pi (sqrt(1 + V^4 / (4 v0^4)) - V^2 / (2 v0^2))^(1/2)
           + 0.5 d0 rho s A V^3.

    The induced term is evaluated as ``(1 / (sqrt(1 + x^2) + x))^(1/2)`` with
    ``x = V^2 / (2 v0^2)``, algebraically equal and free of cancellation at high speed.
    """

    name = "zeng2019"
    P0_W: ClassVar[float] = 79.86  # blade profile power in hover
    PI_W: ClassVar[float] = 88.63  # induced power in hover
    U_TIP_MPS: ClassVar[float] = 120.0  # rotor blade tip speed
    V0_MPS: ClassVar[float] = 4.03  # mean rotor induced velocity in hover
    D0: ClassVar[float] = 0.6  # fuselage drag ratio
    RHO_KG_M3: ClassVar[float] = 1.225  # air density
    SOLIDITY: ClassVar[float] = 0.05  # rotor solidity s
    AREA_M2: ClassVar[float] = 0.503  # rotor disc area A

    def _power(self, speed_mps: FloatArray) -> FloatArray:
        v = speed_mps
        blade = self.P0_W * (1.0 + 3.0 * v**2 / self.U_TIP_MPS**2)
        x = v**2 / (2.0 * self.V0_MPS**2)
        induced = self.PI_W * np.sqrt(1.0 / (np.sqrt(1.0 + x**2) + x))
        parasite = 0.5 * self.D0 * self.RHO_KG_M3 * self.SOLIDITY * self.AREA_M2 * v**3
        return np.asarray(blade + induced + parasite, dtype=np.float64)


class LegacyQuadratic(PowerModel):
    """The original Java MAVSIM energy: d (0.95 s^2 - 20.4 s + 130) for a distance d.

    There is no division by s in the original, so this model defines
    ``power_w(s) = s (0.95 s^2 - 20.4 s + 130)`` to keep E = P(s) d / s, and
    :meth:`flight_energy_j` evaluates the original per-metre polynomial directly. The
    original charged nothing for waiting: ``hover_power_w`` is 0 (P(0) of this
    definition).
    """

    name = "legacy_quadratic"

    @staticmethod
    def _per_m(s: FloatArray) -> FloatArray:
        return np.asarray(0.95 * s**2 - 20.4 * s + 130.0, dtype=np.float64)

    def _power(self, speed_mps: FloatArray) -> FloatArray:
        return np.asarray(speed_mps * self._per_m(speed_mps), dtype=np.float64)

    def _energy_per_m(self, s: FloatArray) -> FloatArray:
        return self._per_m(s)


_MODELS: dict[str, PowerModel] = {
    m.name: m for m in (DiFranco2016(), Zeng2019(), LegacyQuadratic())
}

#: Names accepted by :func:`get_power_model` (``energy.model`` in a scenario).
POWER_MODELS: tuple[str, ...] = tuple(_MODELS)


def get_power_model(name: str) -> PowerModel:
    """The power model called `name` (models are stateless and shared).

    Parameters
    ----------
    name : str
        ``difranco2016``, ``zeng2019`` or ``legacy_quadratic``.

    Raises
    ------
    InputError
        For an unknown name, listing the allowed ones.
    """
    try:
        return _MODELS[name]
    except KeyError:
        raise InputError(
            f"energy.model: unknown power model {name!r}; allowed: {', '.join(POWER_MODELS)}"
        ) from None


__all__ = [
    "POWER_MODELS",
    "DiFranco2016",
    "LegacyQuadratic",
    "MavsimWarning",
    "PowerModel",
    "SpeedRangeWarning",
    "Zeng2019",
    "get_power_model",
]
