"""What a group of the ``paper`` model does after a recognition, and how groups merge.

docs/model.md 3.8 states the semantics; this module is their code, kept apart from the
event loop of :mod:`mavsim.models.paper.des`.

A group believes it is at ``plan[idx]`` and flew toward ``e = plan[idx + 1]``; it has just
recognised ``r`` at the landmark ``x`` where it physically is.

``backtrack``
    The group holds a stack of the landmarks it believes it has confirmed, each with the
    plan index it believes and the landmark it was truly at (the MAVs retrace their own
    flight, so they can return there). ``r == e`` pushes ``(idx + 1, x)``. Otherwise the
    mistake is detected: one retry is spent and the group flies back to the top of the
    stack and recognises that landmark again (phase :data:`RECHECK`). A recognition that
    agrees with the belief retries the segment from there; one that contradicts it pops
    the entry and the group goes one further back, down to the start (which needs no
    recognition). The retries are counted per segment: ``max_retries`` detected mistakes
    since the group last confirmed a landmark; the next one loses the group. A group
    that keeps confirming and popping is bounded by the legs limit and its battery.
``reroute``
    ``r == e``: carry on. Otherwise the group replans a shortest landmark path from ``r``
    to its *current stop* (the first stop of the plan after ``idx``) and continues the
    rest of the plan, in order, from that stop. A tour's stops are its waypoints; a path
    or explicit plan has one stop, its target.

Merge (``decision.merge: true``): a group that opens a decision at a landmark where
another group's vote window is open on the same question (the same landmark, phase and
correct value) joins that exchange: its MAVs take places in the formation, everyone
already there sends them its reading, and they vote at the window's end with the others.
The joined group's navigation state (plan, stack, retries) carries on.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mavsim.models.paper import exchange

if TYPE_CHECKING:
    from mavsim.models.paper.des import Group, Replication

__all__ = [
    "ADVICE",
    "RECHECK",
    "RECOGNITION",
    "after_recheck",
    "backtrack_after_recognition",
    "current_stop",
    "join_open_exchange",
    "reroute",
]

#: Phases of a group's next decision.
ADVICE = 0
RECOGNITION = 1
RECHECK = 2  # backtrack: recognising a stacked landmark again on the way back


def backtrack_after_recognition(rep: Replication, sub: Group, x: str, r: str) -> bool:
    """Apply ``backtrack`` to `sub`, which recognised `r` at landmark `x`.

    Returns
    -------
    bool
        True if the group carries on from ``plan[idx]`` (it confirmed the expected
        landmark), False if it flies back or is lost.
    """
    if r == sub.plan[sub.idx + 1]:
        sub.idx += 1
        sub.stack = (*sub.stack, (sub.idx, x))
        sub.retries = 0
        return True
    sub.retries += 1
    if sub.retries > rep.max_retries:
        rep.lose_group(sub, "retries")
        return False
    _back_to_top(rep, sub)
    return False


def after_recheck(rep: Replication, sub: Group, r: str) -> None:
    """`sub` recognised `r` again at the top of its stack: retry from there, or pop."""
    if r == sub.plan[sub.idx]:
        sub.phase = ADVICE
        return
    sub.stack = sub.stack[:-1]
    _back_to_top(rep, sub)


def _back_to_top(rep: Replication, sub: Group) -> None:
    """Fly `sub` back to the top of its stack; it recognises it there (not the start)."""
    idx, landmark = sub.stack[-1]
    sub.idx = idx
    sub.phase = ADVICE if len(sub.stack) == 1 else RECHECK
    if landmark != sub.x:
        rep.fly(sub, landmark)


def current_stop(stops: tuple[int, ...], idx: int) -> int:
    """The plan index of the first stop after `idx` (the target is always a stop)."""
    for s in stops:
        if s > idx:
            return s
    return stops[-1]


def reroute(rep: Replication, sub: Group, r: str) -> None:
    """Replan `sub` from `r` to its current stop, then on through the rest of its plan."""
    j = current_stop(sub.stops, sub.idx)
    prefix = rep.shortest_plan(r, sub.plan[j])
    base = len(prefix) - 1
    sub.plan = prefix + sub.plan[j + 1 :]
    sub.stops = tuple(base + s - j for s in sub.stops if s >= j)
    sub.idx = 0
    sub.replanned = True


def join_open_exchange(rep: Replication, group: Group) -> Group | None:
    """Merge `group` into an open exchange on the same question, if there is one.

    Returns
    -------
    Group or None
        The group it joined (its MAVs now belong to it), or None (it opens its own).
    """
    key = (group.x, group.phase, group.correct)
    host = rep.open_exchanges.get(key)
    now = rep.env.now
    if host is None or host.choices or host.decide_at_s < now or not host.members:
        rep.open_exchanges[key] = group
        return None
    newcomers = group.members
    earlier = list(host.members)
    host.members = earlier + newcomers
    host.clean = host.clean and group.clean
    host.replanned = host.replanned or group.replanned
    rep.place(host.members, host.x)
    remaining = host.decide_at_s - now
    for mav in newcomers:
        mav.group = host
        mav.leg = None
        mav.clear_inbox()
        rep.hover(mav, now, remaining)
        if mav.drop_at_s > host.decide_at_s:
            host.deciders += 1
            host.pending += 1
    # everyone who has read in the exchange sends its reading to the newcomers
    exchange.resend_to(rep, host, newcomers)
    rep.merges += 1
    group.members = []
    return host
