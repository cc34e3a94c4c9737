"""The energy of the vote messages: joules per message sent and received (docs/model.md 3.6).

Every exchange of the ``paper`` model is a broadcast: each MAV that reads sends one
message, and each MAV that the radio delivers it to receives one. ``energy.radio`` gives
the cost of each, either directly (``send_j``, ``receive_j``) or as a preset of published
measurements evaluated at ``message_bytes``:

``feeney2001``
    Feeney and Nilsson, "Investigating the energy consumption of a wireless network
    interface in an ad hoc networking environment", IEEE INFOCOM 2001: a 2.4 GHz WaveLAN
    802.11 card, broadcast traffic, energy linear in the payload size b (bytes):
    send ``1.9 b + 266`` uJ, receive ``0.50 b + 56`` uJ.
``cc2420``
    The CC2420 802.15.4 transceiver datasheet (Chipcon/Texas Instruments, SWRS041): TX
    17.4 mA at 0 dBm, RX 18.8 mA, at 3 V and 250 kbit/s (32 us per byte on air); a MAC
    frame of b bytes is on air with its 6-byte synchronisation and length header, so
    send ``17.4 mA x 3 V x 32 us x (b + 6)`` = ``1.6704 (b + 6)`` uJ and receive
    ``1.8048 (b + 6)`` uJ.

Both count the message only: idle listening between messages, start-up and turnaround
are left out (the paper's model has no radio energy at all, so the default is 0 J).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from mavsim.errors import InputError
from mavsim.names import RADIO_ENERGY_PRESETS

if TYPE_CHECKING:
    from mavsim.scenario.spec import RadioEnergySpec

__all__ = ["RADIO_PRESETS", "RadioCosts", "preset_costs_j", "radio_costs_j"]

#: (send, receive) joules per message.
RadioCosts = tuple[float, float]

_UJ = 1e-6
_CC2420_V = 3.0
_CC2420_S_PER_BYTE = 8 / 250e3  # 250 kbit/s
_CC2420_HEADER_BYTES = 6  # preamble (4), start-of-frame delimiter (1), frame length (1)


def _feeney2001(message_bytes: int) -> RadioCosts:
    # broadcast send 1.9 uJ/byte + 266 uJ, broadcast receive 0.50 uJ/byte + 56 uJ
    return ((1.9 * message_bytes + 266.0) * _UJ, (0.50 * message_bytes + 56.0) * _UJ)


def _cc2420(message_bytes: int) -> RadioCosts:
    on_air_s = (message_bytes + _CC2420_HEADER_BYTES) * _CC2420_S_PER_BYTE
    return (17.4e-3 * _CC2420_V * on_air_s, 18.8e-3 * _CC2420_V * on_air_s)


#: preset name -> (message bytes -> (send J, receive J)); the names of ``energy.radio.preset``.
RADIO_PRESETS: dict[str, Callable[[int], RadioCosts]] = {
    "feeney2001": _feeney2001,
    "cc2420": _cc2420,
}
if tuple(RADIO_PRESETS) != RADIO_ENERGY_PRESETS:  # pragma: no cover - a developer's slip
    raise RuntimeError("mavsim.names.RADIO_ENERGY_PRESETS and RADIO_PRESETS disagree")


def preset_costs_j(preset: str, message_bytes: int) -> RadioCosts:
    """Joules per message sent and received of a measured preset.

    Parameters
    ----------
    preset : str
        ``feeney2001`` or ``cc2420``.
    message_bytes : int
        Size of one message (bytes), >= 1.

    Returns
    -------
    (send_j, receive_j) : tuple of float

    Raises
    ------
    InputError
        For an unknown preset or a size below 1 byte.

    Examples
    --------
    >>> [round(x * 1e6, 1) for x in preset_costs_j("feeney2001", 32)]
    [326.8, 72.0]
    """
    table = RADIO_PRESETS.get(preset)
    if table is None:
        raise InputError(
            f"energy.radio.preset: unknown preset {preset!r}; allowed: {', '.join(RADIO_PRESETS)}"
        )
    if message_bytes < 1:
        raise InputError(f"energy.radio.message_bytes: {message_bytes}; allowed: >= 1")
    return table(int(message_bytes))


def radio_costs_j(spec: RadioEnergySpec) -> RadioCosts:
    """Joules per message sent and received that ``energy.radio`` sets (0, 0: off)."""
    if spec.preset is not None:
        return preset_costs_j(spec.preset, spec.message_bytes)
    return (float(spec.send_j), float(spec.receive_j))
