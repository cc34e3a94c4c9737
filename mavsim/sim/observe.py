"""The events a discrete-event replication reports while it runs (its observer interface).

A :class:`Observer` passed to a replication (``Replication(..., observer=obs)`` of the
``paper`` model, ``JavaReplication(..., observer=obs)`` of ``mavsim-java``) is told of
events as they happen: the ``paper`` model reports every swarm decision, hover window,
leg, message energy, split and end; ``mavsim-java`` its decisions
(:meth:`Observer.on_vote`) and every street edge its swarm takes
(:meth:`Observer.on_move`). It only reads:
the replication draws and schedules exactly what it does without one, so its record is
the same. Replays (:mod:`mavsim.replay`) and any other consumer subclass it and override
the events they need; every method does nothing by default.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from mavsim.records import DecisionRecord

__all__ = ["END_KINDS", "Observer"]

#: How a MAV's flight ends (:meth:`Observer.on_end`).
END_KINDS: tuple[str, ...] = ("success", "wrong", "lost", "failed")


class Observer:
    """Receives a replication's events; subclass and override the ones you need."""

    def on_vote(self, decision: DecisionRecord) -> None:
        """A group decided (the decision's record, as ``--trace`` writes it)."""

    def on_hover(
        self, mav: int, group: int, start_s: float, duration_s: float, x_m: float, y_m: float
    ) -> None:
        """MAV `mav` of `group` hovers at ``(x_m, y_m)`` for a vote window."""

    def on_leg(
        self,
        mav: int,
        group: int,
        start_s: float,
        end_s: float,
        from_xy_m: tuple[float, float],
        to_xy_m: tuple[float, float],
    ) -> None:
        """MAV `mav` sets off with `group` on a leg, planned from `start_s` to `end_s`.

        A MAV that fails or runs dry on the way reports its end (:meth:`on_end`) then.
        """

    def on_move(
        self,
        group: int,
        start_s: float,
        end_s: float,
        from_node: str,
        to_node: str,
        length_m: float,
    ) -> None:
        """`group`, moving as one (the ``mavsim-java`` swarm), sets off along a street edge.

        `end_s` is when it arrives; on an edge where the battery runs out the replication
        ends before that.
        """

    def on_radio(self, mav: int, time_s: float, energy_j: float) -> None:
        """MAV `mav` spent `energy_j` at `time_s` sending or receiving a vote message.

        Reported only where ``energy.radio`` gives the message a cost (``paper`` model).
        """

    def on_split(self, time_s: float, parent: int, child: int, landmark: str) -> None:
        """Group `parent` parted at `landmark`; `child` is one of its parts (one call each)."""

    def on_end(self, mav: int, time_s: float, kind: str, x_m: float, y_m: float) -> None:
        """MAV `mav`'s flight ended at ``(x_m, y_m)``; `kind` is one of :data:`END_KINDS`.

        ``success`` and ``wrong``: its group believes it reached the target and is there,
        or is not; ``lost``: its group aborted or gave up; ``failed``: it failed or ran out
        of battery. Only the first end of a MAV counts.
        """
