"""The scenario's sections as frozen dataclasses: the key table.

Every field carries its documentation and allowed values in ``metadata`` (see :func:`_f`),
so that the validator and the ``docs/scenarios.md`` reference come from one place
(docs/model.md 3, 7).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from mavsim.limits import MAX_REPLICATIONS, MAX_SEED, MAX_SWARM_SIZE
from mavsim.names import (
    DECISION_RULES,
    FORMATIONS,
    MODELS,
    POWER_MODELS,
    QUORUM_RULES,
    RADIO_ENERGY_PRESETS,
    RADIO_MODELS,
    TIE_POLICIES,
)
from mavsim.terrain.sources import TERRAIN_KINDS


def _f(
    default: Any,
    doc: str,
    *,
    choices: tuple[Any, ...] | None = None,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    factory: Any = None,
    **extra: Any,
) -> Any:
    """A dataclass field with its documentation and constraints in ``metadata``.

    ``extra`` adds metadata: ``per_mav=True`` marks an error probability that may also be
    a list or a distribution (:data:`MAV_ERRORS_ALLOWED`); ``lo``/``hi`` then bound the
    number and each list item.
    """
    meta = {
        "doc": doc,
        "choices": choices,
        "lo": lo,
        "hi": hi,
        "lo_open": lo_open,
        "hi_open": hi_open,
        **extra,
    }
    if factory is not None:
        return field(default_factory=factory, metadata=meta)
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class TerrainSpec:
    """Where the terrain comes from (docs/model.md 3.1)."""

    kind: str = _f("grid", "Terrain source.", choices=TERRAIN_KINDS)
    # the upper bounds keep a typo from building a graph that does not fit in memory
    rows: int = _f(10, "grid: number of rows of nodes.", lo=1, hi=1000)
    cols: int = _f(10, "grid: number of columns of nodes.", lo=1, hi=1000)
    spacing_m: float = _f(
        100.0, "grid: distance between neighbouring nodes (m).", lo=0, lo_open=True
    )
    place: str | None = _f(
        None, "osm: a place name for the geocoder, e.g. 'Carleton University, Ottawa, Canada'."
    )
    bbox: tuple[float, float, float, float] | None = _f(
        None, "osm: bounding box [west, south, east, north] in degrees."
    )
    point: tuple[float, float] | None = _f(
        None, "osm: centre [lat, lon] in degrees (with dist_m)."
    )
    dist_m: float = _f(1000.0, "osm: radius around `point` (m).", lo=0, lo_open=True)
    file: str | None = _f(
        None,
        "osm: a local .osm or .osm.bz2 XML file; graphml: a "
        ".graphml file; legacy: a folder with vertices.txt and "
        "edges.txt. Relative paths are relative to the scenario file.",
    )
    network_type: str = _f(
        "all",
        "osm: osmnx network type.",
        choices=("all", "all_public", "drive", "drive_service", "walk", "bike"),
    )
    consolidate_m: float = _f(
        10.0, "osm: merge intersections closer than this (m); 0 disables.", lo=0
    )


@dataclass(frozen=True)
class LandmarkSpec:
    """Which terrain nodes are landmarks (docs/model.md 3.1)."""

    select: str = _f(
        "all",
        "How landmarks are chosen: every node, every intersection "
        "(degree != 2), a seeded random fraction, explicit ids, OSM tags, or "
        "the flags of a legacy file.",
        choices=("all", "intersections", "random", "ids", "tags", "file"),
    )
    fraction: float = _f(
        0.25, "random: fraction of nodes drawn as landmarks.", lo=0, hi=1, lo_open=True
    )
    ids: tuple[str, ...] = _f(None, "ids: the node ids that are landmarks.", factory=tuple)
    tags: tuple[str, ...] = _f(
        None,
        "tags: OSM `highway` node tag values that make a landmark.",
        factory=lambda: (
            "crossing",
            "traffic_signals",
            "turning_circle",
            "stop",
            "mini_roundabout",
        ),
    )
    per_replication: bool = _f(
        False,
        "random: draw a new landmark set for every "
        "replication (the original tool's behaviour on grids).",
    )


@dataclass(frozen=True)
class MissionSpec:
    """The flight plan (docs/model.md 3.2)."""

    kind: str = _f(
        "path",
        "path: a shortest landmark path with exactly `segments` "
        "segments between seeded endpoints; explicit: the listed landmarks; "
        "tour: `segments` landmarks (or all) in seeded random order.",
        choices=("path", "explicit", "tour"),
    )
    segments: int | None = _f(
        5, "path: number of segments k; tour: number of landmarks to visit (null: all).", lo=1
    )
    landmarks: tuple[str, ...] = _f(
        None, "explicit: the landmark ids of the plan, in order.", factory=tuple
    )
    per_replication: bool = _f(
        True, "Draw a new plan for every replication (else one plan from the root seed for all)."
    )
    flight: str = _f(
        "straight",
        "straight: fly straight lines between landmarks; "
        "streets: follow the street graph, as the original did.",
        choices=("straight", "streets"),
    )


@dataclass(frozen=True)
class SwarmSpec:
    """The swarm."""

    size: int = _f(5, "Number of MAVs m.", lo=1, hi=MAX_SWARM_SIZE)
    speed_mps: float = _f(5.0, "Cruise speed (m/s).", lo=0, lo_open=True)
    formation_spacing_m: float = _f(
        2.0, "Distance between neighbouring MAVs flying in formation (m).", lo=0
    )
    formation: str = _f(
        "hex",
        "Shape in which a group hovers and flies, centred on its landmark: hex (rings of "
        "a triangular lattice), grid (square rows) or line (one row, the former layout).",
        choices=FORMATIONS,
    )
    battery_j: float | None = _f(
        None,
        "Battery capacity per MAV (J); a MAV that has spent it is lost. null: unlimited.",
        lo=0,
        lo_open=True,
    )
    byzantine: int = _f(
        0,
        "f: MAVs (chosen per replication) that fly with the swarm but broadcast a wrong "
        "value (paper model, byzantine.strategy); honest MAVs do not know who they are.",
        lo=0,
        hi=MAX_SWARM_SIZE,
    )


#: The distributions of per-MAV error probabilities (``{dist: beta, ...}``).
ERROR_DISTS: tuple[str, ...] = ("beta",)

#: What an error probability (``errors.recognition``, ``errors.advice``) may be.
MAV_ERRORS_ALLOWED = (
    "a number in [0, 1]; a list of swarm.size numbers in [0, 1] (MAV i errs with the "
    "i-th); or {dist: beta, mean: M, sd: S} with 0 < sd and sd^2 < M (1 - M)"
)


class PerMavErrors(tuple[float, ...]):
    """One error probability per MAV, MAV ``i`` the ``i``-th (a list in the scenario).

    ``float()`` of it is the MAVs' mean error probability, the value summaries list as
    p or q (docs/model.md 3.3).
    """

    __slots__ = ()

    def __float__(self) -> float:
        return math.fsum(self) / len(self)


@dataclass(frozen=True)
class ErrorDist:
    """A distribution of per-MAV error probabilities, drawn per MAV per replication.

    ``float()`` of it is its mean, the value summaries list as p or q.
    """

    dist: str = _f(
        "beta",
        "beta: Beta(a, b) with mean a/(a+b) = mean and standard deviation sd.",
        choices=ERROR_DISTS,
    )
    mean: float = _f(0.1, "Mean error probability of one MAV.", lo=0, hi=1)
    sd: float = _f(0.05, "Standard deviation of one MAV's error probability.", lo=0, lo_open=True)

    def __float__(self) -> float:
        return float(self.mean)

    def beta_ab(self) -> tuple[float, float]:
        """The Beta parameters ``(a, b)`` of this mean and sd (sd^2 < mean (1 - mean))."""
        t = self.mean * (1.0 - self.mean) / (self.sd * self.sd) - 1.0
        return self.mean * t, (1.0 - self.mean) * t


#: An error probability: one for all MAVs, one per MAV, or a distribution.
MavErrors = float | PerMavErrors | ErrorDist


@dataclass(frozen=True)
class ErrorsSpec:
    """Recognition and advice errors (docs/model.md 3.3)."""

    recognition: MavErrors = _f(  # noqa: RUF009 (numbers, tuples and frozen records)
        0.1,
        "p: probability that one MAV misrecognises a landmark; a list gives MAV i its own "
        "p_i, a distribution draws each MAV's p_i per replication (paper model).",
        lo=0,
        hi=1,
        per_mav=True,
    )
    advice: MavErrors = _f(  # noqa: RUF009
        0.1,
        "q: probability that one MAV misreads the advice; a list or a distribution as for "
        "errors.recognition.",
        lo=0,
        hi=1,
        per_mav=True,
    )
    alternatives: str = _f(
        "binary",
        "binary: a wrong reading is always the same single "
        "wrong option (theory is exact); neighbours: a uniformly random "
        "wrong neighbour.",
        choices=("binary", "neighbours"),
    )
    advice_scope: str = _f(
        "per_mav",
        "per_mav: independent errors; shared: the sign itself is wrong for everyone.",
        choices=("per_mav", "shared"),
    )
    correlation: float = _f(
        0.0,
        "rho: intra-class correlation of the MAVs' errors (paper model). At each decision "
        "the group draws a common error probability from a Beta of mean p (or q) with "
        "rho = 1/(a+b+1) and each MAV errs independently with it; 0: independent errors, "
        "1: all MAVs err together.",
        lo=0,
        hi=1,
    )


@dataclass(frozen=True)
class ByzantineSpec:
    """What the swarm.byzantine MAVs broadcast (docs/model.md 3.3)."""

    strategy: str = _f(
        "collude",
        "collude: every Byzantine MAV sends the same wrong option of the decision point "
        "(the worst case under binary alternatives); random: each sends a uniformly random "
        "wrong option. Under binary alternatives there is one wrong option, so both agree.",
        choices=("collude", "random"),
    )


@dataclass(frozen=True)
class DecisionSpec:
    """How a swarm decides (Algorithms 1 and 2)."""

    rule: str = _f(
        "majority",
        "majority: adopt a value with at least ceil(m/2) votes, "
        "else follow one's own reading; plurality: adopt the most voted value; weighted "
        "(paper model): adopt the value whose voters' log-odds log((1-p_i)/p_i) sum "
        "highest, p_i each voter's own error probability of that decision.",
        choices=DECISION_RULES,
    )
    tie_break: str = _f(
        "optimistic",
        "Exact ties: optimistic counts a tie as the correct "
        "value (the paper's formula); random: a shared fair coin; "
        "lowest_id; own: each MAV keeps its reading; legacy_hash: the "
        "original tool's HashMap order.",
        choices=TIE_POLICIES,
    )
    on_error: str = _f(
        "abort",
        "After a wrong swarm decision: abort (the group is lost), "
        "backtrack (fly back along the confirmed landmarks, recognising each again, and "
        "retry), reroute (replan toward the current stop, then fly the rest in order).",
        choices=("abort", "backtrack", "reroute"),
    )
    quorum: str = _f(
        "planned",
        "Base n of the majority threshold ceil(n/2): planned (the planned swarm size, the "
        "paper), alive (the deciding group's MAVs still alive) or heard (the votes the MAV "
        "actually holds, its own included).",
        choices=QUORUM_RULES,
    )
    max_retries: int = _f(
        3,
        "backtrack: detected mistakes allowed since the group last confirmed a landmark "
        "(per segment) before it gives up.",
        lo=0,
    )
    merge: bool = _f(
        False,
        "Groups that decide the same question at the same landmark within one vote window "
        "merge and vote together.",
    )


@dataclass(frozen=True)
class RadioSpec:
    """The radio between MAVs (docs/model.md 3.5)."""

    model: str = _f(
        "ideal",
        "ideal: everyone hears everyone; disk: range_m; "
        "log_distance: ns-3 log-distance path loss.",
        choices=RADIO_MODELS,
    )
    range_m: float = _f(100.0, "disk: communication range (m).", lo=0, lo_open=True)
    loss: float = _f(
        0.0, "Independent packet loss probability per (sender, receiver, message).", lo=0, hi=1
    )
    latency_s: float = _f(0.0, "Delivery delay of a message (s).", lo=0)
    vote_window_s: float = _f(1.0, "Time a MAV waits for votes before deciding (s).", lo=0)
    tx_power_dbm: float = _f(16.0206, "log_distance: transmit power (dBm; ns-3 default).")
    rx_sensitivity_dbm: float = _f(-101.0, "log_distance: receiver sensitivity (dBm).")
    exponent: float = _f(3.0, "log_distance: path-loss exponent.", lo=0, lo_open=True)
    reference_m: float = _f(1.0, "log_distance: reference distance (m).", lo=0, lo_open=True)
    reference_loss_db: float = _f(46.6777, "log_distance: loss at the reference distance (dB).")
    shadowing_sigma_db: float = _f(0.0, "log_distance: log-normal shadowing sigma (dB).", lo=0)


@dataclass(frozen=True)
class RadioEnergySpec:
    """The energy of the vote messages (docs/model.md 3.6); off (0 J) by default."""

    preset: str | None = _f(
        None,
        "Measured costs per message, from message_bytes: feeney2001 (802.11 broadcast, "
        "Feeney and Nilsson 2001) or cc2420 (802.15.4, CC2420 datasheet); null: send_j "
        "and receive_j as given.",
        choices=RADIO_ENERGY_PRESETS,
    )
    send_j: float = _f(0.0, "Energy to broadcast one message (J); 0 with a preset.", lo=0)
    receive_j: float = _f(
        0.0, "Energy to receive one message (J), per receiving MAV; 0 with a preset.", lo=0
    )
    message_bytes: int = _f(
        32,
        "preset: size of one vote message (bytes; feeney2001 the UDP payload, cc2420 the "
        "MAC frame, at most 127).",
        lo=1,
        hi=2304,
    )


@dataclass(frozen=True)
class EnergySpec:
    """Flight and hover power (docs/model.md 3.6)."""

    model: str = _f(
        "difranco2016",
        "Power model P(s).",
        choices=POWER_MODELS,
    )
    # a frozen dataclass: the shared default cannot be mutated
    radio: RadioEnergySpec = _f(  # noqa: RUF009
        None, "Energy of the radio messages (keys energy.radio.*).", factory=RadioEnergySpec
    )


@dataclass(frozen=True)
class BlackoutSpec:
    """A scheduled radio blackout: no message is delivered in [start_s, end_s)."""

    start_s: float = _f(0.0, "Start of the blackout (s of simulated time).", lo=0)
    end_s: float = _f(0.0, "End of the blackout (s).", lo=0)


@dataclass(frozen=True)
class FaultsSpec:
    """Faults injected into the model."""

    failure_rate_per_s: float = _f(
        0.0, "Per-MAV failure rate (1/s, exponential); a failed MAV drops out.", lo=0
    )
    blackouts: tuple[BlackoutSpec, ...] = _f(None, "Scheduled radio blackouts.", factory=tuple)


@dataclass(frozen=True)
class RunSpec:
    """How many replications, from which seed, on which engine."""

    replications: int = _f(100, "Number of replications.", lo=1, hi=MAX_REPLICATIONS)
    seed: int = _f(
        12345,
        "Root seed; with the replication index it determines everything.",
        lo=0,
        hi=MAX_SEED,
    )
    engine: str = _f(
        "auto",
        "des: the SimPy model; fast: the vectorised engine; auto: fast where it applies.",
        choices=("auto", "des", "fast"),
    )
    plan_seed: int | None = _f(
        None,
        "Root seed of the flight-plan streams (mission, landmarks); null: run.seed. A sweep "
        "sets it to its root seed in every cell, so replication i of every cell flies the "
        "same plan (common random plans, docs/metrics.md); -1 turns that off.",
        lo=-1,
    )


@dataclass(frozen=True)
class Scenario:
    """A complete, validated scenario."""

    name: str = _f("scenario", "Short name, used for output folders.")
    description: str = _f("", "What the scenario studies.")
    model: str = _f(
        "paper",
        "paper: the published model (docs/model.md 3.3); mavsim-java: "
        "the original program's semantics (3.4), which also changes the "
        "defaults of other sections.",
        choices=MODELS,
    )
    terrain: TerrainSpec = _f(None, "Terrain.", factory=TerrainSpec)  # noqa: RUF009
    landmarks: LandmarkSpec = _f(None, "Landmarks.", factory=LandmarkSpec)  # noqa: RUF009
    mission: MissionSpec = _f(None, "Mission.", factory=MissionSpec)  # noqa: RUF009
    swarm: SwarmSpec = _f(None, "Swarm.", factory=SwarmSpec)  # noqa: RUF009
    errors: ErrorsSpec = _f(None, "Errors.", factory=ErrorsSpec)  # noqa: RUF009
    byzantine: ByzantineSpec = _f(None, "Byzantine MAVs.", factory=ByzantineSpec)  # noqa: RUF009
    decision: DecisionSpec = _f(None, "Decision rule.", factory=DecisionSpec)  # noqa: RUF009
    radio: RadioSpec = _f(None, "Radio.", factory=RadioSpec)  # noqa: RUF009
    energy: EnergySpec = _f(None, "Energy.", factory=EnergySpec)  # noqa: RUF009
    faults: FaultsSpec = _f(None, "Faults.", factory=FaultsSpec)  # noqa: RUF009
    run: RunSpec = _f(None, "Run.", factory=RunSpec)  # noqa: RUF009
    sweep: dict[str, tuple[Any, ...]] = _f(  # noqa: RUF009
        None, "Sweep grid: dotted key -> list of values.", factory=dict
    )
    source: str | None = field(default=None, compare=False, metadata={"doc": "internal"})
    locations: dict[str, tuple[str, int | None, int | None]] = field(
        default_factory=dict, compare=False, repr=False, metadata={"doc": "internal"}
    )
