"""The messages of a vote exchange: who receives each reading, and what the radio costs.

Every reading a MAV takes is broadcast once (:func:`send_reading`), and when groups merge
(``decision.merge``) everyone who has read re-broadcasts to the newcomers
(:func:`resend_to`). Under the ideal radio every other member receives the copy;
otherwise the radio decides per (sender, receiver) from the positions at send time
(:func:`broadcast`), and a copy delivered after the vote window is received but not
counted in the vote. Messages are counted per (sender, receiver) (``messages_*``);
with ``energy.radio`` the sender pays ``send_j`` per broadcast and each receiver
``receive_j`` per copy delivered to it (:func:`charge`, docs/model.md 3.6).
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import compress
from typing import TYPE_CHECKING

import numpy as np

from mavsim.sim.rules import NO_WEIGHT, add_weight

if TYPE_CHECKING:
    from mavsim.models.paper.des import Group, Replication
    from mavsim.models.paper.mav import Mav

__all__ = ["broadcast", "charge", "resend_to", "send_reading"]


def charge(rep: Replication, mav: Mav, energy_j: float) -> None:
    """`mav` spends `energy_j` on a vote message now (it counts toward its battery)."""
    mav.radio_j += energy_j
    if rep.observer is not None:
        rep.observer.on_radio(mav.id, float(rep.env.now), energy_j)


def send_reading(rep: Replication, group: Group, mav: Mav) -> None:
    """`mav` broadcasts its reading to the other members of `group`."""
    members = group.members
    if group.ideal and rep.receive_j <= 0:
        # every other member gets the copy and nobody pays for it: count, name nobody.
        # The reader is a member (Group.read); no scan of the members: once per reading,
        # a scan made each decision point cost O(m^2) (10 s a replication at m = 10,000)
        if rep.send_j > 0:
            charge(rep, mav, rep.send_j)
        n = len(members) - 1
        rep.messages_sent += n
        rep.messages_delivered += n
        return
    _send(rep, group, mav, [m for m in members if m is not mav])


def resend_to(rep: Replication, host: Group, newcomers: Sequence[Mav]) -> None:
    """Everyone who has read in `host`'s exchange sends its reading to the `newcomers`."""
    for mav in host.readers:
        _send(rep, host, mav, list(newcomers))


def _send(rep: Replication, group: Group, sender: Mav, receivers: list[Mav]) -> None:
    # a broadcast costs its sender whether or not anyone hears it
    if rep.send_j > 0:
        charge(rep, sender, rep.send_j)
    if not receivers:
        return
    if not group.ideal:
        broadcast(rep, sender, receivers, sender.reading)
        return
    rep.messages_sent += len(receivers)
    rep.messages_delivered += len(receivers)
    if rep.receive_j > 0:
        for m in receivers:
            charge(rep, m, rep.receive_j)


def broadcast(rep: Replication, sender: Mav, receivers: list[Mav], reading: str) -> None:
    """Send `reading` from `sender` to `receivers` through the radio."""
    now = rep.env.now
    n = len(receivers)
    # (n, 2) from two float lists: np.asarray of a list of tuples is the slow path
    xy = np.array([[m.x for m in receivers], [m.y for m in receivers]], dtype=np.float64).T
    ok = rep.radio.deliver_many((sender.x, sender.y), xy, now)
    delivered = int(ok.sum())
    rep.messages_sent += n
    rep.messages_delivered += delivered
    rep.messages_lost += n - delivered
    # the receivers that got the copy, in order (a swarm in range gets it everywhere)
    arrived = receivers if delivered == n else list(compress(receivers, ok.tolist()))
    if rep.receive_j > 0:  # a late copy is received (and paid for), not counted
        for m in arrived:
            charge(rep, m, rep.receive_j)
    if not rep.latency_ok:
        return  # delivered after the vote window: too late to count
    # per-receiver dict updates are the DES's inner loop for big swarms: keep them bare
    for m in arrived:
        inbox = m.inbox
        inbox[reading] = inbox.get(reading, 0) + 1
    if rep.weighted:
        weight = sender.weight
        for m in arrived:
            held = m.inbox_w
            held[reading] = add_weight(held.get(reading, NO_WEIGHT), weight)
