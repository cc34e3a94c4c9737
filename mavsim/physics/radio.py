"""Radio models between MAVs: propagation, loss, latency and blackouts (docs/model.md 3.5).

Delivery is decided per (sender, receiver, message) from the positions at send time:

``ideal``
    Everyone hears everyone.
``disk``
    Delivered iff the distance is at most ``range_m`` (ns-3 RangePropagationLossModel).
``log_distance``
    ns-3 LogDistancePropagationLossModel: the received power is
    ``rx = tx_power_dbm - (reference_loss_db + 10 n log10(d / d0)) - X`` (distances below
    the reference distance d0 get the reference loss), where X is a per-message
    log-normal shadowing term N(0, shadowing_sigma_db^2) in dB when sigma > 0; delivered
    iff ``rx >= rx_sensitivity_dbm``. Without shadowing this is a disk of radius
    ``d0 10^((tx - sensitivity - reference_loss) / (10 n))``, about 221 m with the ns-3
    defaults.

After propagation, every model loses a message independently with probability ``loss``.
During a scheduled blackout ``[start_s, end_s)`` nothing is delivered. Every message
counts as sent and then as delivered or lost.

Each propagation model is one :class:`Propagation` subclass in the registry of this module
(its keys are ``radio.model``'s allowed names, :data:`mavsim.names.RADIO_MODELS`), with its
scalar decision and its array decision side by side; a name without a class is refused.

Randomness comes only from the generator given to :func:`make_radio` (the ``radio``
stream). Each message consumes a fixed number of uniform draws whatever its fate (one for
shadowing if sigma > 0, then one for loss if loss > 0; none for an ideal, lossless
radio), in the order of the calls and, within :meth:`Radio.deliver_many`, of the
receivers. So ``deliver_many`` gives exactly the outcomes of the same calls to
:meth:`Radio.delivered` one receiver at a time, and a blackout or a changed range does
not shift the draws of later messages.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Iterable, Sequence
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray
from scipy.special import ndtri

from mavsim.names import RADIO_MODELS as _NAMES
from mavsim.scenario import BlackoutSpec, RadioSpec


def log_distance_rx_dbm(
    distance_m: float | NDArray[Any],
    *,
    tx_power_dbm: float,
    exponent: float,
    reference_m: float,
    reference_loss_db: float,
) -> float | NDArray[np.float64]:
    """Received power of the ns-3 log-distance model without shadowing (dBm).

    Parameters
    ----------
    distance_m : float or ndarray
        Sender-receiver distance(s), >= 0.
    tx_power_dbm, exponent, reference_m, reference_loss_db : float
        Transmit power, path-loss exponent n, reference distance d0 and the loss there.

    Returns
    -------
    float or ndarray
        ``tx - (L0 + 10 n log10(d / d0))`` for d > d0, ``tx - L0`` otherwise.
    """
    d = np.maximum(np.asarray(distance_m, dtype=np.float64), reference_m)
    rx = tx_power_dbm - (reference_loss_db + 10.0 * exponent * np.log10(d / reference_m))
    return float(rx) if rx.ndim == 0 else rx


def log_distance_range_m(
    *,
    tx_power_dbm: float,
    rx_sensitivity_dbm: float,
    exponent: float,
    reference_m: float,
    reference_loss_db: float,
) -> float:
    """Largest distance at which the log-distance model (no shadowing) delivers (m).

    ``d0 10^((tx - sensitivity - L0) / (10 n))``; if even the reference loss leaves the
    signal below the sensitivity, 0 (nothing is ever delivered).
    """
    margin_db = tx_power_dbm - rx_sensitivity_dbm - reference_loss_db
    if margin_db < 0:
        return 0.0
    return reference_m * 10.0 ** (margin_db / (10.0 * exponent))


class Propagation(ABC):
    """Whether a message crosses a distance: one propagation model (``radio.model``).

    Attributes
    ----------
    name : str
        The name used in scenarios.
    needs_distance : bool
        False for a model that delivers whatever the distance (the engines then skip the
        geometry).
    """

    name: ClassVar[str]
    needs_distance: ClassVar[bool] = True

    def shadowed(self, spec: RadioSpec) -> bool:
        """Whether each message draws one shadowing uniform under `spec`."""
        return False

    @abstractmethod
    def range_m(self, spec: RadioSpec) -> float:
        """Largest distance at which a message can be delivered (m)."""

    @abstractmethod
    def propagates(self, distance_m: float, spec: RadioSpec, u_shadow: float | None) -> bool:
        """Whether one message crosses `distance_m` (scalar; `u_shadow` if shadowed)."""

    @abstractmethod
    def propagates_many(
        self, distance_m: NDArray[np.float64], spec: RadioSpec, u_shadow: NDArray[Any] | None
    ) -> NDArray[np.bool_]:
        """Whether each message crosses its distance (array form of :meth:`propagates`)."""


class Ideal(Propagation):
    """Everyone hears everyone."""

    name = "ideal"
    needs_distance = False

    def range_m(self, spec: RadioSpec) -> float:
        return math.inf

    def propagates(self, distance_m: float, spec: RadioSpec, u_shadow: float | None) -> bool:
        return True

    def propagates_many(
        self, distance_m: NDArray[np.float64], spec: RadioSpec, u_shadow: NDArray[Any] | None
    ) -> NDArray[np.bool_]:
        return np.ones(distance_m.shape, dtype=bool)


class Disk(Propagation):
    """Delivered iff the distance is at most ``range_m`` (ns-3 RangePropagationLossModel)."""

    name = "disk"

    def range_m(self, spec: RadioSpec) -> float:
        return float(spec.range_m)

    def propagates(self, distance_m: float, spec: RadioSpec, u_shadow: float | None) -> bool:
        return bool(distance_m <= spec.range_m)

    def propagates_many(
        self, distance_m: NDArray[np.float64], spec: RadioSpec, u_shadow: NDArray[Any] | None
    ) -> NDArray[np.bool_]:
        return np.asarray(distance_m <= spec.range_m)


class LogDistance(Propagation):
    """ns-3 LogDistancePropagationLossModel with optional log-normal shadowing."""

    name = "log_distance"

    def shadowed(self, spec: RadioSpec) -> bool:
        return spec.shadowing_sigma_db > 0

    def range_m(self, spec: RadioSpec) -> float:
        return log_distance_range_m(
            tx_power_dbm=spec.tx_power_dbm,
            rx_sensitivity_dbm=spec.rx_sensitivity_dbm,
            exponent=spec.exponent,
            reference_m=spec.reference_m,
            reference_loss_db=spec.reference_loss_db,
        )

    def propagates(self, distance_m: float, spec: RadioSpec, u_shadow: float | None) -> bool:
        # plain math rather than numpy: engines call this once per message
        rx = spec.tx_power_dbm - (
            spec.reference_loss_db
            + 10.0
            * spec.exponent
            * math.log10(max(distance_m, spec.reference_m) / spec.reference_m)
        )
        if u_shadow is not None:
            rx -= spec.shadowing_sigma_db * float(ndtri(u_shadow))
        return bool(rx >= spec.rx_sensitivity_dbm)

    def propagates_many(
        self, distance_m: NDArray[np.float64], spec: RadioSpec, u_shadow: NDArray[Any] | None
    ) -> NDArray[np.bool_]:
        rx = np.asarray(
            log_distance_rx_dbm(
                distance_m,
                tx_power_dbm=spec.tx_power_dbm,
                exponent=spec.exponent,
                reference_m=spec.reference_m,
                reference_loss_db=spec.reference_loss_db,
            )
        )
        if u_shadow is not None:
            rx = rx - spec.shadowing_sigma_db * ndtri(u_shadow)
        return np.asarray(rx >= spec.rx_sensitivity_dbm)


_MODELS: dict[str, Propagation] = {m.name: m for m in (Ideal(), Disk(), LogDistance())}
if tuple(_MODELS) != _NAMES:  # the schema allows exactly the registered names
    raise RuntimeError(f"radio registry {tuple(_MODELS)} differs from mavsim.names {_NAMES}")

#: Radio model names (``radio.model``): the registry's keys.
RADIO_MODELS: tuple[str, ...] = tuple(_MODELS)


def get_propagation(name: str) -> Propagation:
    """The propagation model called `name` (models are stateless and shared).

    Raises
    ------
    ValueError
        For a name that is not registered, listing the registered ones.
    """
    try:
        return _MODELS[name]
    except KeyError:
        raise ValueError(
            f"radio.model: unknown model {name!r}; allowed: {', '.join(_MODELS)}"
        ) from None


def _blackout_windows(
    blackouts: Iterable[BlackoutSpec | tuple[float, float] | Sequence[float]],
) -> tuple[tuple[float, float], ...]:
    windows = []
    for b in blackouts:
        if isinstance(b, BlackoutSpec):
            start, end = float(b.start_s), float(b.end_s)
        else:
            start, end = (float(v) for v in b)
        if end < start:
            raise ValueError(f"blackout ends before it starts: [{start}, {end})")
        if end > start:
            windows.append((start, end))
    return tuple(sorted(windows))


class Radio:
    """The radio of one replication: decides delivery and counts messages.

    Build it with :func:`make_radio`. Attributes ``sent``, ``delivered_count`` and
    ``lost`` count (sender, receiver) messages; ``blacked_out`` counts the lost ones that
    fell in a blackout.
    """

    __slots__ = (
        "_draws",
        "_lossy",
        "_prop",
        "_shadow",
        "_windows",
        "blacked_out",
        "delivered_count",
        "lost",
        "model",
        "rng",
        "sent",
        "spec",
    )

    def __init__(
        self,
        spec: RadioSpec,
        rng: np.random.Generator | None,
        blackouts: Iterable[BlackoutSpec | tuple[float, float] | Sequence[float]] = (),
    ) -> None:
        self._prop = get_propagation(spec.model)
        self.spec = spec
        self.model = spec.model
        self._windows = _blackout_windows(blackouts)
        self._shadow = self._prop.shadowed(spec)
        self._lossy = spec.loss > 0
        self._draws = int(self._shadow) + int(self._lossy)
        if self._draws and rng is None:
            raise ValueError("this radio draws random numbers: give it the 'radio' stream")
        self.rng = rng
        self.sent = 0
        self.delivered_count = 0
        self.lost = 0
        self.blacked_out = 0

    # -- properties --------------------------------------------------------------------

    @property
    def latency_s(self) -> float:
        """Delay between sending and delivery of a message (s)."""
        return float(self.spec.latency_s)

    @property
    def loss(self) -> float:
        """Independent loss probability per message."""
        return float(self.spec.loss)

    @property
    def range_m(self) -> float:
        """Largest distance at which a message can be delivered (m).

        ``inf`` for ``ideal``, ``range_m`` for ``disk``, the no-shadowing range for
        ``log_distance`` (with shadowing, the distance at which half the messages pass).
        """
        return self._prop.range_m(self.spec)

    @property
    def blackouts(self) -> tuple[tuple[float, float], ...]:
        """The blackout windows ``(start_s, end_s)``, sorted."""
        return self._windows

    def in_blackout(self, time_s: float) -> bool:
        """Whether `time_s` lies in a blackout window ``[start_s, end_s)``."""
        return any(start <= time_s < end for start, end in self._windows)

    # -- delivery ----------------------------------------------------------------------

    def deliver_many(
        self,
        sender_xy: Sequence[float] | NDArray[Any],
        receivers_xy: NDArray[Any] | Sequence[Sequence[float]],
        time_s: float,
    ) -> NDArray[np.bool_]:
        """Decide one message from `sender_xy` to each of several receivers.

        Parameters
        ----------
        sender_xy : (2,) array-like
            Sender position at send time (m).
        receivers_xy : (n, 2) array-like
            Receiver positions at send time (m).
        time_s : float
            Send time (s), checked against the blackouts.

        Returns
        -------
        ndarray of bool, shape (n,)
            Whether each receiver gets the message; the counters grow by n.
        """
        rxy = np.asarray(receivers_xy, dtype=np.float64).reshape(-1, 2)
        n = rxy.shape[0]
        # Draw first, whatever the outcome, so the draw count per message is fixed.
        u = self.rng.random((n, self._draws)) if self._draws and self.rng is not None else None
        if self.in_blackout(time_s):
            ok = np.zeros(n, dtype=bool)
            self.blacked_out += n
        elif not self._prop.needs_distance and u is None:
            ok = np.ones(n, dtype=bool)
        else:
            sxy = np.asarray(sender_xy, dtype=np.float64)
            dist = np.hypot(rxy[:, 0] - sxy[0], rxy[:, 1] - sxy[1])
            shadow = u[:, 0] if self._shadow and u is not None else None
            ok = self._prop.propagates_many(dist, self.spec, shadow)
            if self._lossy and u is not None:
                ok &= u[:, -1] >= self.spec.loss
        delivered = int(np.count_nonzero(ok))
        self.sent += n
        self.delivered_count += delivered
        self.lost += n - delivered
        return ok

    def delivered(
        self,
        sender_xy: Sequence[float] | NDArray[Any],
        receiver_xy: Sequence[float] | NDArray[Any],
        time_s: float,
    ) -> bool:
        """Decide one message from `sender_xy` to `receiver_xy` sent at `time_s`.

        The same decision as :meth:`deliver_many` with one receiver, in plain Python
        (no array overhead) for engines that decide message by message.

        Returns
        -------
        bool
            True if the message is delivered; the counters are updated either way.
        """
        rng = self.rng
        u_shadow = rng.random() if self._shadow and rng is not None else None
        u_loss = rng.random() if self._lossy and rng is not None else None
        self.sent += 1
        if self.in_blackout(time_s):
            self.lost += 1
            self.blacked_out += 1
            return False
        ok = True
        if self._prop.needs_distance:
            d = math.hypot(
                float(receiver_xy[0]) - float(sender_xy[0]),
                float(receiver_xy[1]) - float(sender_xy[1]),
            )
            ok = self._prop.propagates(d, self.spec, u_shadow)
        if ok and u_loss is not None:
            ok = u_loss >= self.spec.loss
        if ok:
            self.delivered_count += 1
        else:
            self.lost += 1
        return ok

    def counts(self) -> tuple[int, int, int]:
        """``(sent, delivered, lost)`` so far."""
        return self.sent, self.delivered_count, self.lost

    def __repr__(self) -> str:
        return (
            f"Radio(model={self.model!r}, range_m={self.range_m:g}, loss={self.loss:g}, "
            f"sent={self.sent}, delivered={self.delivered_count}, lost={self.lost})"
        )


def make_radio(
    spec: RadioSpec,
    rng: np.random.Generator | None,
    blackouts: Iterable[BlackoutSpec | tuple[float, float] | Sequence[float]] = (),
) -> Radio:
    """Build the radio of one replication.

    Parameters
    ----------
    spec : RadioSpec
        The scenario's ``radio`` section.
    rng : numpy.random.Generator or None
        The replication's ``radio`` stream (``Streams.get("radio")``); may be None only
        for a radio that draws nothing (no loss, no shadowing).
    blackouts : iterable
        ``FaultsSpec.blackouts`` or ``(start_s, end_s)`` pairs: nothing is delivered in
        ``[start_s, end_s)``.

    Returns
    -------
    Radio
    """
    return Radio(spec, rng, blackouts)


__all__ = [
    "RADIO_MODELS",
    "Disk",
    "Ideal",
    "LogDistance",
    "Propagation",
    "Radio",
    "get_propagation",
    "log_distance_range_m",
    "log_distance_rx_dbm",
    "make_radio",
]
