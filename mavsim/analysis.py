"""Aggregation of replication records: Wilson intervals, means, theory (docs/model.md 3.7, 5).

(Over 800 lines on purpose: every summary number and the closed form printed beside it
are defined here together, so that run, sweep and report cannot mean different things.)

:func:`summarize` turns the :class:`~mavsim.records.ReplicationRecord` rows of a run into
the summary object of ``mavsim run --json`` (docs/architecture.md "Run summary"), beside
the closed-form values of :mod:`mavsim.theory` where the theory applies
(:func:`theory_conditions`). :func:`theory_for` gives those values for a scenario alone,
for sweep summaries.

Metric definitions
------------------
``mission_success``
    Fraction of replications with ``success_majority`` (at least ceil(m/2) MAVs reached
    the target correctly).
``recognition_decision_error``, ``advice_decision_error``
    ``sum(*_wrong) / sum(*_decisions)`` over all replications: the MAVs' decisions after
    the vote, pooled, so a swarm whose radio reaches nobody has a lone MAV's error rate.
    The MAVs of a group decide alike, so the Wilson interval is taken on the effective
    number of trials with replications as clusters (:class:`RateSums`). Under the
    theory's conditions the rate is p_m (resp. q_m).
``segment_error``
    The probability that an attempted segment goes wrong, estimated as
    ``failed / attempted`` with, per replication, ``attempted = min(segments_correct + 1,
    segments)`` and ``failed = 1`` if ``segments_correct < segments`` else 0: a
    replication attempts its segments in order and stops at the first wrong one (the
    ``abort`` semantics), so this is the maximum-likelihood estimate of the per-segment
    error of a geometric process. Its theory is ``1 - (1 - p_m)(1 - q_m)``.
    ``segments_correct`` counts the leading plan segments that *some* group flew with
    every decision correct, so when a swarm splits this measures how far its best
    group got, which can exceed what ``mission_success`` (a majority of the MAVs at
    the target) suggests; under the theory's conditions the swarm never splits and the
    two agree.
Means (``energy_j_per_mav``, ``energy_j_swarm``, ``energy_radio_j_per_mav``,
``distance_m``, ``flight_time_s``, ``round_accuracy``) carry a normal-approximation 95%
interval (:func:`mean_ci`).
"""

from __future__ import annotations

import math
import operator
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from mavsim.models.paper.theory import THEORY_TIES
from mavsim.models.registry import get_model
from mavsim.record_columns import RecordColumns
from mavsim.records import (
    HEADLINE_SUCCESS,
    REPLICATION_FIELDS,
    REPLICATION_SCHEMA,
    ReplicationRecord,
)
from mavsim.scenario.spec import PerMavErrors

if TYPE_CHECKING:
    import pyarrow as pa

    from mavsim.scenario import Scenario

#: Two-sided 95% standard normal quantile.
Z95 = 1.959964

#: Metrics with a rate (Wilson interval) and a theory value.
RATE_METRICS: tuple[str, ...] = (
    "mission_success",
    "recognition_decision_error",
    "advice_decision_error",
    "segment_error",
)
#: Metrics with a mean and a normal-approximation interval.
MEAN_METRICS: tuple[str, ...] = (
    "round_accuracy",
    "energy_j_per_mav",
    "energy_j_swarm",
    "energy_radio_j_per_mav",
    "energy_wm_per_mav",
    "distance_m",
    "flight_time_s",
)
#: Every metric of a sweep summary row (docs/architecture.md "Sweep output").
METRICS: tuple[str, ...] = RATE_METRICS + MEAN_METRICS


def wilson_interval(k: float, n: float, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion k / n.

    Parameters
    ----------
    k : int
        Successes, ``0 <= k <= n``.
    n : int
        Trials, >= 0.
    z : float
        Standard normal quantile (1.959964 for 95%).

    Returns
    -------
    (lo, hi) : tuple of float
        The interval, within [0, 1]; ``(nan, nan)`` when n = 0.

    Examples
    --------
    >>> lo, hi = wilson_interval(5, 10)
    >>> round(lo, 4), round(hi, 4)
    (0.2366, 0.7634)
    """
    if n < 0 or k < 0 or k > n:
        raise ValueError(f"wilson_interval needs 0 <= k <= n, got k={k}, n={n}")
    if n == 0:
        return (math.nan, math.nan)
    z2 = z * z
    denom = n + z2
    centre = (k + z2 / 2.0) / denom
    half = z / denom * math.sqrt(k * (n - k) / n + z2 / 4.0)
    # Exact bounds at the edges, free of rounding.
    lo = 0.0 if k == 0 else max(0.0, centre - half)
    hi = 1.0 if k == n else min(1.0, centre + half)
    return (lo, hi)


#: Counts up to which :func:`rate_interval` widens Wilson's bound to the exact one.
SMALL_COUNT = 3.0


def rate_interval(k: float, n: float, z: float = Z95) -> tuple[float, float]:
    """Wilson's interval, widened to the exact bound next to 0 and n events.

    Wilson's lower bound at 1 to 3 events lies above the Clopper-Pearson bound (at one
    event about 0.18 / n against 0.025 / n), so for rates of a fraction of 1 / n its
    coverage falls to about 0.84 (Brown, Cai and DasGupta 2001). For ``0 < k <= 3`` the
    lower bound is therefore the smaller of Wilson's and the exact one (symmetrically the
    upper bound for ``0 < n - k <= 3``). `k` may be fractional (effective trials).

    Parameters
    ----------
    k : float
        Events, ``0 <= k <= n``.
    n : float
        Trials, >= 0.
    z : float
        Standard normal quantile (1.959964 for 95%).

    Returns
    -------
    (lo, hi) : tuple of float
        The interval, within [0, 1]; ``(nan, nan)`` when n = 0.

    Examples
    --------
    >>> lo, hi = rate_interval(1, 1000)
    >>> round(lo * 1000, 4), round(wilson_interval(1, 1000)[0] * 1000, 4)
    (0.0253, 0.1765)
    """
    lo, hi = wilson_interval(k, n, z)
    if n <= 0:
        return (lo, hi)
    from scipy.special import betaincinv

    tail = math.erfc(z / math.sqrt(2.0)) / 2.0  # one-sided level, 0.025 at z = 1.96
    if 0.0 < k <= SMALL_COUNT:
        lo = min(lo, float(betaincinv(k, n - k + 1.0, tail)))
    if 0.0 < n - k <= SMALL_COUNT:
        hi = max(hi, float(betaincinv(k + 1.0, n - k, 1.0 - tail)))
    return (lo, hi)


def mean_ci(values: Iterable[float] | NDArray[Any], z: float = Z95) -> tuple[float, float, float]:
    """Mean with a normal-approximation confidence interval.

    ``mean -+ z s / sqrt(n)`` with the sample standard deviation s (ddof = 1). NaN values
    are left out (e.g. ``round_accuracy`` of the ``paper`` model).

    Parameters
    ----------
    values : iterable of float
    z : float
        Standard normal quantile.

    Returns
    -------
    (mean, lo, hi) : tuple of float
        ``(nan, nan, nan)`` without values; ``(x, nan, nan)`` for a single value (no
        spread can be estimated from one value).
    """
    x = np.asarray(list(values) if not isinstance(values, np.ndarray) else values, dtype=float)
    x = x[~np.isnan(x)]
    n = x.size
    if n == 0:
        return (math.nan, math.nan, math.nan)
    mean = float(x.mean())
    if n == 1:
        return (mean, math.nan, math.nan)
    half = z * float(x.std(ddof=1)) / math.sqrt(n)
    return (mean, mean - half, mean + half)


# -- theory ---------------------------------------------------------------------------------


def theory_conditions(scenario: Scenario) -> list[str]:
    """Why the closed forms of :mod:`mavsim.theory` do not apply (empty if they do).

    The model decides (:meth:`mavsim.models.registry.SimModel.theory_problems`): for the
    ``paper`` model, :func:`mavsim.models.paper.theory.theory_conditions`; a model without
    those closed forms gets one reason naming it.
    """
    return get_model(scenario.model).theory_problems(scenario)


def _planned_segments(scenario: Scenario) -> int | None:
    mission = scenario.mission
    if mission.kind == "path":
        return mission.segments
    if mission.kind == "explicit" and mission.landmarks:
        return len(mission.landmarks) - 1
    return None  # tours: the number of legs depends on the terrain


def _decision_errors(scenario: Scenario) -> tuple[float, float] | None:
    """(p_m, q_m) when the theory applies, else None."""
    if theory_conditions(scenario):
        return None
    from mavsim.theory import majority_error

    m = scenario.swarm.size
    tie = scenario.decision.tie_break
    if scenario.swarm.byzantine > 0:
        return _byzantine_errors(scenario)
    if _per_mav(scenario):
        return _unequal_errors(scenario)
    # correlated errors: the beta-binomial majority error (rho = 0 keeps the binomial)
    rho = scenario.errors.correlation or None
    p_m = float(majority_error(m, scenario.errors.recognition, tie, rho=rho))
    if scenario.errors.advice_scope == "shared":
        q_m = float(scenario.errors.advice)  # one wrong sign for all: voting cannot help
    else:
        q_m = float(majority_error(m, scenario.errors.advice, tie, rho=rho))
    return p_m, q_m


def _per_mav(scenario: Scenario) -> bool:
    """Whether a per-MAV list sets the recognition or the advice error probabilities."""
    e = scenario.errors
    return isinstance(e.recognition, PerMavErrors) or isinstance(e.advice, PerMavErrors)


def _unequal_tails(scenario: Scenario) -> tuple[tuple[float, float], tuple[float, float]]:
    """((p_m, 1 - p_m), (q_m, 1 - q_m)) of per-MAV error probabilities, as direct tails.

    The Poisson-binomial majority, or the log-odds weighted vote under
    ``decision.rule: weighted``; a number is the same probability for every MAV.
    """
    from mavsim.theory_beyond import (
        poisson_binomial_majority_error,
        poisson_binomial_majority_success,
        weighted_vote_error,
        weighted_vote_success,
    )

    s = scenario
    m, tie = s.swarm.size, s.decision.tie_break
    if s.decision.rule == "weighted":
        error, success = weighted_vote_error, weighted_vote_success
    else:
        error, success = poisson_binomial_majority_error, poisson_binomial_majority_success

    def tails(value: float | PerMavErrors) -> tuple[float, float]:
        probs = list(value) if isinstance(value, PerMavErrors) else [float(value)] * m
        return float(error(probs, tie)), float(success(probs, tie))

    rec = tails(_number_or_list(s.errors.recognition))
    adv = tails(_number_or_list(s.errors.advice))
    return rec, adv


def _number_or_list(value: Any) -> float | PerMavErrors:
    return value if isinstance(value, PerMavErrors) else float(value)


def _unequal_errors(scenario: Scenario) -> tuple[float, float]:
    """(p_m, q_m) of per-MAV error probabilities (a shared sign is wrong with q)."""
    (p_m, _), (q_m, _) = _unequal_tails(scenario)
    if scenario.errors.advice_scope == "shared":
        q_m = float(scenario.errors.advice)
    return p_m, q_m


def _byzantine_errors(scenario: Scenario) -> tuple[float, float]:
    """(p_m, q_m) with ``swarm.byzantine`` liars (binary alternatives, exact).

    A shared sign misleads every honest MAV with probability q; else the honest MAVs read
    it right and only the liars vote wrong.
    """
    from mavsim.theory_beyond import byzantine_majority_error

    s = scenario
    m, f, tie = s.swarm.size, s.swarm.byzantine, s.decision.tie_break
    p_m = float(byzantine_majority_error(m, f, s.errors.recognition, tie))
    q = float(s.errors.advice)
    if s.errors.advice_scope == "shared":
        q_m = q + (1.0 - q) * float(byzantine_majority_error(m, f, 0.0, tie))
    else:
        q_m = float(byzantine_majority_error(m, f, q, tie))
    return p_m, q_m


def energy_theory_conditions(scenario: Scenario) -> list[str]:
    """Why the energy closed form (:func:`energy_theory_j`) does not apply (empty if it does).

    It holds where the swarm never splits and every MAV flies the plan until its group is
    lost: under the theory's conditions (:func:`theory_conditions`, abort on error), or
    without errors at all (p = q = 0) and without failures or a battery limit.
    """
    s = scenario
    model = get_model(s.model)
    if not model.closed_forms:
        return model.theory_problems(s)
    if not theory_conditions(s):
        return []
    if s.errors.recognition == 0 and s.errors.advice == 0:
        reasons = []
        if s.faults.failure_rate_per_s > 0:
            reasons.append("faults.failure_rate_per_s > 0")
        if s.swarm.battery_j is not None:
            reasons.append("swarm.battery_j is set")
        return reasons
    return ["errors with decision.on_error other than abort, or outside the theory"]


def energy_theory_j(legs_j: Sequence[float], hover_j: float, p_m: float, q_m: float) -> float:
    """Expected energy of one MAV flying a plan under abort, swarm never splitting (J).

    At segment i, reached with probability ``S^i`` (``S = (1 - p_m)(1 - q_m)``), the
    swarm hovers one vote window for the advice (``hover_j``), and with probability
    ``1 - q_m`` flies the leg (``legs_j[i]``) and hovers one more window to recognise:
    ``E = sum_i S^i (h + (1 - q_m)(L_i + h))``. Without errors it is the planned route
    plus two hover windows per segment.

    Parameters
    ----------
    legs_j : sequence of float
        Flight energy of each leg of the plan (J), in order.
    hover_j : float
        Hover energy of one vote window (J).
    p_m, q_m : float
        The swarm's recognition and advice decision errors.

    Returns
    -------
    float

    Examples
    --------
    >>> energy_theory_j([100.0, 100.0], 10.0, 0.0, 0.0)
    240.0
    """
    reach = 1.0
    total = 0.0
    for leg in legs_j:
        total += reach * (hover_j + (1.0 - q_m) * (leg + hover_j))
        reach *= (1.0 - p_m) * (1.0 - q_m)
    return total


def radio_energy_theory_j(scenario: Scenario, segments: int) -> float:
    """The closed form of ``energy_radio_j_per_mav`` for a plan of `segments` (J).

    0 when ``energy.radio`` is off (exactly known). Where the energy closed form holds
    (:func:`decision_errors`) the swarm never splits, so each of its vote windows costs
    every MAV ``send_j + (m - 1) receive_j`` when the radio delivers every message (ideal
    radio, loss 0, no blackouts); the windows are counted as :func:`energy_theory_j`
    counts the hover windows. NaN elsewhere: a lost message is not received, so the count
    is random.
    """
    from mavsim.physics.radio_energy import radio_costs_j

    send_j, receive_j = radio_costs_j(scenario.energy.radio)
    if send_j == 0 and receive_j == 0:
        return 0.0
    errs = decision_errors(scenario)
    r = scenario.radio
    delivers_all = (
        r.model == "ideal"
        and r.loss == 0
        and r.latency_s <= r.vote_window_s
        and not scenario.faults.blackouts
    )
    if errs is None or not delivers_all:
        return math.nan
    window_j = send_j + (scenario.swarm.size - 1) * receive_j
    return energy_theory_j([0.0] * segments, window_j, *errs)


def decision_errors(scenario: Scenario) -> tuple[float, float] | None:
    """(p_m, q_m) of the energy closed form, or None where it does not apply."""
    if energy_theory_conditions(scenario):
        return None
    if scenario.errors.recognition == 0 and scenario.errors.advice == 0:
        return (0.0, 0.0)
    return _decision_errors(scenario)


def theory_for(scenario: Scenario, segments: int | None = None) -> dict[str, float | None]:
    """Closed-form values of every metric of :data:`METRICS` (None where none applies).

    Parameters
    ----------
    scenario : Scenario
    segments : int, optional
        Number of segments k of the plan; by default the planned k of a ``path`` or
        ``explicit`` mission (for tours mission success then has no theory value).

    Returns
    -------
    dict
        metric -> value or None. ``recognition_decision_error`` is p_m (the beta-binomial
        majority error with ``errors.correlation``), ``advice_decision_error`` q_m (q for
        ``advice_scope: shared``), ``segment_error``
        ``1 - (1 - p_m)(1 - q_m)`` and ``mission_success`` ``((1 - p_m)(1 - q_m))^k``
        (``mavsim.theory.plan_success`` for per-MAV advice).
    """
    out: dict[str, float | None] = dict.fromkeys(METRICS)
    errs = _decision_errors(scenario)
    if errs is None:
        return out
    p_m, q_m = errs
    out["recognition_decision_error"] = p_m
    out["advice_decision_error"] = q_m
    out["segment_error"] = 1.0 - (1.0 - p_m) * (1.0 - q_m)
    k = segments if segments is not None else _planned_segments(scenario)
    if k is not None:
        out["mission_success"] = _mission_success(scenario, k, p_m, q_m)
    return out


def _mission_success(scenario: Scenario, k: int, p_m: float, q_m: float) -> float:
    s = scenario
    if s.errors.advice_scope == "shared":
        return ((1.0 - p_m) * (1.0 - q_m)) ** k
    m, e, tie = s.swarm.size, s.errors, s.decision.tie_break
    # the closed forms of each case, from the success tails (precise when p_m is tiny)
    if s.swarm.byzantine > 0:
        from mavsim.theory_beyond import byzantine_plan_success

        return float(byzantine_plan_success(k, m, s.swarm.byzantine, e.recognition, e.advice, tie))
    if _per_mav(s):
        (_, p_ok), (_, q_ok) = _unequal_tails(s)
        return (p_ok * q_ok) ** k
    if e.correlation > 0:
        from mavsim.theory_beyond import correlated_plan_success

        return float(correlated_plan_success(k, m, e.recognition, e.advice, e.correlation, tie))
    from mavsim.theory import plan_success

    return float(plan_success(k, m, e.recognition, e.advice, tie))


# -- summary --------------------------------------------------------------------------------


def _columns(
    records: Sequence[ReplicationRecord] | pa.Table | Any,
) -> dict[str, NDArray[Any]]:
    """Record columns as numpy arrays, from records, a pyarrow Table or a DataFrame."""
    table: Any = records
    if isinstance(records, RecordColumns):  # the fast engine's: no record is built
        return {name: records.column(name) for name in REPLICATION_FIELDS}
    if hasattr(records, "column_names"):  # pyarrow.Table
        return {name: table.column(name).to_numpy() for name in REPLICATION_FIELDS}
    if hasattr(records, "columns") and hasattr(records, "__getitem__"):  # pandas.DataFrame
        return {name: np.asarray(table[name]) for name in REPLICATION_FIELDS}
    rows = list(records)
    out: dict[str, NDArray[Any]] = {}
    for name in REPLICATION_FIELDS:
        get = operator.attrgetter(name)
        dtype = _NUMPY_DTYPES.get(name)
        if dtype is None:  # strings
            out[name] = np.asarray([get(r) for r in rows], dtype=object)
        else:  # fromiter with a dtype avoids numpy's type inference per element
            out[name] = np.fromiter(map(get, rows), dtype=dtype, count=len(rows))
    return out


_NUMPY_DTYPES: dict[str, Any] = {
    f.name: {"int64": np.int64, "double": np.float64, "bool": np.bool_}.get(str(f.type))
    for f in REPLICATION_SCHEMA
}


def _num(x: float | None) -> float | None:
    """JSON-ready number: NaN and infinities become None."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _clustered_rate(sums: RateSums, theory: float | None) -> dict[str, Any]:
    lo, hi = sums.interval()
    return {"rate": _num(sums.rate), "ci95": [_num(lo), _num(hi)], "theory": _num(theory)}


def _mean(values: NDArray[Any], theory: float | None = None) -> dict[str, Any]:
    mean, lo, hi = mean_ci(values)
    return {"mean": _num(mean), "ci95": [_num(lo), _num(hi)], "theory": _num(theory)}


def _sum(col: NDArray[Any]) -> int:
    return int(col.sum()) if col.size else 0


#: Record columns (events, trials, independent group decisions) of each rate metric.
RATE_COLUMNS: dict[str, tuple[str, str, str]] = {
    "recognition_decision_error": (
        "recognition_wrong",
        "recognition_decisions",
        "recognition_group_decisions",
    ),
    "advice_decision_error": ("advice_wrong", "advice_decisions", "advice_group_decisions"),
    "segment_error": ("segment_pairs_wrong", "segment_pairs", "segment_groups"),
}

#: Why MAVs are lost: summary key -> record column (docs/metrics.md "Losses").
LOSS_COLUMNS: dict[str, str] = {
    "wrong": "mavs_lost_wrong",
    "retries": "mavs_lost_retries",
    "legs": "mavs_lost_legs",
    "separated": "mavs_lost_separated",
    "battery": "mavs_battery_out",
    "failure": "mavs_failed",
}


def rate_sums(columns: Mapping[str, Any], metric: str) -> RateSums:
    """The :class:`RateSums` of a rate metric from record columns.

    Parameters
    ----------
    columns : mapping
        Record column name -> per-replication values (a dict of arrays, a pyarrow Table
        or a DataFrame indexed by column name).
    metric : str
        One of :data:`RATE_METRICS`. ``mission_success`` is a rate over replications, each
        one independent trial (:data:`mavsim.records.HEADLINE_SUCCESS`).

    Returns
    -------
    RateSums
    """
    if metric == "mission_success":
        k = np.asarray(columns[HEADLINE_SUCCESS], dtype=float)
        ones = np.ones_like(k)
        return RateSums.of(k, ones, ones)
    if metric not in RATE_COLUMNS:
        raise ValueError(f"{metric!r} is not a rate metric; use one of {', '.join(RATE_METRICS)}")
    k_col, n_col, g_col = RATE_COLUMNS[metric]
    return RateSums.of(columns[k_col], columns[n_col], columns[g_col])


def rate_sums_columns(metric: str) -> tuple[str, ...]:
    """The record columns :func:`rate_sums` reads for `metric`."""
    if metric == "mission_success":
        return (HEADLINE_SUCCESS,)
    return RATE_COLUMNS[metric]


def summarize(
    records: Sequence[ReplicationRecord] | pa.Table | Any, scenario: Scenario
) -> dict[str, Any]:
    """The run summary (``mavsim run --json`` without the run metadata).

    Parameters
    ----------
    records : sequence of ReplicationRecord, pyarrow.Table or pandas.DataFrame
        The replications of one scenario (tables need the record columns).
    scenario : Scenario
        The resolved scenario they come from.

    Returns
    -------
    dict
        The keys of docs/architecture.md "Run summary", in that order, with plain JSON
        types (undefined values such as a rate over zero decisions are None). Rates are
        ``{"rate", "ci95": [lo, hi], "theory"}`` with 95% intervals on the effective
        trials (:class:`RateSums`); means are ``{"mean", "ci95", "theory"}``. The
        mission-success theory is the mean over replications of the plan success for
        each replication's own number of segments; ``round_accuracy``'s theory is the
        mean of ``round_accuracy_theory``. ``decisions`` is the number of swarm decisions
        (``group_decisions``). ``mavs_lost_by`` splits ``mavs_lost`` by reason
        (:data:`LOSS_COLUMNS`). Every key is defined in docs/metrics.md.
    """
    c = _columns(records)
    n_reps = int(c["replication"].size)
    errs = _decision_errors(scenario)
    segments = c["segments"].astype(np.int64)

    success_theory: float | None = None
    theory = dict.fromkeys(METRICS)
    if errs is not None:
        theory = theory_for(scenario)
        if n_reps:
            ks, counts = np.unique(segments, return_counts=True)
            success_theory = float(
                sum(
                    cnt * _mission_success(scenario, int(k), *errs)
                    for k, cnt in zip(ks, counts, strict=True)
                )
                / n_reps
            )
        else:
            success_theory = theory["mission_success"]
    theory["mission_success"] = success_theory
    # closed forms per replication (its own plan): their mean is the metric's theory
    acc_theory = c["round_accuracy_theory"].astype(float)
    if acc_theory.size and not np.isnan(acc_theory).any():
        theory["round_accuracy"] = float(acc_theory.mean())
    e_theory = c["energy_j_per_mav_theory"].astype(float)
    if e_theory.size and not np.isnan(e_theory).any():
        theory["energy_j_per_mav"] = float(e_theory.mean())
        theory["energy_j_swarm"] = float(e_theory.mean()) * scenario.swarm.size
    # off, the radio energy is 0 by construction: no closed form worth checking
    radio = scenario.energy.radio
    r_theory = c["energy_radio_j_per_mav_theory"].astype(float)
    radio_on = radio.preset is not None or radio.send_j > 0 or radio.receive_j > 0
    if radio_on and r_theory.size and not np.isnan(r_theory).any():
        theory["energy_radio_j_per_mav"] = float(r_theory.mean())

    counts_rounds = get_model(scenario.model).rounds
    out: dict[str, Any] = {
        "scenario": scenario.name,
        "model": scenario.model,
        "replications": n_reps,
        "swarm_size": scenario.swarm.size,
        # the MAVs' mean error probabilities (a list or a distribution is in the manifest)
        "recognition_error": float(scenario.errors.recognition),
        "advice_error": float(scenario.errors.advice),
    }
    # replications are independent trials: mission success needs no clustering
    k_ok = _sum(c[HEADLINE_SUCCESS])
    lo, hi = rate_interval(k_ok, n_reps)
    out["mission_success"] = {
        "rate": _num(k_ok / n_reps) if n_reps else None,
        "ci95": [_num(lo), _num(hi)],
        "theory": _num(success_theory),
    }
    for metric in RATE_METRICS[1:]:
        out[metric] = _clustered_rate(rate_sums(c, metric), theory[metric])
    for metric in MEAN_METRICS:
        out[metric] = _mean(c[metric].astype(float), theory[metric])
    out.update(
        {
            "messages": {
                "sent": _sum(c["messages_sent"]),
                "delivered": _sum(c["messages_delivered"]),
                "lost": _sum(c["messages_lost"]),
            },
            "decisions": _sum(c["group_decisions"]),
            "rounds": _sum(c["rounds"]) if counts_rounds else None,
            "splits": _sum(c["splits"]),
            "mavs_lost": _sum(c["mavs_lost"]),
            "mavs_lost_by": {key: _sum(c[col]) for key, col in LOSS_COLUMNS.items()},
        }
    )
    return out


@dataclass
class RateSums:
    """Running sums for a pooled rate ``sum(k_i) / sum(n_i)`` over replications i.

    The decisions of one replication are not independent (with an ideal radio the MAVs
    of a group decide alike), so :meth:`interval` works on the effective number of
    independent trials (:meth:`effective_trials`), estimated from clusters: the
    replications, and within them the group decisions ``g_i`` (one vote of one group,
    however many MAVs it has). Sums merge, so chunks of a sweep can be combined.

    Attributes
    ----------
    k, n : float
        Events (e.g. wrong MAV decisions) and trials (MAV decisions), summed.
    kk, kn, nn : float
        Sums of ``k_i^2``, ``k_i n_i`` and ``n_i^2`` (the between-replication variance).
    reps : int
        Replications (clusters) summed.
    groups : float
        Independent group decisions, summed: the effective trials at 0 or ``n`` events.
    """

    k: float = 0.0
    n: float = 0.0
    kk: float = 0.0
    kn: float = 0.0
    nn: float = 0.0
    reps: int = 0
    groups: float = 0.0

    @classmethod
    def of(cls, k: Any, n: Any, groups: Any = None) -> RateSums:
        """Sums of per-replication counts ``k`` (events), ``n`` (trials), ``groups``.

        Without `groups` every trial is taken as independent (``groups = n``).
        """
        ka = np.asarray(k, dtype=float)
        na = np.asarray(n, dtype=float)
        ga = na if groups is None else np.asarray(groups, dtype=float)
        return cls(
            float(ka.sum()),
            float(na.sum()),
            float((ka * ka).sum()),
            float((ka * na).sum()),
            float((na * na).sum()),
            int(ka.size),
            float(ga.sum()),
        )

    def __add__(self, other: RateSums) -> RateSums:
        return RateSums(
            self.k + other.k,
            self.n + other.n,
            self.kk + other.kk,
            self.kn + other.kn,
            self.nn + other.nn,
            self.reps + other.reps,
            self.groups + other.groups,
        )

    @property
    def rate(self) -> float:
        """The pooled rate (NaN without trials)."""
        return self.k / self.n if self.n > 0 else math.nan

    def effective_trials(self) -> float:
        """Trials worth of independent information.

        At most ``min(n, groups)``: the MAVs of one group decision count once. With
        ``0 < rate < 1`` and at least two replications it is ``r (1 - r) / var``, ``var``
        the ratio estimator's between-replication variance, when that is smaller. At a
        rate of 0 or 1 no variance can be estimated and it is ``groups``, the number of
        independent group decisions (never the MAV decisions).
        """
        if self.n <= 0:
            return 0.0
        cap = min(self.n, self.groups) if self.groups > 0 else self.n
        r = self.k / self.n
        if self.reps < 2 or r <= 0.0 or r >= 1.0:
            return cap
        resid = self.kk - 2.0 * r * self.kn + r * r * self.nn  # sum (k_i - r n_i)^2
        var = self.reps / (self.reps - 1) * max(resid, 0.0) / (self.n * self.n)
        if var <= 0.0:
            return cap
        return min(cap, r * (1.0 - r) / var)

    def interval(self, z: float = Z95) -> tuple[float, float]:
        """95% interval of the rate on the effective trials (:func:`rate_interval`)."""
        n_eff = self.effective_trials()
        if n_eff <= 0:
            return (math.nan, math.nan)
        return rate_interval(self.rate * n_eff, n_eff, z)


def theory_outside(summary: Mapping[str, Any]) -> list[str]:
    """The metrics of `summary` whose closed form lies outside their 95% interval.

    Metrics without a theory value or without an interval are not checked.
    """
    out = []
    for m in METRICS:
        entry = summary[m]
        t, (lo, hi) = entry.get("theory"), entry["ci95"]
        if t is None or lo is None or hi is None:
            continue
        if not lo <= t <= hi:
            out.append(m)
    return out


def theory_in_ci(summary: Mapping[str, Any]) -> float:
    """1.0 if every closed form of `summary` lies in its interval, 0.0 if one does not, NaN
    if none can be checked (the sweep summary's ``theory_in_ci`` column)."""
    checked = [
        m
        for m in METRICS
        if summary[m].get("theory") is not None and None not in summary[m]["ci95"]
    ]
    if not checked:
        return math.nan
    return 0.0 if theory_outside(summary) else 1.0


#: The sweep-summary columns of :func:`summary_row`, in order.
SUMMARY_COLUMNS: tuple[str, ...] = (
    *(f"{m}{suffix}" for m in METRICS for suffix in ("", "_lo", "_hi", "_theory")),
    "theory_in_ci",
)


def summary_row(summary: Mapping[str, Any]) -> dict[str, float]:
    """Flatten a summary into the sweep-summary columns ``M``, ``M_lo``, ``M_hi``,
    ``M_theory`` for every metric of :data:`METRICS` (NaN where undefined), and
    ``theory_in_ci`` (:func:`theory_in_ci`).
    """

    def f(x: Any) -> float:
        return math.nan if x is None else float(x)

    row: dict[str, float] = {}
    for m in METRICS:
        entry = summary[m]
        row[m] = f(entry["rate"] if m in RATE_METRICS else entry["mean"])
        row[f"{m}_lo"], row[f"{m}_hi"] = f(entry["ci95"][0]), f(entry["ci95"][1])
        row[f"{m}_theory"] = f(entry.get("theory"))
    row["theory_in_ci"] = theory_in_ci(summary)
    return row


__all__ = [
    "LOSS_COLUMNS",
    "MEAN_METRICS",
    "METRICS",
    "RATE_COLUMNS",
    "RATE_METRICS",
    "SUMMARY_COLUMNS",
    "THEORY_TIES",
    "Z95",
    "RateSums",
    "decision_errors",
    "energy_theory_conditions",
    "energy_theory_j",
    "mean_ci",
    "radio_energy_theory_j",
    "rate_interval",
    "rate_sums",
    "rate_sums_columns",
    "summarize",
    "summary_row",
    "theory_conditions",
    "theory_for",
    "theory_in_ci",
    "theory_outside",
    "wilson_interval",
]
