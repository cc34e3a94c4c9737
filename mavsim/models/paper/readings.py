"""What one MAV of the ``paper`` model reads, or a Byzantine MAV sends (docs/model.md 3.3).

The reading methods of :class:`mavsim.models.paper.des.Replication`, kept here so that the
replication's module holds the process logic: advice and recognition readings with their
binary or neighbour wrong options, the decision's (correlated) error probability and the
lies of ``swarm.byzantine`` MAVs. They read the replication's draws (``u_advice``,
``u_recog``, ``u_corr``, ``u_byz``) and per-replication tables of wrong options.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mavsim.models.paper.correlation import common_error_prob
from mavsim.models.paper.recovery import ADVICE
from mavsim.models.paper.unequal import ROWS, draws_needed, is_unequal, mav_probs

if TYPE_CHECKING:
    from mavsim.scenario.spec import ErrorsSpec
    from mavsim.sim.des import Uniforms
    from mavsim.sim.streams import Streams
    from mavsim.terrain.landmarks import LandmarkGraph

__all__ = ["Readings", "own_error_probs"]


def own_error_probs(
    errors: ErrorsSpec, m: int, streams: Streams
) -> tuple[list[float], list[float]] | None:
    """Each MAV's (advice, recognition) error probabilities; None when all share p and q.

    A distribution draws its ``(2, m)`` block of the ``unequal`` stream
    (:mod:`mavsim.models.paper.unequal`); numbers and lists draw nothing.
    """
    if not is_unequal(errors):
        return None
    u = streams.get("unequal").random((ROWS, m)) if draws_needed(errors) else None
    p_i = mav_probs(errors.recognition, m, None if u is None else u[0])
    q_i = mav_probs(errors.advice, m, None if u is None else u[1])
    return q_i.tolist(), p_i.tolist()


class Readings:
    """Mixin of :class:`~mavsim.models.paper.des.Replication`: readings and lies."""

    # set by Replication.__init__
    p: float
    q: float
    mav_probs: tuple[list[float], list[float]] | None
    rho: float
    binary: bool
    shared_advice: bool
    byzantine_random: bool
    u_advice: Uniforms
    u_recog: Uniforms
    u_corr: Uniforms | None
    u_byz: Uniforms | None
    lgraph: LandmarkGraph
    _wrong_advice: dict[tuple[str, str], str]
    _signs: dict[tuple[str, str], str]
    _confusion: dict[str, str]

    def error_prob(self, phase: int) -> float:
        """The error probability of a decision opening in `phase` (docs/model.md 3.3).

        ``p`` or ``q``; with ``errors.correlation`` the decision's common error probability,
        drawn from the ``correlation`` stream (:mod:`mavsim.models.paper.correlation`).
        """
        mean = self.q if phase == ADVICE else self.p
        if self.u_corr is None:
            return mean
        return float(common_error_prob(mean, self.rho, self.u_corr()))

    def own_prob(self, mav_id: int, phase: int) -> float:
        """The error probability of MAV `mav_id` in a decision of `phase`, as it knows it.

        Its own ``q_i`` or ``p_i`` (unequal MAVs), else ``q`` or ``p``: the weight of its
        vote under ``decision.rule: weighted`` (correlated errors keep the mean).
        """
        if self.mav_probs is None:
            return self.q if phase == ADVICE else self.p
        return self.mav_probs[0 if phase == ADVICE else 1][mav_id]

    def lie(self, x: str, correct: str, phase: int) -> str:
        """What a Byzantine MAV broadcasts at `x`, whose correct value is `correct`.

        ``collude``: the decision point's one wrong option, the same for every liar (under
        ``binary`` the very option an honest error reads); ``random``: a uniformly random
        wrong option per liar (under ``binary`` the same one option). A dead end has no
        wrong option: the liar sends `correct`.
        """
        if self.byzantine_random and not self.binary:  # binary: one wrong option to send
            assert self.u_byz is not None
            return self._wrong_choice(x, correct, self.u_byz)
        if phase == ADVICE:
            key = (x, correct)
            wrong = self._wrong_advice.get(key)
            if wrong is None:
                wrong = self._wrong_choice(x, correct, self.u_advice)
                self._wrong_advice[key] = wrong
            return wrong
        wrong = self._confusion.get(x)
        if wrong is None:
            wrong = self._wrong_choice(x, x, self.u_recog)
            self._confusion[x] = wrong
        return wrong

    def read_advice(self, x: str, correct: str, prob: float) -> str:
        """One MAV's advice reading at `x` whose correct value is `correct`.

        `prob` is the decision's error probability (:meth:`error_prob`); a shared sign is
        wrong with probability q whatever it is.
        """
        if self.shared_advice:
            key = (x, correct)
            sign = self._signs.get(key)
            if sign is None:
                sign = correct
                if self.u_advice() < self.q:
                    sign = self._wrong_choice(x, correct, self.u_advice)
                self._signs[key] = sign
            return sign
        if self.u_advice() >= prob:
            return correct
        if self.binary:
            key = (x, correct)
            wrong = self._wrong_advice.get(key)
            if wrong is None:
                wrong = self._wrong_choice(x, correct, self.u_advice)
                self._wrong_advice[key] = wrong
            return wrong
        return self._wrong_choice(x, correct, self.u_advice)

    def _wrong_choice(self, x: str, correct: str, u: Uniforms) -> str:
        others = [c for c in self.lgraph.candidates(x) if c != correct]
        if not others:
            return correct  # a dead end: no wrong way to read the sign
        return others[min(int(u() * len(others)), len(others) - 1)]

    def read_recognition(self, x: str, prob: float) -> str:
        """One MAV's recognition of landmark `x`, wrong with probability `prob`."""
        if self.u_recog() >= prob:
            return x
        if self.binary:
            wrong = self._confusion.get(x)
            if wrong is None:
                wrong = self._wrong_choice(x, x, self.u_recog)
                self._confusion[x] = wrong
            return wrong
        return self._wrong_choice(x, x, self.u_recog)
