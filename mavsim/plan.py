"""How many MAVs? The smallest swarm that meets a success target, and its energy.

(Over 800 lines on purpose: the success forms, the table, the answer and its verification
all read one :class:`PlanInputs`, and each is a section.)

A thin layer over :mod:`mavsim.theory` and :mod:`mavsim.physics.energy` (docs/model.md 3.3,
3.6, 5). For every swarm size m = 1..M it combines

- the mission success ``((1 - p_m)(1 - q_m))^k`` (:func:`mavsim.theory.plan_success`;
  with ``advice_scope: shared`` the advice error stays q, since voting cannot fix a wrong
  sign; with ``errors.correlation`` rho > 0 p_m and q_m are the beta-binomial majority
  errors of :func:`mavsim.theory_beyond.correlated_plan_success`);
- the energy of one MAV for the complete mission: flight ``P(s) d / s`` over the mission
  length d, plus hover power over the vote windows of every decision (2 per segment,
  advice and recognition, each ``radio.vote_window_s``), plus with ``energy.radio`` one
  broadcast and m - 1 receptions per decision (:func:`radio_energy_j`); the swarm spends
  m times that;
- the energy per successful mission, swarm energy / success. Every launch is charged
  the complete mission, which is what a success costs. A group that aborts stops early,
  so for the average launch this is an upper bound.

and answers two questions: the smallest m whose success reaches the target (``min-m``),
and the m with the least energy per successful mission among those (``min-energy``). A
size whose per-MAV energy exceeds ``swarm.battery_j`` is infeasible.

:func:`verify` runs the simulator at the chosen size (and the next smaller one) and puts
the simulated success with its 95% Wilson interval beside the theory.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from mavsim import theory
from mavsim.errors import InputError, MavsimError
from mavsim.fmt import format_number
from mavsim.models.registry import get_model
from mavsim.scenario.spec import PerMavErrors

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from mavsim.scenario import Scenario

__all__ = [
    "OBJECTIVES",
    "PlanInputs",
    "PlanResult",
    "PlanRow",
    "capture_warnings",
    "comparison_size",
    "inputs_from_scenario",
    "mission_energy_j",
    "odd_success_limit",
    "plan",
    "plan_figure",
    "plan_table",
    "radio_crossover_for",
    "smallest_odd_reaching",
    "verify",
]

#: What the planner minimises.
OBJECTIVES: tuple[str, ...] = ("min-m", "min-energy")

#: How many replications' flight plans are averaged for the mission length.
LENGTH_PLANS = 32


@dataclass(frozen=True)
class PlanInputs:
    """Everything the planner needs, resolved.

    Attributes
    ----------
    p, q : float
        Recognition and advice error probabilities of one MAV.
    k : int
        Segments of the flight plan.
    length_m : float
        Mission length (m).
    speed_mps : float
        Cruise speed (m/s).
    energy_model : str
        Power model name (:func:`mavsim.physics.energy.get_power_model`).
    vote_window_s : float
        Wait per decision (s); 2 decisions per segment.
    battery_j : float or None
        Battery per MAV (J); None: unlimited.
    tie : str
        Tie policy of the votes (:data:`mavsim.theory.TIE_POLICIES`).
    advice_scope : str
        ``per_mav`` (voting fixes advice errors) or ``shared`` (it cannot).
    byzantine : int
        Byzantine MAVs f among the m (``swarm.byzantine``): they vote wrong at every
        decision (:func:`mavsim.theory_beyond.byzantine_majority_success`); a swarm of
        fewer than f + 1 MAVs has no honest member and never succeeds.
    correlation : float
        Intra-class correlation rho of the MAVs' errors at each decision
        (``errors.correlation``, in [0, 1]); with ``advice_scope: shared`` it acts on
        recognition only. It has no joint closed form with Byzantine MAVs: with f > 0 the
        plan takes the honest errors as independent.
    radio_send_j, radio_receive_j : float
        Joules per vote message sent and received (``energy.radio``; 0: the radio is
        free). Each MAV broadcasts once per decision and, under the ideal radio, receives
        the m - 1 others' messages (:func:`radio_energy_j`).
    notes : tuple of str
        Where the inputs came from, and caveats.
    """

    p: float
    q: float
    k: int
    length_m: float
    speed_mps: float = 5.0
    energy_model: str = "difranco2016"
    vote_window_s: float = 1.0
    battery_j: float | None = None
    tie: str = "optimistic"
    advice_scope: str = "per_mav"
    notes: tuple[str, ...] = ()
    byzantine: int = 0
    correlation: float = 0.0
    radio_send_j: float = 0.0
    radio_receive_j: float = 0.0

    def __post_init__(self) -> None:
        for name in ("p", "q"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and 0.0 <= v <= 1.0):
                raise InputError(f"{name}: {v!r} is not a probability; give a value in [0, 1]")
        if isinstance(self.k, bool) or not isinstance(self.k, int | np.integer) or self.k < 1:
            raise InputError(f"k: {self.k!r} segments; give a whole number >= 1")
        if not (math.isfinite(self.length_m) and self.length_m >= 0):
            raise InputError(f"length_m: {self.length_m!r}; give a length >= 0 m")
        if not self.speed_mps > 0:
            raise InputError(f"swarm.speed_mps: {self.speed_mps!r}; give a speed > 0 m/s")
        if self.vote_window_s < 0:
            raise InputError(f"radio.vote_window_s: {self.vote_window_s!r}; give a time >= 0 s")
        if self.battery_j is not None and not self.battery_j > 0:
            raise InputError(f"swarm.battery_j: {self.battery_j!r}; give a capacity > 0 J")
        if self.tie not in theory.TIE_POLICIES:
            raise InputError(
                f"tie: {self.tie!r} has no closed form; use one of "
                + ", ".join(theory.TIE_POLICIES)
            )
        if self.advice_scope not in ("per_mav", "shared"):
            raise InputError(f"errors.advice_scope: unknown value {self.advice_scope!r}")
        f = self.byzantine
        if isinstance(f, bool) or not isinstance(f, int | np.integer) or f < 0:
            raise InputError(f"swarm.byzantine: {f!r}; give a whole number >= 0")
        rho = self.correlation
        if isinstance(rho, bool) or not (isinstance(rho, int | float) and 0.0 <= rho <= 1.0):
            raise InputError(
                f"errors.correlation: {rho!r} is not a correlation; give a value in [0, 1]"
            )
        for name in ("send_j", "receive_j"):
            v = getattr(self, f"radio_{name}")
            if isinstance(v, bool) or not (
                isinstance(v, int | float) and math.isfinite(v) and v >= 0
            ):
                raise InputError(f"energy.radio.{name}: {v!r}; give an energy >= 0 J")


@dataclass(frozen=True)
class PlanRow:
    """One swarm size of the plan table (energies in J)."""

    m: int
    success: float
    energy_j_per_mav: float
    energy_j_swarm: float
    energy_j_per_success: float
    feasible: bool


@dataclass
class PlanResult:
    """The planner's answer.

    Attributes
    ----------
    target : float
        The success target S.
    objective : str
        ``min-m`` or ``min-energy``.
    feasible : bool
        Whether some m <= ``max_m`` reaches S within the battery.
    m : int or None
        The answer for the objective (None when infeasible).
    min_m, min_energy_m : int or None
        The answers for both objectives.
    reason : str or None
        Why no m is feasible.
    notes : list of str
        Caveats: tie policy effects, theory conditions, where the inputs came from.
    table : list of PlanRow
        Every m = 1..max_m.
    inputs : PlanInputs
    max_m : int
    verify : dict or None
        Filled by :func:`verify`.
    """

    target: float
    objective: str
    feasible: bool
    m: int | None
    min_m: int | None
    min_energy_m: int | None
    reason: str | None
    notes: list[str]
    table: list[PlanRow]
    inputs: PlanInputs
    max_m: int
    verify: dict[str, Any] | None = None

    def row(self, m: int) -> PlanRow:
        """The table row of swarm size ``m``."""
        return self.table[m - 1]

    def to_json(self) -> dict[str, Any]:
        """The JSON object of ``mavsim plan --format json`` (NaN/inf become null)."""
        chosen = self.row(self.m) if self.m is not None else None

        def num(x: float | None) -> float | None:
            return None if x is None or not math.isfinite(x) else float(x)

        inputs = asdict(self.inputs)
        inputs["notes"] = list(self.inputs.notes)
        return {
            "target": self.target,
            "objective": self.objective,
            "feasible": self.feasible,
            "m": self.m,
            "success": num(chosen.success) if chosen else None,
            "energy_j_per_mav": num(chosen.energy_j_per_mav) if chosen else None,
            "energy_j_swarm": num(chosen.energy_j_swarm) if chosen else None,
            "energy_j_per_success": num(chosen.energy_j_per_success) if chosen else None,
            "reason": self.reason,
            "min_m": self.min_m,
            "min_energy_m": self.min_energy_m,
            "max_m": self.max_m,
            "notes": list(self.notes),
            "inputs": inputs,
            "table": [
                {
                    "m": r.m,
                    "success": num(r.success),
                    "energy_j_per_mav": num(r.energy_j_per_mav),
                    "energy_j_swarm": num(r.energy_j_swarm),
                    "energy_j_per_success": num(r.energy_j_per_success),
                    "feasible": r.feasible,
                }
                for r in self.table
            ],
            "verify": self.verify,
        }


# -------------------------------------------------------------------------- theory
def mission_energy_j(inputs: PlanInputs) -> tuple[float, float]:
    """Energy of one MAV for the complete mission: ``(flight_j, hover_j)``.

    Flight ``P(s) d / s`` over ``length_m`` (the power model's
    :meth:`~mavsim.physics.energy.PowerModel.flight_energy_j`), and hover ``P(0)`` during
    ``2 k`` vote windows.
    """
    from mavsim.physics.energy import get_power_model

    power = get_power_model(inputs.energy_model)
    flight = float(power.flight_energy_j(inputs.length_m, inputs.speed_mps))
    hover = float(power.hover_energy_j(2 * inputs.k * inputs.vote_window_s))
    return flight, hover


def radio_energy_j(inputs: PlanInputs, m: Any) -> Any:
    """Radio energy of one MAV of a swarm of ``m`` for the complete mission (J).

    ``2 k (send_j + (m - 1) receive_j)``: one broadcast and m - 1 receptions at each of
    the ``2 k`` decisions (:func:`mavsim.theory_beyond.radio_energy_per_decision_j`).
    """
    from mavsim.theory_beyond import radio_energy_per_decision_j

    per_decision = radio_energy_per_decision_j(
        m, inputs.radio_send_j, inputs.radio_receive_j, per_mav=True
    )
    return 2 * inputs.k * np.asarray(per_decision, dtype=float)


def radio_crossover_for(inputs: PlanInputs, send_j: float, receive_j: float) -> Any:
    """Where the radio's m² outgrows what voting saves, for these inputs.

    :func:`mavsim.theory_beyond.radio_crossover` with the planner's success (shared
    advice and Byzantine MAVs included) and its per-MAV mission energy (flight and hover,
    :func:`mission_energy_j`), plus ``send_j + (m - 1) receive_j`` per decision.
    Returns a :class:`mavsim.theory_beyond.RadioCrossover`.
    """
    from mavsim.theory_beyond import radio_crossover

    flight, hover = mission_energy_j(inputs)
    return radio_crossover(
        lambda m: _success(inputs, m), inputs.k, flight + hover, send_j, receive_j
    )


def _byzantine_success(inputs: PlanInputs, m: np.ndarray) -> np.ndarray:
    """Plan success with ``inputs.byzantine`` liars: 0 where m <= f (no honest majority)."""
    from mavsim.theory_beyond import byzantine_majority_success

    f, tie = inputs.byzantine, inputs.tie
    m_ok = np.maximum(m, f)  # the theory needs f <= m; smaller swarms are masked below
    s_p = np.asarray(byzantine_majority_success(m_ok, f, inputs.p, tie))
    if inputs.advice_scope == "shared":  # the sign misleads everyone, else only liars
        s_q = (1.0 - inputs.q) * np.asarray(byzantine_majority_success(m_ok, f, 0.0, tie))
    else:
        s_q = np.asarray(byzantine_majority_success(m_ok, f, inputs.q, tie))
    out = np.power(s_p * s_q, inputs.k)
    return np.asarray(np.where(m > f, out, 0.0), dtype=float)


def _correlated_success(inputs: PlanInputs, m: np.ndarray) -> np.ndarray:
    """Plan success with correlated errors (beta-binomial votes, docs/theory.md)."""
    from mavsim.theory_beyond import correlated_majority_success, correlated_plan_success

    p, q, rho, tie = inputs.p, inputs.q, inputs.correlation, inputs.tie
    if inputs.advice_scope == "shared":  # the shared sign is wrong with q whatever pi
        s_p = np.asarray(correlated_majority_success(m, p, rho, tie))
        return np.asarray(np.power(s_p * (1.0 - q), inputs.k), dtype=float)
    return np.asarray(correlated_plan_success(inputs.k, m, p, q, rho, tie), dtype=float)


def odd_success_limit(inputs: PlanInputs) -> float:
    """What the success of odd swarms tends to as m grows; they stay below it.

    With independent errors (rho = 0) and p, q < 1/2 it is 1 (no target is out of reach).
    With ``correlation`` rho > 0 each vote still errs with the floor ``P[pi > 1/2]``
    (:func:`mavsim.theory_beyond.correlated_error_floor`), so the limit is
    ``((1 - floor_p)(1 - floor_q))^k`` (``(1 - floor_p)(1 - q)`` per segment with shared
    advice). For p, q < 1/2 odd swarms approach it from below, increasing in m (the
    symmetry argument of :func:`mavsim.theory_beyond.max_correlation`).
    """
    from mavsim.theory_beyond import correlated_error_floor

    rho = inputs.correlation
    floor_p = float(correlated_error_floor(inputs.p, rho))
    if inputs.advice_scope == "shared":
        per_segment = (1.0 - floor_p) * (1.0 - inputs.q)
    else:
        per_segment = (1.0 - floor_p) * (1.0 - float(correlated_error_floor(inputs.q, rho)))
    return float(per_segment**inputs.k)


def _success(inputs: PlanInputs, m: Any) -> np.ndarray:
    m = np.asarray(m)
    if inputs.byzantine > 0:  # no joint closed form with correlation (a note says so)
        return _byzantine_success(inputs, m)
    if inputs.correlation > 0:
        return _correlated_success(inputs, m)
    if inputs.advice_scope == "shared":
        s_p = theory.majority_success(m, inputs.p, inputs.tie)
        return np.asarray(np.power(np.asarray(s_p) * (1.0 - inputs.q), inputs.k), dtype=float)
    return np.asarray(theory.plan_success(inputs.k, m, inputs.p, inputs.q, inputs.tie))


def plan_table(inputs: PlanInputs, max_m: int, target: float | None = None) -> list[PlanRow]:
    """One :class:`PlanRow` per m = 1..max_m.

    ``feasible`` is true when the per-MAV energy fits the battery and (with a target) the
    success reaches it.
    """
    ms = np.arange(1, max_m + 1)
    success = _success(inputs, ms)
    flight, hover = mission_energy_j(inputs)
    per_mavs = flight + hover + radio_energy_j(inputs, ms)  # the radio grows with m
    rows = []
    for m, s, per_mav in zip(ms, success, per_mavs.tolist(), strict=True):
        fits = inputs.battery_j is None or per_mav <= inputs.battery_j
        swarm = float(m) * per_mav
        per_success = swarm / float(s) if s > 0 else math.inf
        ok = bool(fits and (target is None or s >= target))
        rows.append(PlanRow(int(m), float(s), per_mav, swarm, per_success, ok))
    return rows


def smallest_odd_reaching(inputs: PlanInputs, target: float, limit: int = 10**7) -> int | None:
    """The smallest odd m whose success reaches ``target``, searched up to ``limit``.

    For p, q < 1/2 the success of odd sizes increases with m (Condorcet; Theorem 1; with
    correlated errors too, toward :func:`odd_success_limit`), so a doubling search
    brackets the answer and bisection finds it, in O(log m) evaluations. (Even sizes are
    not monotone under optimistic ties, e.g. p_2 = 0.16 < p_4 = 0.179 at p = 0.4, so they
    are not searched.) None if no odd m up to ``limit`` reaches it: at once when the
    target is at or above the odd swarms' limit, and with correlated errors (whose tails
    cost O(m) each) beyond 10**6 MAVs.
    """
    if inputs.p >= 0.5 or inputs.q >= 0.5:
        return None
    if inputs.correlation > 0 and inputs.byzantine == 0:
        if target >= odd_success_limit(inputs):
            return None
        limit = min(limit, 10**6)

    def ok(m: int) -> bool:
        return bool(_success(inputs, m) >= target)

    top = limit if limit % 2 else limit - 1
    hi = 1
    while not ok(hi):
        if hi >= top:
            return None
        hi = min(2 * hi + 1, top)
    lo = -1  # invariant: odd sizes <= lo fail, hi succeeds
    while hi - lo > 2:
        mid = (lo + hi) // 2
        mid += 1 - mid % 2  # the odd size at or above the midpoint, < hi
        if ok(mid):
            hi = mid
        else:
            lo = mid
    return hi


def comparison_size(m: int, tie: str) -> int | None:
    """The next smaller swarm size worth comparing with ``m``.

    With ``random`` ties an even size is no better than the odd size below it, so the
    comparison for an odd ``m`` is ``m - 2``; otherwise it is ``m - 1``. None for the
    smallest sizes.
    """
    step = 2 if tie == "random" and m % 2 == 1 else 1
    return m - step if m - step >= 1 else None


def plan(
    inputs: PlanInputs, target: float, max_m: int = 101, objective: str = "min-m"
) -> PlanResult:
    """The smallest swarm (or the most frugal one) that reaches a success target.

    Parameters
    ----------
    inputs : PlanInputs
    target : float
        Mission success target S, in (0, 1).
    max_m : int
        Largest swarm size considered.
    objective : {"min-m", "min-energy"}
        Which answer ``PlanResult.m`` holds; both are computed.

    Returns
    -------
    PlanResult
        Infeasible targets are answered with ``feasible=False`` and a ``reason``.

    Raises
    ------
    InputError
        A target outside (0, 1), ``max_m < 1`` or an unknown objective.
    """
    if isinstance(target, bool) or not (isinstance(target, int | float) and 0.0 < target < 1.0):
        raise InputError(
            f"target: {target!r}; give a success probability strictly between 0 and 1 "
            "(success 1 is reached by no finite swarm unless p = q = 0)"
        )
    if isinstance(max_m, bool) or not isinstance(max_m, int | np.integer) or max_m < 1:
        raise InputError(f"max_m: {max_m!r}; give a whole number >= 1")
    if objective not in OBJECTIVES:
        raise InputError(f"objective: {objective!r}; allowed: {', '.join(OBJECTIVES)}")
    max_m = int(max_m)
    table = plan_table(inputs, max_m, target)
    notes: list[str] = list(inputs.notes)
    flight, hover = mission_energy_j(inputs)
    per_mav = flight + hover + float(radio_energy_j(inputs, 1))
    reason = None
    good = [r for r in table if r.feasible]
    reach = [r for r in table if r.success >= target]
    min_m = good[0].m if good else None
    min_energy_m = min(good, key=lambda r: (r.energy_j_per_success, r.m)).m if good else None

    if inputs.battery_j is not None and per_mav > inputs.battery_j:
        reason = (
            f"each MAV needs {_j(per_mav)} J for the whole mission (flight {_j(flight)} J + "
            f"hover {_j(hover)} J), more than swarm.battery_j = {_j(inputs.battery_j)} J; "
            "no swarm size can fly it"
        )
    elif not good and reach and inputs.battery_j is not None:
        first = reach[0]
        reason = (
            f"m = {first.m} reaches the target, but each of its MAVs needs "
            f"{_j(first.energy_j_per_mav)} J (radio {_j(float(radio_energy_j(inputs, first.m)))} "
            f"J of it, which grows with m), more than swarm.battery_j = "
            f"{_j(inputs.battery_j)} J; no swarm size both reaches the target and fits"
        )
    elif not good:
        best = max(table, key=lambda r: (r.success, -r.m))
        short = (
            f"the best success is {format_number(best.success)} at m = {best.m}, below the "
            f"target {target:g}"
        )
        worse = [f"{n} = {v:g}" for n, v in (("p", inputs.p), ("q", inputs.q)) if v >= 0.5]
        cap = (1.0 - inputs.q) ** inputs.k
        if worse:
            reason = (
                f"{' and '.join(worse)} >= 1/2: majority voting cannot reduce such errors "
                f"(Theorem 1: odd swarms keep an error of 1/2 at 1/2 and make larger ones "
                f"worse); {short}"
            )
        elif inputs.advice_scope == "shared" and cap < target:
            reason = (
                f"with advice_scope shared every MAV reads the same wrong sign, so voting "
                f"cannot fix advice errors and success is at most (1 - q)^k = "
                f"{format_number(cap)} for any m, below the target {target:g}"
            )
        elif _beyond_correlation_limit(inputs, target):
            reason = (
                f"with errors.correlation = {inputs.correlation:g} every vote still errs "
                "with the floor P[pi > 1/2]: odd swarms, however large, succeed less often "
                f"than {format_number(odd_success_limit(inputs))}; {short}"
            )
        else:
            needed = smallest_odd_reaching(inputs, target)
            hint = f"; an odd swarm of m = {needed} reaches it" if needed is not None else ""
            reason = (
                f"no swarm of up to {max_m} MAVs reaches the target: {short}{hint} (raise max_m)"
            )
    chosen = min_m if objective == "min-m" else min_energy_m
    notes += _correlation_notes(inputs)

    if (inputs.p >= 0.5 or inputs.q >= 0.5) and good:
        notes.append(
            "an error probability >= 1/2: odd swarms do not reduce it (Theorem 1), so "
            "the answer rests on a low target (or on optimistic ties of even swarms)"
        )
    if chosen is not None:
        if inputs.tie == "optimistic" and chosen % 2 == 0 and chosen > 1:
            notes.append(
                f"m = {chosen} is even: its edge over m = {chosen - 1} comes from counting "
                f"an exact tie as correct (optimistic ties); with fair-coin ties "
                f"(tie random) m = {chosen} does no better than m = {chosen - 1}"
            )
        if inputs.tie == "random":
            notes.append(
                "with random ties an even swarm never beats the odd swarm one smaller "
                "(p_2d = p_2d-1), so the answer is odd"
            )
    return PlanResult(
        target=float(target),
        objective=objective,
        feasible=chosen is not None,
        m=chosen,
        min_m=min_m,
        min_energy_m=min_energy_m,
        reason=reason,
        notes=notes,
        table=table,
        inputs=inputs,
        max_m=max_m,
    )


def _j(energy_j: float) -> str:
    """An energy in joules, as every text output prints one."""
    return format_number(energy_j, "quantity")


def _beyond_correlation_limit(inputs: PlanInputs, target: float) -> bool:
    """Correlated errors put the target out of reach of every odd swarm."""
    return inputs.correlation > 0 and inputs.byzantine == 0 and target >= odd_success_limit(inputs)


def _correlation_notes(inputs: PlanInputs) -> list[str]:
    """What the plan's closed forms make of ``errors.correlation``."""
    rho = inputs.correlation
    if rho == 0:
        return []
    if inputs.byzantine > 0:
        return [
            f"errors.correlation = {rho:g} with Byzantine MAVs has no joint closed form: the "
            "plan takes the honest MAVs' errors as independent (verify measures the gap)"
        ]
    return [
        f"errors.correlation = {rho:g}: the MAVs of a decision err together (beta-binomial "
        "votes), so larger swarms gain less; odd swarms, however large, succeed less often "
        f"than {format_number(odd_success_limit(inputs))}"
    ]


# --------------------------------------------------------------------- from a scenario
def _mission_plans(scenario: Scenario, count: int) -> list[Any]:
    """The flight plans of the first ``count`` replications (one if shared)."""
    from mavsim.sim.prepare import mission_shared, prepare

    prepared = prepare(scenario)
    n = 1 if mission_shared(scenario) else count
    return [p.mission for p in prepared.plans(range(n))]


def inputs_from_scenario(
    scenario: Scenario,
    *,
    length_m: float | None = None,
    tie: str | None = None,
    plans: int = LENGTH_PLANS,
) -> PlanInputs:
    """Planner inputs from a resolved scenario.

    p, q, the tie policy, speed, energy model, vote window, battery and advice scope come
    from the scenario; the segments k and the mission length are those of its flight plans
    (the mean length over the plans of the first ``plans`` replications when plans are
    drawn per replication), unless ``length_m`` is given.

    Raises
    ------
    InputError
        The ``mavsim-java`` model (its plurality rule over street neighbours has no
        majority closed form), or a tie policy without one (unless ``tie`` is given).
    """
    s = scenario
    if not get_model(s.model).closed_forms:
        raise InputError(
            f"model: {s.model!r}; the planner's closed forms are those of the paper model "
            "(majority votes); use a paper scenario"
        )
    for key in ("recognition", "advice"):
        value = getattr(s.errors, key)
        if isinstance(value, PerMavErrors):
            # a list names each MAV, so it fixes the very swarm size the planner chooses
            raise InputError(
                f"errors.{key}: a list of {len(value)} per-MAV values fixes the swarm at "
                f"{len(value)} MAVs, and the planner chooses the swarm size; allowed: a "
                "number, or a distribution {dist: beta, mean: M, sd: S} (planned at its mean)"
            )
    notes: list[str] = []
    if tie is None:
        tie = s.decision.tie_break
        if tie not in theory.TIE_POLICIES:
            raise InputError(
                f"decision.tie_break: {tie!r} has no closed form; give tie "
                + "|".join(theory.TIE_POLICIES)
            )
    from mavsim.analysis import theory_conditions

    caveats = [c for c in theory_conditions(s) if not c.startswith("swarm.battery_j")]
    caveats = [c for c in caveats if not c.startswith("decision.tie_break")]
    # the plan's own note says what it makes of correlation with Byzantine MAVs
    caveats = [c for c in caveats if not c.startswith("errors.correlation and swarm.byzantine")]
    if caveats:
        notes.append(
            "the closed forms do not model: " + "; ".join(caveats) + " (verify measures the gap)"
        )
    if s.mission.kind == "explicit" and s.mission.landmarks:
        k = len(s.mission.landmarks) - 1
    else:
        k = int(s.mission.segments) if s.mission.segments is not None else 0
    if length_m is None or s.mission.kind == "tour":
        missions = _mission_plans(s, plans)
        ks = sorted({m.segments for m in missions})
        k = ks[0] if len(ks) == 1 else round(float(np.mean([m.segments for m in missions])))
        if len(ks) > 1:
            notes.append(f"the plans have {ks[0]}..{ks[-1]} segments; k = {k} is their mean")
        if length_m is None:
            lengths = [m.length_m for m in missions]
            length_m = float(np.mean(lengths))
            if len(missions) > 1 and max(lengths) > min(lengths):
                notes.append(
                    f"mission length {format_number(length_m, 'quantity')} m is the mean over "
                    f"the plans of {len(missions)} replications "
                    f"({format_number(min(lengths), 'quantity')}-"
                    f"{format_number(max(lengths), 'quantity')} m)"
                )
    from mavsim.physics.radio_energy import radio_costs_j

    send_j, receive_j = radio_costs_j(s.energy.radio)
    return PlanInputs(
        p=float(s.errors.recognition),
        q=float(s.errors.advice),
        k=int(k),
        length_m=float(length_m),
        speed_mps=float(s.swarm.speed_mps),
        energy_model=s.energy.model,
        vote_window_s=float(s.radio.vote_window_s),
        battery_j=None if s.swarm.battery_j is None else float(s.swarm.battery_j),
        tie=tie,
        advice_scope=s.errors.advice_scope,
        notes=tuple(notes),
        byzantine=int(s.swarm.byzantine),
        correlation=float(s.errors.correlation),
        radio_send_j=send_j,
        radio_receive_j=receive_j,
    )


def capture_warnings(inputs: PlanInputs) -> PlanInputs:
    """``inputs`` with the power model's warnings (e.g. speed out of range) as notes."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mission_energy_j(inputs)
    extra = tuple(str(w.message) for w in caught)
    return replace(inputs, notes=inputs.notes + extra) if extra else inputs


# -------------------------------------------------------------------------- verify
def verify(
    result: PlanResult,
    scenario: Scenario,
    replications: int,
    *,
    engine: str | None = None,
    sizes: Sequence[int] | None = None,
) -> dict[str, Any]:
    """Simulate the chosen size (and the next smaller one) and compare with the theory.

    Parameters
    ----------
    result : PlanResult
        A feasible plan (or give ``sizes``).
    scenario : Scenario
        The scenario the plan came from, with the plan's p, q and k already applied.
    replications : int
        Replications per size.
    engine : str, optional
        Simulator engine (default: the scenario's).
    sizes : sequence of int, optional
        Sizes to simulate; default the answer and :func:`comparison_size` of it.

    Returns
    -------
    dict
        ``{"replications", "engine", "seed", "rows": [{"m", "success", "ci95",
        "theory", "gap", "within_ci", "energy_j_per_mav", "energy_j_per_mav_theory"}],
        "conditions"}``, also stored in ``result.verify``. ``gap`` is simulated minus
        theory success: with the ideal radio and the paper model it is sampling noise;
        otherwise it is the cost of what the theory does not see.
    """
    from mavsim.analysis import summarize, theory_conditions
    from mavsim.scenario import replace_dotted

    if isinstance(replications, bool) or not isinstance(replications, int) or replications < 1:
        raise InputError(f"verify: {replications!r} replications; give a whole number >= 1")
    if result.inputs.tie != scenario.decision.tie_break:
        raise InputError(
            f"verify: the plan uses {result.inputs.tie} ties but the scenario simulates "
            f"decision.tie_break = {scenario.decision.tie_break}; they must agree (the "
            "simulator has no pessimistic policy)"
        )
    if result.inputs.correlation != scenario.errors.correlation:
        raise InputError(
            f"verify: the plan assumes errors.correlation = {result.inputs.correlation:g} but "
            f"the scenario simulates {scenario.errors.correlation:g}; they must agree"
        )
    if sizes is None:
        if result.m is None:
            raise InputError("verify: the target is infeasible, there is no size to verify")
        other = comparison_size(result.m, result.inputs.tie)
        sizes = [result.m] + ([other] if other is not None else [])
    try:
        from mavsim.sim import simulate
    except ImportError as exc:  # pragma: no cover - depends on the build
        raise MavsimError(f"verify: needs the simulator, which is not available: {exc}") from exc

    rows = []
    used_engine = None
    for m in sizes:
        cell = replace_dotted(
            scenario,
            {
                "swarm.size": int(m),
                "swarm.byzantine": result.inputs.byzantine,
                "run.replications": replications,
            },
        )
        try:
            run = simulate(cell, engine=engine)
        except ImportError as exc:
            raise MavsimError(
                f"verify: needs the simulator engine, which is not available: {exc}"
            ) from exc
        used_engine = run.engine
        summary = summarize(run.records, cell)
        ms = summary["mission_success"]
        theory_s = float(_success(result.inputs, m))
        lo, hi = ms["ci95"]
        rows.append(
            {
                "m": int(m),
                "success": ms["rate"],
                "ci95": [lo, hi],
                "theory": theory_s,
                "gap": None if ms["rate"] is None else ms["rate"] - theory_s,
                "within_ci": bool(lo is not None and hi is not None and lo <= theory_s <= hi),
                "energy_j_per_mav": summary["energy_j_per_mav"]["mean"],
                "energy_j_per_mav_theory": result.row(int(m)).energy_j_per_mav
                if m <= result.max_m
                else None,
            }
        )
    out = {
        "replications": replications,
        "engine": used_engine,
        "seed": scenario.run.seed,
        "rows": rows,
        "conditions": theory_conditions(scenario),
    }
    result.verify = out
    return out


# -------------------------------------------------------------------------- figure
def plan_figure(result: PlanResult) -> Figure:
    """Success and energy per successful mission against m, target and answer marked.

    Uses the house style of :mod:`mavsim.plot`.
    """
    from mavsim.style import PALETTE, new_figure, plot_style

    # the sizes around the answer, not the flat tail up to max_m
    focus = result.m or max(result.table, key=lambda r: (r.success, -r.m)).m
    shown = result.table[: min(result.max_m, max(20, 3 * focus))]
    ms = np.array([r.m for r in shown])
    success = np.array([r.success for r in shown])
    per_success = np.array([r.energy_j_per_success for r in shown])
    with plot_style():
        fig = new_figure(6.8, 2.8)
        ax1, ax2 = fig.subplots(1, 2, sharex=True)
        ax1.plot(ms, success, ".-", color=PALETTE[0], label="theory")
        ax1.axhline(result.target, color="0.4", lw=0.8, ls="--", label=f"target {result.target:g}")
        ax1.set_ylim(-0.02, 1.02)
        ax1.set_xlabel("swarm size m")
        ax1.set_ylabel("mission success")
        finite = np.isfinite(per_success)
        scale, unit = (1e3, "kJ") if np.nanmax(per_success[finite], initial=0) >= 1e4 else (1, "J")
        ax2.plot(ms[finite], per_success[finite] / scale, ".-", color=PALETTE[1])
        ax2.set_xlabel("swarm size m")
        ax2.set_ylabel(f"energy per successful mission ({unit})")
        if np.any(finite) and np.nanmax(per_success[finite]) / np.nanmin(per_success[finite]) > 50:
            ax2.set_yscale("log")
        if result.m is not None:
            row = result.row(result.m)
            for ax, y in ((ax1, row.success), (ax2, row.energy_j_per_success / scale)):
                ax.plot(result.m, y, "o", color="black", ms=6, mfc="none", zorder=3)
                ax.annotate(
                    f"m = {result.m}",
                    (result.m, y),
                    textcoords="offset points",
                    xytext=(6, -10),
                    fontsize=7,
                )
        else:
            ax1.set_title("infeasible: no m reaches the target", fontsize=8)
        ax1.legend(loc="lower right")
        inp = result.inputs
        fig.suptitle(
            f"p = {inp.p:g}, q = {inp.q:g}, k = {inp.k}, {inp.length_m:.0f} m, ties {inp.tie}"
            + (f", ρ = {inp.correlation:g}" if inp.correlation else ""),
            fontsize=8,
        )
    return fig
