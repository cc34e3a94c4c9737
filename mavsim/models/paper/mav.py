"""The MAV agent of the ``paper`` model: its state and its SimPy process.

Each MAV runs :func:`mav_process`: at every decision point it reads (advice or
recognition), broadcasts its reading over the radio, hovers for the vote window, votes
(:mod:`mavsim.sim.voting`), and flies the leg its group chose. Members of a group wait on
the same shared SimPy events (the end of the vote window, the end of a leg), so one
decision costs a handful of events whatever the swarm size; a MAV that fails or runs out
of battery during a window or a leg waits on its own timeout and drops out.

The group-level bookkeeping (who is in which group, splits, the consequences of a
decision) lives in :mod:`mavsim.models.paper.des`.
"""

from __future__ import annotations

import math
from collections.abc import Generator
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from mavsim.models.paper.des import Group, Replication

__all__ = ["FATE_ACTIVE", "FATE_DONE", "FATE_LOST", "Mav", "mav_process"]

#: Fates of a MAV.
FATE_ACTIVE = 0
FATE_DONE = 1  # believes it reached the target; success iff it truly is there
FATE_LOST = 2  # aborted, gave up, failed or out of battery


class Mav:
    """The state of one MAV (plain attributes, no per-event allocation).

    Attributes
    ----------
    id : int
        0-based index in the swarm.
    group : Group
        The group it currently flies with.
    fail_at_s : float
        Time of its random failure (``inf`` without faults).
    energy_j, distance_m : float
        Energy spent flying and hovering, and distance flown, so far.
    radio_j : float
        Energy spent sending and receiving vote messages so far (``energy.radio``).
    fate : int
        :data:`FATE_ACTIVE`, :data:`FATE_DONE` or :data:`FATE_LOST`.
    success : bool
        Reached the target and recognised it (set when ``fate`` becomes done).
    failed, battery_out : bool
        Why it was lost, when it was.
    reading : str
        Its latest reading (advice or recognition).
    inbox : dict of str to int
        Votes received in the current exchange (its own excluded), when the radio is not
        ideal.
    inbox_w : dict of str to (int, float)
        The summed weights of those votes (``decision.rule: weighted``).
    weight : (int, float)
        The weight of its own latest vote (:func:`mavsim.sim.rules.vote_weight`).
    leg : tuple or None
        ``(t0_s, t1_s, x0, y0, x1, y1)``: the current leg, for :meth:`position`.
    x, y : float
        Position when hovering (m).
    lost_reason : str
        Why a lost MAV was lost (``"wrong"``, ``"retries"``, ``"legs"``, ``"separated"``;
        failures and battery have their own flags); empty otherwise.
    stops_visited : int
        The stops of the plan it has flown to so far, in order (a tour needs them all).
    seg_open, seg_wrong : bool
        The MAV's current segment attempt (from its advice decision to its recognition)
        is open, and has been flown wrong (for ``segment_pairs_wrong``).
    """

    __slots__ = (
        "battery_out",
        "byzantine",
        "distance_m",
        "drop_at_s",
        "energy_j",
        "fail_at_s",
        "failed",
        "fate",
        "group",
        "id",
        "inbox",
        "inbox_w",
        "leg",
        "lost_reason",
        "radio_j",
        "reading",
        "seg_open",
        "seg_wrong",
        "stops_visited",
        "success",
        "weight",
        "x",
        "y",
    )

    def __init__(self, mav_id: int, group: Group, fail_at_s: float) -> None:
        self.id = mav_id
        self.group = group
        self.fail_at_s = fail_at_s
        self.energy_j = 0.0
        self.radio_j = 0.0
        self.distance_m = 0.0
        self.fate = FATE_ACTIVE
        self.success = False
        self.stops_visited = 0
        self.failed = False
        self.battery_out = False
        self.reading = ""
        self.inbox: dict[str, int] = {}
        self.inbox_w: dict[str, tuple[int, float]] = {}
        self.weight: tuple[int, float] = (0, 0.0)
        self.leg: tuple[float, float, float, float, float, float] | None = None
        self.x = 0.0
        self.y = 0.0
        self.drop_at_s = math.inf
        self.lost_reason = ""
        self.seg_open = False
        self.seg_wrong = False
        self.byzantine = False  # broadcasts a wrong value at every decision (swarm.byzantine)

    def clear_inbox(self) -> None:
        """Forget the votes of the previous exchange."""
        self.inbox.clear()
        self.inbox_w.clear()

    def position(self, time_s: float) -> tuple[float, float]:
        """Where the MAV is at `time_s` (m): along its current leg, or where it hovers."""
        leg = self.leg
        if leg is None or time_s >= leg[1]:
            return (self.x, self.y)
        t0, t1, x0, y0, x1, y1 = leg
        f = 0.0 if t1 <= t0 else max(0.0, (time_s - t0) / (t1 - t0))
        return (x0 + f * (x1 - x0), y0 + f * (y1 - y0))


def mav_process(rep: Replication, mav: Mav) -> Generator[Any, Any, None]:
    """The SimPy process of one MAV: read, broadcast, hover, vote, fly; until done or lost.

    Parameters
    ----------
    rep : Replication
        The replication it belongs to (environment, streams, radio, counters).
    mav : Mav
        Its state.
    """
    env = rep.env
    while True:
        group = mav.group
        if not group.open:
            group.open_step()  # the first member to arrive opens the decision
            group = mav.group  # which may have merged it into another group's exchange
        group.read(mav)
        if mav.drop_at_s <= group.decide_at_s:
            # fails or runs out of battery while hovering for the votes
            yield env.timeout(mav.drop_at_s - env.now)
            rep.drop(mav)
            return
        yield group.window_end
        if group.vote(mav):
            yield group.resolved
        if mav.fate != FATE_ACTIVE:
            return
        if mav.leg is not None and mav.leg[1] > env.now:
            if mav.drop_at_s < mav.leg[1]:
                yield env.timeout(mav.drop_at_s - env.now)
                rep.drop(mav)
                return
            yield mav.group.leg_end
