"""The scenario specification: typed, documented, validated configuration.

A scenario file is YAML whose sections mirror the dataclasses below (docs/model.md 3, 7).
Every field carries its documentation and allowed values in ``metadata`` so that the
validator and the ``docs/scenarios.md`` reference come from one place.

Loading and validation (``load_scenario``, dotted overrides) live further down this module.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import hashlib
import json
import math
import operator
import os
import stat
import sys
import types
import typing
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import MISSING, asdict, dataclass, field, fields, is_dataclass
from pathlib import Path
from typing import Any

from mavsim._yaml import Located, parse
from mavsim._yaml import Path as TreePath
from mavsim.errors import InputError, Problem, ScenarioError
from mavsim.limits import (
    MAX_GRID_CELLS,
    MAX_REPLICATIONS,
    MAX_SEED,
    MAX_SWARM_SIZE,
    MAX_VALUES,
    check_memory,
)
from mavsim.names import DECISION_RULES, MODELS, POWER_MODELS, RADIO_MODELS, TIE_POLICIES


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
) -> Any:
    """A dataclass field with its documentation and constraints in ``metadata``."""
    meta = {
        "doc": doc,
        "choices": choices,
        "lo": lo,
        "hi": hi,
        "lo_open": lo_open,
        "hi_open": hi_open,
    }
    if factory is not None:
        return field(default_factory=factory, metadata=meta)
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class TerrainSpec:
    """Where the terrain comes from (docs/model.md 3.1)."""

    kind: str = _f("grid", "Terrain source.", choices=("grid", "osm", "graphml", "legacy"))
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
    battery_j: float | None = _f(
        None,
        "Battery capacity per MAV (J); a MAV that has spent it is lost. null: unlimited.",
        lo=0,
        lo_open=True,
    )


@dataclass(frozen=True)
class ErrorsSpec:
    """Recognition and advice errors (docs/model.md 3.3)."""

    recognition: float = _f(
        0.1, "p: probability that one MAV misrecognises a landmark.", lo=0, hi=1
    )
    advice: float = _f(0.1, "q: probability that one MAV misreads the advice.", lo=0, hi=1)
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


@dataclass(frozen=True)
class DecisionSpec:
    """How a swarm decides (Algorithms 1 and 2)."""

    rule: str = _f(
        "majority",
        "majority: adopt a value with at least ceil(m/2) votes, "
        "else follow one's own reading; plurality: adopt the most voted value.",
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
        "backtrack (return to the last confirmed landmark and retry), "
        "reroute (replan toward the target).",
        choices=("abort", "backtrack", "reroute"),
    )
    quorum: str = _f(
        "planned",
        "Majority threshold relative to the planned swarm size or to the MAVs still alive.",
        choices=("planned", "alive"),
    )
    max_retries: int = _f(3, "backtrack: retries per segment before the group gives up.", lo=0)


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
class EnergySpec:
    """Flight and hover power (docs/model.md 3.6)."""

    model: str = _f(
        "difranco2016",
        "Power model P(s).",
        choices=POWER_MODELS,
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


#: Defaults that the ``mavsim-java`` preset changes (dotted key -> value). Keys the file
#: sets explicitly win over these.
JAVA_PRESET: dict[str, Any] = {
    "mission.kind": "tour",
    "mission.segments": None,
    "mission.flight": "streets",
    "swarm.speed_mps": 5.0,
    "errors.alternatives": "neighbours",
    "errors.advice_scope": "per_mav",
    "decision.rule": "plurality",
    "decision.tie_break": "random",
    "decision.on_error": "reroute",
    "radio.model": "ideal",
    "energy.model": "legacy_quadratic",
}

#: Defaults that the ``mavsim-java`` preset changes on some terrain kinds only: the
#: original drew 25% of grid nodes as landmarks per run and used the flags of its files.
JAVA_PRESET_BY_TERRAIN: dict[str, dict[str, Any]] = {
    "grid": {
        "landmarks.select": "random",
        "landmarks.fraction": 0.25,
        "landmarks.per_replication": True,
    },
    "legacy": {"landmarks.select": "file"},
}

#: The sections of a scenario (fields of :class:`Scenario` that are dataclasses).
SECTIONS: tuple[str, ...] = (
    "terrain",
    "landmarks",
    "mission",
    "swarm",
    "errors",
    "decision",
    "radio",
    "energy",
    "faults",
    "run",
)

#: Top-level keys that are plain values.
_TOP_LEAVES: tuple[str, ...] = ("name", "description", "model")

#: Terrain keys that say where the terrain comes from; ``--terrain`` replaces them.
_TERRAIN_SOURCE_KEYS: tuple[str, ...] = (
    "kind",
    "rows",
    "cols",
    "spacing_m",
    "place",
    "bbox",
    "point",
    "dist_m",
    "file",
)

#: Largest scenario file read (bytes); anything bigger is not a scenario.
MAX_FILE_BYTES = 2_000_000


# --------------------------------------------------------------------------- the schema


@dataclass(frozen=True)
class KeyInfo:
    """One settable key of the schema.

    Attributes
    ----------
    key : str
        Dotted key, e.g. ``"swarm.size"``.
    type : Any
        The resolved type annotation.
    default : Any
        The default value (without the preset).
    meta : dict
        The field metadata: ``doc``, ``choices``, ``lo``, ``hi``, ``lo_open``, ``hi_open``.
    """

    key: str
    type: Any
    default: Any
    meta: dict[str, Any]


def _field_default(f: Any) -> Any:
    if f.default_factory is not MISSING:
        return f.default_factory()
    return f.default


@functools.lru_cache(maxsize=1)
def schema() -> dict[str, KeyInfo]:
    """Every settable dotted key of a scenario, in documentation order."""
    keys: dict[str, KeyInfo] = {}
    top_hints = typing.get_type_hints(Scenario)
    top_fields = {f.name: f for f in fields(Scenario)}
    for name in _TOP_LEAVES:
        f = top_fields[name]
        keys[name] = KeyInfo(name, top_hints[name], _field_default(f), dict(f.metadata))
    for section in SECTIONS:
        cls = top_hints[section]
        hints = typing.get_type_hints(cls)
        for f in fields(cls):
            dotted = f"{section}.{f.name}"
            keys[dotted] = KeyInfo(dotted, hints[f.name], _field_default(f), dict(f.metadata))
    return keys


def _section_fields(section: str) -> tuple[str, ...]:
    return tuple(k.split(".", 1)[1] for k in schema() if k.startswith(section + "."))


# ------------------------------------------------------------------ value descriptions


def _show(value: Any) -> str:
    """A short rendering of a bad value for a message."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        if value.bit_length() > 160:
            return f"an integer with about {int(value.bit_length() * 0.30103)} digits"
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return repr(value if len(value) <= 40 else value[:37] + "...")
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return f"a {type(value).__name__}"


def _fmt_num(x: float) -> str:
    if isinstance(x, int) and x == 2**63 - 1:
        return "2**63 - 1"  # the seed bound reads better so than as 19 digits
    if float(x).is_integer() and abs(x) < 1e16:
        return str(int(x))
    return f"{x:g}"


def _range_text(meta: dict[str, Any]) -> str | None:
    """``"in [0, 1]"``, ``"> 0"``... from the field metadata (None if unbounded)."""
    lo, hi = meta.get("lo"), meta.get("hi")
    if lo is not None and hi is not None:
        left = "(" if meta.get("lo_open") else "["
        right = ")" if meta.get("hi_open") else "]"
        return f"in {left}{_fmt_num(lo)}, {_fmt_num(hi)}{right}"
    if lo is not None:
        return f"{'>' if meta.get('lo_open') else '>='} {_fmt_num(lo)}"
    if hi is not None:
        return f"{'<' if meta.get('hi_open') else '<='} {_fmt_num(hi)}"
    return None


def _strip_optional(tp: Any) -> tuple[Any, bool]:
    """``(inner type, whether None is allowed)`` of an annotation."""
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        optional = len(args) < len(typing.get_args(tp))
        if len(args) == 1:
            return args[0], optional
        return functools.reduce(operator.or_, args), optional  # pragma: no cover
    return tp, False


def _type_text(tp: Any) -> str:
    """What a value of this annotation looks like, for 'allowed: ...'."""
    inner, optional = _strip_optional(tp)
    text: str
    if inner is bool:
        text = "true or false"
    elif inner is int:
        text = "an integer"
    elif inner is float:
        text = "a number"
    elif inner is str:
        text = "a string"
    elif typing.get_origin(inner) is tuple:
        args = typing.get_args(inner)
        if len(args) == 2 and args[1] is Ellipsis:
            item = args[0]
            text = "a list of mappings" if is_dataclass(item) else f"a list of {_plural(item)}"
        else:
            text = f"a list of {len(args)} {_plural(args[0])}"
    elif is_dataclass(inner):
        text = "a mapping"
    else:
        text = "any value"
    return text + (" or null" if optional else "")


def _plural(tp: Any) -> str:
    return {int: "integers", float: "numbers", str: "strings", bool: "booleans"}.get(tp, "values")


def _allowed_text(info_type: Any, meta: dict[str, Any]) -> str:
    inner, optional = _strip_optional(info_type)
    parts = [_type_text(inner)]
    if optional:
        parts.append("or null")
    choices = meta.get("choices")
    if choices:
        return (
            "allowed: "
            + ", ".join(str(c) for c in choices)
            + (" or null" if _strip_optional(info_type)[1] else "")
        )
    rng = _range_text(meta)
    if rng:
        parts.insert(1, rng)
    return "allowed: " + " ".join(parts)


# ------------------------------------------------------------------ problem collection


class _Ctx:
    """Where problems go, and how tree paths map to file positions."""

    def __init__(self, file: str, located: Located | None = None) -> None:
        self.file = file
        self.located = located
        self.problems: list[Problem] = []

    def pos(self, path: TreePath, *, on_key: bool = False) -> tuple[int | None, int | None]:
        if self.located is None:
            return (None, None)
        table = self.located.key_pos if on_key else self.located.value_pos
        p = table.get(path)
        if p is None and not on_key:
            p = self.located.key_pos.get(path)
        while p is None and path:
            # fall back to the nearest enclosing key that has a position
            path = path[:-1]
            p = self.located.key_pos.get(path) or self.located.value_pos.get(path)
        return p if p is not None else (None, None)

    def add(self, path: TreePath, key: str, message: str, *, on_key: bool = False) -> None:
        if not on_key and self.located is not None and self._reported(path):
            return  # the YAML reader already said what is wrong with this value
        line, col = self.pos(path, on_key=on_key)
        self.problems.append(Problem(self.file, line, col, key, message))

    def _reported(self, path: TreePath) -> bool:
        assert self.located is not None
        return any(path[: len(p)] == p for _, p, _ in self.located.problems if p)

    def location(self, path: TreePath) -> tuple[str, int | None, int | None]:
        line, col = self.pos(path)
        return (self.file, line, col)


_MISSING = object()


def _check_value(
    tp: Any, meta: dict[str, Any], value: Any, ctx: _Ctx, path: TreePath, key: str
) -> Any:
    """Check and convert one value; return ``_MISSING`` (and record why) if it is bad."""
    inner, optional = _strip_optional(tp)
    if value is None:
        if optional:
            return None
        ctx.add(path, key, f"null is not allowed; {_allowed_text(tp, meta)}")
        return _MISSING

    def bad_type() -> Any:
        ctx.add(path, key, f"wrong type: got {_show(value)}; {_allowed_text(tp, meta)}")
        return _MISSING

    out: Any
    if inner is bool:
        if not isinstance(value, bool):
            return bad_type()
        out = value
    elif inner is int:
        if isinstance(value, bool) or not isinstance(value, int):
            return bad_type()
        out = value
    elif inner is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            return bad_type()
        try:
            out = float(value)
        except OverflowError:
            ctx.add(path, key, f"{_show(value)} is too large; {_allowed_text(tp, meta)}")
            return _MISSING
        if not math.isfinite(out):
            ctx.add(path, key, f"{_show(value)} is not a finite number; {_allowed_text(tp, meta)}")
            return _MISSING
    elif inner is str:
        if not isinstance(value, str):
            return bad_type()
        out = value
    elif typing.get_origin(inner) is tuple:
        return _check_tuple(tp, inner, meta, value, ctx, path, key)
    elif is_dataclass(inner):
        if not isinstance(value, dict):
            return bad_type()
        return _check_record(inner, value, ctx, path, key)
    else:
        return value
    return _check_constraints(tp, meta, out, ctx, path, key, shown=value)


def _check_constraints(
    tp: Any,
    meta: dict[str, Any],
    value: Any,
    ctx: _Ctx,
    path: TreePath,
    key: str,
    shown: Any = None,
) -> Any:
    choices = meta.get("choices")
    if choices and value not in choices:
        close = difflib.get_close_matches(str(value), [str(c) for c in choices], n=1)
        hint = f" (did you mean {close[0]}?)" if close else ""
        ctx.add(
            path, key, f"{_show(value)} is not a valid choice{hint}; {_allowed_text(tp, meta)}"
        )
        return _MISSING
    if isinstance(value, int | float) and not isinstance(value, bool):
        lo, hi = meta.get("lo"), meta.get("hi")
        bad = (lo is not None and (value <= lo if meta.get("lo_open") else value < lo)) or (
            hi is not None and (value >= hi if meta.get("hi_open") else value > hi)
        )
        if bad:
            ctx.add(
                path,
                key,
                f"{_show(value if shown is None else shown)} is out of range; "
                f"{_allowed_text(tp, meta)}",
            )
            return _MISSING
    return value


def _check_tuple(
    tp: Any, inner: Any, meta: dict[str, Any], value: Any, ctx: _Ctx, path: TreePath, key: str
) -> Any:
    if not isinstance(value, list):
        ctx.add(path, key, f"wrong type: got {_show(value)}; {_allowed_text(tp, meta)}")
        return _MISSING
    args = typing.get_args(inner)
    if len(args) == 2 and args[1] is Ellipsis:
        item_types = [args[0]] * len(value)
    else:
        if len(value) != len(args):
            ctx.add(
                path,
                key,
                f"wrong length: got a list of {len(value)} values; {_allowed_text(tp, meta)}",
            )
            return _MISSING
        item_types = list(args)
    items = []
    ok = True
    for i, (item_tp, item) in enumerate(zip(item_types, value, strict=True)):
        if item_tp is str and isinstance(item, int) and not isinstance(item, bool):
            # node ids such as 12 are names: YAML reads them as integers
            item = str(item)
        item_meta = {"doc": meta.get("doc")} if not is_dataclass(item_tp) else {}
        got = _check_value(item_tp, item_meta, item, ctx, (*path, i), f"{key}[{i}]")
        ok = ok and got is not _MISSING
        items.append(got)
    return tuple(items) if ok else _MISSING


def _unknown_key(
    ctx: _Ctx, path: TreePath, prefix: str, name: str, allowed: Sequence[str]
) -> None:
    """Report an unknown key with the closest known key as a suggestion."""
    dotted = f"{prefix}{name}"
    suggestion = _suggest(name, prefix, allowed)
    if suggestion:
        msg = f"unknown key {name!r}; did you mean {suggestion}?"
    else:
        msg = f"unknown key {name!r}; allowed: {', '.join(allowed)}"
    ctx.add(path, dotted, msg, on_key=True)


def _suggest(name: str, prefix: str, allowed: Sequence[str]) -> str | None:
    """The closest key, in this section first, then anywhere in the schema."""
    local = difflib.get_close_matches(name, list(allowed), n=1, cutoff=0.7)
    if local:
        return f"{prefix}{local[0]}"
    everywhere = [*schema(), *SECTIONS]
    leaves: dict[str, list[str]] = {}
    for k in everywhere:
        leaves.setdefault(k.rsplit(".", 1)[-1], []).append(k)
    close = difflib.get_close_matches(name, list(leaves), n=1, cutoff=0.75)
    if close:
        return " or ".join(leaves[close[0]][:3])
    full = difflib.get_close_matches(f"{prefix}{name}", everywhere, n=1, cutoff=0.75)
    if full:
        return full[0]
    local = difflib.get_close_matches(name, list(allowed), n=1, cutoff=0.6)
    return f"{prefix}{local[0]}" if local else None


def _check_record(cls: Any, value: dict[str, Any], ctx: _Ctx, path: TreePath, key: str) -> Any:
    """A list item that is itself a record (e.g. one blackout)."""
    hints = typing.get_type_hints(cls)
    flds = {f.name: f for f in fields(cls)}
    kwargs: dict[str, Any] = {}
    ok = True
    for name, item in value.items():
        sub = (*path, name)
        if name not in flds:
            _unknown_key(ctx, sub, f"{key}.", name, list(flds))
            ok = False
            continue
        got = _check_value(hints[name], dict(flds[name].metadata), item, ctx, sub, f"{key}.{name}")
        if got is _MISSING:
            ok = False
        else:
            kwargs[name] = got
    if not ok:
        return _MISSING
    record = cls(**kwargs)
    if isinstance(record, BlackoutSpec) and record.end_s < record.start_s:
        ctx.add(
            (*path, "end_s") if "end_s" in value else path,
            f"{key}.end_s",
            f"end_s {record.end_s:g} is before start_s {record.start_s:g}; "
            "allowed: end_s >= start_s",
        )
        return _MISSING
    return record


# ------------------------------------------------------------------ the document walk


def _collect(
    data: Any,
    ctx: _Ctx,
    explicit: dict[str, Any],
    where: dict[str, tuple[str, int | None, int | None]],
) -> None:
    """Check a whole document; put each good explicit value in ``explicit``."""
    if not isinstance(data, dict):
        what = "a list" if isinstance(data, list) else _show(data)
        ctx.add(
            (),
            "",
            f"the top level must be a mapping of sections, got {what}; "
            f"allowed keys: {', '.join((*_TOP_LEAVES, *SECTIONS, 'sweep'))}",
        )
        return
    keys = schema()
    top_allowed = (*_TOP_LEAVES, *SECTIONS, "sweep")
    for name, value in data.items():
        path: TreePath = (name,)
        if name in _TOP_LEAVES:
            _put(keys[name], value, ctx, path, explicit, where)
        elif name in SECTIONS:
            if value is None:
                continue  # an empty section: all defaults
            if not isinstance(value, dict):
                ctx.add(
                    path,
                    name,
                    f"expected a mapping of {name} keys, got "
                    f"{_show(value)}; allowed keys: {', '.join(_section_fields(name))}",
                )
                continue
            allowed = _section_fields(name)
            for sub, item in value.items():
                if sub not in allowed:
                    _unknown_key(ctx, (name, sub), f"{name}.", sub, allowed)
                    continue
                _put(keys[f"{name}.{sub}"], item, ctx, (name, sub), explicit, where)
        elif name == "sweep":
            _collect_sweep(value, ctx, explicit, where)
        elif name in keys:
            # a dotted key at the top level (`swarm.size: 7`), as on the command line
            _put(keys[name], value, ctx, path, explicit, where)
        else:
            _unknown_key(ctx, path, "", name, top_allowed)


def _put(
    info: KeyInfo,
    value: Any,
    ctx: _Ctx,
    path: TreePath,
    explicit: dict[str, Any],
    where: dict[str, tuple[str, int | None, int | None]],
) -> None:
    got = _check_value(info.type, info.meta, value, ctx, path, info.key)
    where[info.key] = ctx.location(path)
    if got is not _MISSING:
        explicit[info.key] = got


def _collect_sweep(
    value: Any,
    ctx: _Ctx,
    explicit: dict[str, Any],
    where: dict[str, tuple[str, int | None, int | None]],
) -> None:
    if value is None:
        return
    if not isinstance(value, dict):
        ctx.add(
            ("sweep",),
            "sweep",
            f"expected a mapping of dotted keys to lists of "
            f"values, got {_show(value)}; e.g. swarm.size: [1, 3, 5]",
        )
        return
    grid: dict[str, tuple[Any, ...]] = dict(explicit.get("sweep", {}))
    for key, values, path in _flatten_sweep(value, ("sweep",), ""):
        checked = _check_sweep_entry(key, values, ctx, path)
        if checked is not None:
            grid[key] = checked
    where["sweep"] = ctx.location(("sweep",))
    explicit["sweep"] = grid
    _check_sweep_cells(grid, ctx, ("sweep",), "sweep")


def _check_sweep_cells(
    grid: Mapping[str, Sequence[Any]], ctx: _Ctx, path: TreePath, key: str
) -> None:
    """A sweep of more than ``MAX_GRID_CELLS`` cells is a problem of the file."""
    cells = math.prod(len(v) for v in grid.values())
    if cells > MAX_GRID_CELLS:
        shape = " x ".join(f"{len(v)} {k}" for k, v in grid.items())
        ctx.add(
            path,
            key,
            f"the grid ({shape}) has {cells:,} cells; at most {MAX_GRID_CELLS:,}; sweep "
            "fewer values per key",
        )


def _flatten_sweep(
    value: dict[str, Any], path: TreePath, prefix: str
) -> Iterator[tuple[str, Any, TreePath]]:
    """``{swarm: {size: [..]}}`` and ``{swarm.size: [..]}`` both name ``swarm.size``."""
    for k, v in value.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and key not in schema() and prefix.count(".") < 3:
            yield from _flatten_sweep(v, (*path, k), key + ".")
        else:
            yield key, v, (*path, k)


def _check_sweep_entry(key: str, values: Any, ctx: _Ctx, path: TreePath) -> tuple[Any, ...] | None:
    keys = schema()
    dotted = f"sweep.{key}"
    if key not in keys:
        suggestion = difflib.get_close_matches(key, list(keys), n=1, cutoff=0.6)
        if suggestion is None or not suggestion:
            leaf = key.rsplit(".", 1)[-1]
            suggestion = [k for k in keys if k.endswith("." + leaf) or k == leaf][:1]
        hint = (
            f"; did you mean {suggestion[0]}?"
            if suggestion
            else ("; allowed: a dotted key such as swarm.size")
        )
        ctx.add(path, dotted, f"{key!r} is not a scenario key{hint}", on_key=True)
        return None
    if isinstance(values, str) and values.strip():
        # The same list-and-range syntax as --grid: "1-21:2", "0.1,0.2,0.3".
        from mavsim.batch import parse_grid_item

        try:
            values = list(parse_grid_item(f"{key}={values}")[1])
        except InputError as exc:
            # parse_grid_item speaks of --grid; here the culprit is the file's key
            text = str(exc)
            for prefix in (f"--grid {key}: ", f"--grid {key} ", f"grid {key}: "):
                text = text.removeprefix(prefix)
            ctx.add(path, dotted, f"{text}; e.g. [1, 3, 5] or '1-21:2'")
            return None
    if not isinstance(values, list) or not values:
        ctx.add(
            path,
            dotted,
            f"expected a non-empty list of values or a range, got {_show(values)}; "
            "e.g. [1, 3, 5] or '1-21:2'",
        )
        return None
    if len(values) > MAX_VALUES:
        ctx.add(
            path,
            dotted,
            f"{len(values):,} values; at most {MAX_VALUES:,} per key; list fewer values",
        )
        return None
    info = keys[key]
    out = []
    ok = True
    for i, item in enumerate(values):
        got = _check_value(info.type, info.meta, item, ctx, (*path, i), f"{dotted}[{i}]")
        ok = ok and got is not _MISSING
        out.append(got)
    return tuple(out) if ok else None


# ------------------------------------------------------------------ overrides


def _apply_overrides(
    overrides: Sequence[str],
    explicit: dict[str, Any],
    where: dict[str, tuple[str, int | None, int | None]],
    problems: list[Problem],
) -> None:
    """Parse ``KEY=VALUE`` strings into ``explicit`` (they win over the file)."""
    keys = schema()
    ctx = _Ctx("--set")
    for text in overrides:
        key, sep, raw = str(text).partition("=")
        key = key.strip()
        if not sep or not key:
            ctx.add((), key, f"expected KEY=VALUE, got {text!r}; e.g. --set swarm.size=7")
            continue
        located = parse(raw)
        if located.problems:
            for _, _, msg in located.problems:
                ctx.add((), key, f"cannot read the value {raw!r}: {msg}")
            continue
        value = located.data
        if key.startswith("sweep."):
            checked = _check_sweep_entry(key[len("sweep.") :], value, ctx, ())
            if checked is not None:
                grid = dict(explicit.get("sweep", {}))
                grid[key[len("sweep.") :]] = checked
                explicit["sweep"] = grid
                _check_sweep_cells(grid, ctx, (), key)
            continue
        if key in SECTIONS or key == "sweep":
            # `--set 'swarm={size: 3}'`: the key is a whole section
            ctx.add(
                (),
                key,
                f"{key} is a section: --set takes one dotted key, not a mapping of keys; "
                f"e.g. --set {key}.{_section_fields(key)[0] if key in SECTIONS else 'swarm.size'}"
                "=VALUE",
            )
            continue
        if key not in keys:
            section, _, leaf = key.rpartition(".")
            allowed = (
                _section_fields(section) if section in SECTIONS else (*_TOP_LEAVES, *SECTIONS)
            )
            prefix = f"{section}." if section in SECTIONS else ""
            name = leaf if section in SECTIONS else key
            _unknown_key(ctx, (), prefix, name, allowed)
            continue
        _put(keys[key], value, ctx, (), explicit, where)
    problems.extend(ctx.problems)


# ------------------------------------------------------------------ terrain paths


def _stat_kind(p: Path) -> str:
    """``"dir"``, ``"file"``, ``"other"``, ``"missing"`` or why the path cannot be read."""
    try:
        mode = os.stat(p).st_mode
    except FileNotFoundError:
        return "missing"
    except (OSError, ValueError) as exc:
        return getattr(exc, "strerror", None) or str(exc)
    if stat.S_ISDIR(mode):
        return "dir"
    return "file" if stat.S_ISREG(mode) else "other"


def infer_terrain_spec(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The terrain section for ``--terrain PATH``, inferring the kind from the path.

    Parameters
    ----------
    path : str or path-like
        ``.osm``, ``.osm.bz2`` or ``.xml``: an OSM XML file; ``.graphml``: a GraphML
        file; a folder with ``vertices.txt`` and ``edges.txt``: a legacy terrain.

    Returns
    -------
    dict
        ``{"kind": ..., "file": <absolute path>}``.

    Raises
    ------
    InputError
        If the path does not exist or its kind cannot be inferred.
    """
    try:
        p = Path(path).expanduser()
        what = _stat_kind(p)
        absolute = str(p.resolve()) if what in ("dir", "file") else ""
    except (OSError, ValueError, RuntimeError) as exc:
        what = str(exc)
    if what == "missing":
        raise InputError(f"--terrain {path}: no such file or folder")
    if what == "other":
        raise InputError(
            f"--terrain {path}: not a regular file (a device, FIFO or socket); give a terrain "
            "file or folder"
        )
    if what not in ("dir", "file"):
        raise InputError(f"--terrain {path}: cannot read it ({what})")
    if what == "dir":
        odd = [n for n in ("vertices.txt", "edges.txt") if _stat_kind(p / n) == "other"]
        if odd:
            raise InputError(
                f"--terrain {path}: {', '.join(odd)} is not a regular file (a device, FIFO "
                "or socket)"
            )
        missing = [n for n in ("vertices.txt", "edges.txt") if _stat_kind(p / n) != "file"]
        if missing:
            raise InputError(
                f"--terrain {path}: a folder must hold the legacy files "
                f"vertices.txt and edges.txt; missing: {', '.join(missing)}"
            )
        return {"kind": "legacy", "file": absolute}
    name = p.name.lower()
    if name.endswith((".osm", ".osm.bz2", ".xml")):
        return {"kind": "osm", "file": absolute}
    if name.endswith(".graphml"):
        return {"kind": "graphml", "file": absolute}
    raise InputError(
        f"--terrain {path}: cannot tell the terrain kind from the name; "
        "allowed: a .osm, .osm.bz2 or .xml file (OpenStreetMap XML), a "
        ".graphml file, or a folder with vertices.txt and edges.txt"
    )


def _resolve_terrain_file(
    explicit: dict[str, Any],
    base_dir: Path,
    where: dict[str, tuple[str, int | None, int | None]],
    problems: list[Problem],
) -> None:
    """Make ``terrain.file`` absolute (relative to ``base_dir``), or report why not."""
    file = explicit.get("terrain.file")
    if not isinstance(file, str):
        return
    reason = None
    if not file.strip():
        reason = "an empty path"
    elif "\0" in file:
        reason = "a path with a NUL character"
    else:
        try:
            p = Path(file).expanduser()
            if not p.is_absolute():
                p = base_dir / p
            explicit["terrain.file"] = str(p.resolve())
        except (OSError, ValueError, RuntimeError) as exc:
            reason = f"a path that cannot be resolved ({exc})"
    if reason is not None:
        del explicit["terrain.file"]
        f, line, col = where.get("terrain.file", (str(base_dir), None, None))
        problems.append(
            Problem(
                f,
                line,
                col,
                "terrain.file",
                f"{_show(file)} is {reason}; allowed: the path of a terrain file or folder",
            )
        )


# ------------------------------------------------------------------ building


#: Bytes per grid node of the street graph itself (networkx dicts, positions, edges).
_NODE_BYTES = 1500


def check_grid_memory(values: Mapping[str, Any]) -> None:
    """Refuse a grid terrain whose landmark tables would not fit in memory.

    The landmark graph and the street distances between landmarks take one row of
    8-byte distances per landmark over every street node (docs/model.md 3.1): about
    ``8 L N`` bytes for ``L`` landmarks on ``N`` nodes, plus the graph itself.

    Parameters
    ----------
    values : mapping
        Resolved dotted keys (``terrain.rows``, ``terrain.cols``, ``landmarks.*``).

    Raises
    ------
    InputError
        With the estimate, the limit and what to lower.
    """
    rows, cols = int(values["terrain.rows"]), int(values["terrain.cols"])
    nodes = rows * cols
    select = values["landmarks.select"]
    if select == "random":
        marks = math.ceil(float(values["landmarks.fraction"]) * nodes)
        which = f"{float(values['landmarks.fraction']):.0%} of the nodes as landmarks"
    elif select == "ids":
        marks = min(len(values["landmarks.ids"]), nodes)
        which = f"{marks} landmarks"
    else:
        marks = nodes
        which = f"{select} landmarks" if select != "all" else "all nodes as landmarks"
    needed = 8.0 * marks * nodes + _NODE_BYTES * nodes
    check_memory(
        needed,
        f"a {rows} x {cols} grid with {which}",
        "lower terrain.rows or terrain.cols, or select fewer landmarks "
        "(landmarks.select: random with a small landmarks.fraction)",
    )


def _legacy_marks_landmarks(folder: Any) -> bool:
    """Whether a legacy ``vertices.txt`` flags any landmark (a name with the ``l`` prefix).

    Unknown when the file cannot be read: then True, and the file checks say why.
    """
    if not isinstance(folder, str):
        return True
    try:
        with open(Path(folder) / "vertices.txt", "rb") as fh:
            return any(line.lstrip().startswith(b"l") for line in fh)
    except (OSError, ValueError):
        return True


def _resolve(explicit: dict[str, Any]) -> dict[str, Any]:
    """Defaults, then the preset, then the explicit values."""
    values = {k: info.default for k, info in schema().items()}
    model = explicit.get("model", values["model"])
    if model == "mavsim-java":
        kind = explicit.get("terrain.kind", values["terrain.kind"])
        # the original's HashMap tie order needs its vertex lines, which every legacy
        # folder carries (its grids included): docs/compat.md
        legacy_ties = {"decision.tie_break": "legacy_hash"} if kind == "legacy" else {}
        if kind == "legacy" and not _legacy_marks_landmarks(explicit.get("terrain.file")):
            kind = "grid"  # the original's grid files mark none: it drew them like grids
        preset = {**JAVA_PRESET, **JAVA_PRESET_BY_TERRAIN.get(kind, {}), **legacy_ties}
        values.update(preset)
    values.update({k: v for k, v in explicit.items() if k != "sweep"})
    values["sweep"] = dict(explicit.get("sweep", {}))
    return values


def _build(
    values: dict[str, Any],
    source: str | None,
    where: dict[str, tuple[str, int | None, int | None]],
) -> Scenario:
    sections: dict[str, Any] = {}
    top_hints = typing.get_type_hints(Scenario)
    for section in SECTIONS:
        cls = top_hints[section]
        sections[section] = cls(**{f.name: values[f"{section}.{f.name}"] for f in fields(cls)})
    return Scenario(
        name=values["name"],
        description=values["description"],
        model=values["model"],
        sweep=dict(values["sweep"]),
        source=source,
        locations=dict(where),
        **sections,
    )


def _cross_checks(
    values: dict[str, Any],
    explicit: dict[str, Any],
    where: dict[str, tuple[str, int | None, int | None]],
    default_file: str,
    bad_keys: frozenset[str] = frozenset(),
) -> list[Problem]:
    """Checks that involve more than one key.

    A check is skipped when one of its keys already has a problem (``bad_keys``): its
    value fell back to the default, which would give misleading follow-up problems.
    """
    problems: list[Problem] = []

    def sound(*keys: str) -> bool:
        return not any(
            b == k or k.startswith(b + ".") or b.startswith((k + "[", k + "."))
            for b in bad_keys
            for k in keys
        )

    def at(key: str, message: str, *fallbacks: str) -> None:
        for k in (key, *fallbacks):
            if k in where:
                f, line, col = where[k]
                problems.append(Problem(f, line, col, key, message))
                return
        problems.append(Problem(default_file, None, None, key, message))

    kind = values["terrain.kind"]
    sources = [k for k in ("place", "bbox", "point", "file") if values[f"terrain.{k}"] is not None]
    if not sound("terrain.kind", "terrain.place", "terrain.bbox", "terrain.point"):
        pass
    elif kind == "osm":
        if not sources:
            at(
                "terrain",
                "an osm terrain needs exactly one of place, bbox, point or file; none is set",
                "terrain.kind",
            )
        elif len(sources) > 1:
            at(
                f"terrain.{sources[1]}",
                f"an osm terrain needs exactly one of place, "
                f"bbox, point or file; got {', '.join(sources)}",
                "terrain.kind",
            )
    elif kind in ("graphml", "legacy"):
        if values["terrain.file"] is None and sound("terrain.file"):
            what = (
                "a .graphml file"
                if kind == "graphml"
                else ("a folder with vertices.txt and edges.txt")
            )
            at(
                "terrain.file",
                f"a {kind} terrain needs terrain.file ({what})",
                "terrain.kind",
                "terrain",
            )
        for k in ("place", "bbox", "point"):
            if values[f"terrain.{k}"] is not None:
                at(f"terrain.{k}", f"not used by a {kind} terrain; allowed: terrain.file")
    else:  # grid
        for k in sources:
            at(
                f"terrain.{k}",
                "not used by a grid terrain (set terrain.kind to osm, "
                "graphml or legacy to load a map)",
            )
    bbox = values["terrain.bbox"]
    if bbox is not None:
        west, south, east, north = bbox
        bad = []
        if not (-180 <= west <= 180 and -180 <= east <= 180):
            bad.append("longitudes must be in [-180, 180]")
        if not (-90 <= south <= 90 and -90 <= north <= 90):
            bad.append("latitudes must be in [-90, 90]")
        if not west < east:
            bad.append("west must be less than east")
        if not south < north:
            bad.append("south must be less than north")
        if bad:
            at(
                "terrain.bbox",
                f"bad bounding box [{west:g}, {south:g}, {east:g}, "
                f"{north:g}]: {'; '.join(bad)}; allowed: [west, south, east, north] in "
                "degrees",
            )
    point = values["terrain.point"]
    if point is not None:
        lat, lon = point
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            at(
                "terrain.point",
                f"bad point [{lat:g}, {lon:g}]; allowed: [lat, lon] with "
                "lat in [-90, 90] and lon in [-180, 180]",
            )
    file = values["terrain.file"]
    if file is not None and kind != "grid" and sound("terrain.kind"):
        p = Path(file)
        what = _stat_kind(p)
        if what not in ("dir", "file", "missing", "other"):
            at("terrain.file", f"cannot read {_show(file)}: {what}")
        elif kind == "legacy":
            if what != "dir":
                at(
                    "terrain.file",
                    f"no such folder: {file}; a legacy terrain is a folder "
                    "with vertices.txt and edges.txt",
                )
            else:
                missing = [n for n in ("vertices.txt", "edges.txt") if _stat_kind(p / n) != "file"]
                if missing:
                    at("terrain.file", f"the folder {file} has no {', '.join(missing)}")
        elif what == "dir":
            at("terrain.file", f"{file} is a folder; a {kind} terrain needs a file")
        elif what == "other":
            at(
                "terrain.file",
                f"{file} is not a regular file (a device, FIFO or socket); give a {kind} file",
            )
        elif what != "file":
            at("terrain.file", f"no such file: {file}")
        elif not os.access(p, os.R_OK):
            at("terrain.file", f"cannot read {file} (permission denied)")

    if kind == "grid" and sound("terrain.rows", "terrain.cols", "landmarks"):
        try:
            check_grid_memory(values)
        except InputError as exc:
            at("terrain.rows", str(exc), "terrain.cols", "terrain")

    select = values["landmarks.select"]
    if select == "ids" and not values["landmarks.ids"] and sound("landmarks.ids"):
        at(
            "landmarks.ids",
            "landmarks.select is ids but no ids are listed; allowed: a non-empty list of node ids",
            "landmarks.select",
            "landmarks",
        )
    if select == "file" and kind in ("grid", "osm") and sound("terrain.kind"):
        at(
            "landmarks.select",
            f"select: file needs a terrain whose file marks landmarks "
            f"(legacy or graphml), not {kind}; allowed here: all, intersections, random, "
            "ids, tags",
            "landmarks",
        )
    if select == "tags" and kind == "grid" and sound("terrain.kind"):
        at(
            "landmarks.select",
            "a grid terrain has no OSM tags; allowed here: all, intersections, random, ids",
            "landmarks",
        )

    mkind = values["mission.kind"]
    if mkind == "explicit" and len(values["mission.landmarks"]) < 2 and sound("mission.landmarks"):
        at(
            "mission.landmarks",
            f"an explicit mission needs at least 2 landmarks, got "
            f"{len(values['mission.landmarks'])}",
            "mission.kind",
            "mission",
        )
    if mkind == "path" and values["mission.segments"] is None and sound("mission.kind"):
        at(
            "mission.segments",
            "a path mission needs a number of segments; allowed: an integer >= 1",
            "mission.kind",
            "mission",
        )
    return problems


def _from_tree(
    data: Any,
    ctx: _Ctx,
    *,
    source: str | None,
    base_dir: Path,
    overrides: Sequence[str] = (),
    terrain: str | os.PathLike[str] | None = None,
    default_name: str | None = None,
) -> Scenario:
    explicit: dict[str, Any] = {}
    where: dict[str, tuple[str, int | None, int | None]] = {}
    _collect(data, ctx, explicit, where)
    problems = ctx.problems
    _resolve_terrain_file(explicit, base_dir, where, problems)
    _apply_overrides(overrides, explicit, where, problems)
    if where.get("terrain.file", ("",))[0] == "--set":
        _resolve_terrain_file(explicit, Path.cwd(), where, problems)
    if terrain is not None:
        try:
            spec = infer_terrain_spec(terrain)
        except InputError as exc:
            # the message already starts with "--terrain PATH: "
            where_, _, message = str(exc).partition(": ")
            problems.append(Problem(where_, None, None, "", message))
        else:
            for k in _TERRAIN_SOURCE_KEYS:
                explicit.pop(f"terrain.{k}", None)
                where.pop(f"terrain.{k}", None)
            for k, v in spec.items():
                explicit[f"terrain.{k}"] = v
                where[f"terrain.{k}"] = ("--terrain", None, None)
    if default_name is not None and "name" not in explicit:
        explicit["name"] = default_name
    values = _resolve(explicit)
    bad_keys = frozenset(p.key for p in problems)
    problems.extend(_cross_checks(values, explicit, where, ctx.file, bad_keys))
    if problems:
        raise ScenarioError(_sorted(problems))
    return _build(values, source, where)


def _sorted(problems: list[Problem]) -> list[Problem]:
    """File problems in document order, then ``--set``, then ``--terrain``."""

    def rank(p: Problem) -> int:
        return 1 if p.file == "--set" else 2 if p.file.startswith("--terrain") else 0

    return sorted(problems, key=lambda p: (rank(p), p.line or 0, p.col or 0))


# ------------------------------------------------------------------ public API


def scenario_from_dict(
    data: Mapping[str, Any],
    source: str = "<dict>",
    *,
    base_dir: str | os.PathLike[str] | None = None,
) -> Scenario:
    """Validate a plain mapping (as read from YAML or JSON) into a :class:`Scenario`.

    Parameters
    ----------
    data : mapping
        Sections and keys as in a scenario file.
    source : str
        Name used in problem messages and stored as ``Scenario.source``.
    base_dir : path, optional
        Folder against which a relative ``terrain.file`` is resolved (default: the
        current directory).

    Raises
    ------
    ScenarioError
        With every problem found.
    """
    ctx = _Ctx(source)
    plain = _plain(data)
    return _from_tree(
        plain, ctx, source=source, base_dir=Path(base_dir) if base_dir is not None else Path.cwd()
    )


def _plain(data: Any) -> Any:
    """Tuples to lists, so that Python-built dicts look like parsed YAML."""
    if isinstance(data, Mapping):
        return {str(k): _plain(v) for k, v in data.items()}
    if isinstance(data, list | tuple):
        return [_plain(v) for v in data]
    if is_dataclass(data) and not isinstance(data, type):
        return _plain(asdict(data))
    return data


def _read_text(path: Path, shown: str) -> tuple[str | None, Problem | None]:
    def problem(message: str, line: int | None = None, col: int | None = None) -> Problem:
        return Problem(shown, line, col, "", message)

    kind = _stat_kind(path)
    if kind == "dir":
        return None, problem("is a folder, not a scenario file; give a .yaml file")
    if kind == "other":
        # opening a FIFO would block until a writer comes, a device may never end
        return None, problem("not a regular file (a device, FIFO or socket); give a .yaml file")
    try:
        with path.open("rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        return None, problem("no such file")
    except PermissionError:
        return None, problem("cannot read the file (permission denied)")
    except OSError as exc:
        return None, problem(f"cannot read the file: {exc.strerror or exc}")
    if len(raw) > MAX_FILE_BYTES:
        return None, problem(f"file is larger than {MAX_FILE_BYTES} bytes; not a scenario")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        before = raw[: exc.start]
        line = before.count(b"\n") + 1
        col = exc.start - (before.rfind(b"\n") + 1) + 1
        return None, problem(
            f"not UTF-8 text: byte 0x{raw[exc.start]:02x} cannot be "
            "decoded; save the file as UTF-8",
            line,
            col,
        )
    return text, None


def load_scenario(
    path: str | os.PathLike[str],
    overrides: Sequence[str] = (),
    terrain: str | os.PathLike[str] | None = None,
) -> Scenario:
    """Read, validate and resolve a scenario file.

    Parameters
    ----------
    path : path
        The YAML file.
    overrides : sequence of str
        ``"KEY=VALUE"`` strings (``--set``); values are YAML scalars or flow
        collections and win over the file.
    terrain : path, optional
        ``--terrain PATH``: replaces where the terrain comes from, inferring the kind (see
        :func:`infer_terrain_spec`).

    Returns
    -------
    Scenario
        With relative terrain paths resolved against the file's folder. ``name``
        defaults to the file name without its extension.

    Raises
    ------
    ScenarioError
        With every problem at once, each with file, line, column and dotted key.
    """
    shown = os.fspath(path)
    p = Path(shown).expanduser()
    text, problem = _read_text(p, shown)
    if problem is not None:
        raise ScenarioError([problem])
    assert text is not None
    located = parse(text)
    ctx = _Ctx(shown, located)
    for pos, tree_path, message in located.problems:
        line, col = pos if pos is not None else (None, None)
        key = ".".join(str(x) for x in tree_path)
        ctx.problems.append(Problem(shown, line, col, key, message))
    if located.problems and located.data is None:
        raise ScenarioError(_sorted(ctx.problems))
    if located.data is None:
        raise ScenarioError(
            [
                Problem(
                    shown,
                    None,
                    None,
                    "",
                    "the file is empty; a scenario needs at least one section, e.g. swarm:",
                )
            ]
        )
    stem = p.name
    for ext in (".yaml", ".yml"):
        if stem.lower().endswith(ext):
            stem = stem[: -len(ext)]
    return _from_tree(
        located.data,
        ctx,
        source=str(p.resolve()),
        base_dir=p.resolve().parent,
        overrides=overrides,
        terrain=terrain,
        default_name=stem,
    )


def scenario_to_dict(scenario: Scenario) -> dict[str, Any]:
    """The scenario as plain YAML/JSON types (every key, resolved).

    ``scenario_from_dict(scenario_to_dict(s)) == s``.
    """
    out: dict[str, Any] = {
        "name": scenario.name,
        "description": scenario.description,
        "model": scenario.model,
    }
    for section in SECTIONS:
        out[section] = _to_plain(asdict(getattr(scenario, section)))
    out["sweep"] = {k: _to_plain(list(v)) for k, v in scenario.sweep.items()}
    return out


def _to_plain(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _to_plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_to_plain(v) for v in x]
    if is_dataclass(x) and not isinstance(x, type):
        return _to_plain(asdict(x))
    return x


def scenario_hash(scenario: Scenario) -> str:
    """sha256 (hex) of the canonical JSON of :func:`scenario_to_dict`."""
    text = json.dumps(
        scenario_to_dict(scenario), sort_keys=True, separators=(",", ":"), allow_nan=False
    )
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def replace_dotted(scenario: Scenario, mapping: Mapping[str, Any]) -> Scenario:
    """A validated copy with some dotted keys changed (e.g. one sweep cell).

    Parameters
    ----------
    scenario : Scenario
    mapping : mapping
        Dotted key -> new value, e.g. ``{"swarm.size": 7}``.

    Raises
    ------
    ScenarioError
        If a key is unknown or a value is not allowed.

    Notes
    -----
    Every key of ``scenario`` is already resolved, so changing ``model`` here does not
    re-apply the ``mavsim-java`` preset to the other keys.
    """
    data = scenario_to_dict(scenario)
    keys = schema()
    problems = []
    source = scenario.source or "<scenario>"
    for key, value in mapping.items():
        if key not in keys:
            section, _, leaf = key.rpartition(".")
            sugg = _suggest(
                leaf,
                f"{section}." if section else "",
                _section_fields(section) if section in SECTIONS else (),
            )
            hint = f"; did you mean {sugg}?" if sugg else ""
            problems.append(Problem(source, None, None, key, f"unknown key{hint}"))
            continue
        if "." in key:
            section, leaf = key.split(".", 1)
            data[section][leaf] = _plain(value)
        else:
            data[key] = _plain(value)
    if problems:
        raise ScenarioError(problems)
    new = scenario_from_dict(data, source)
    return dataclasses.replace(new, source=scenario.source, locations=scenario.locations)


# ------------------------------------------------------------------ feasibility


def _problem_for(scenario: Scenario, exc: Exception, fallback_key: str) -> Problem:
    """Point a terrain/landmark/mission error at the key its message names."""
    message = str(exc).strip() or type(exc).__name__
    key = fallback_key
    head, sep, rest = message.partition(": ")
    if sep and head in schema():
        key, message = head, rest
    file, line, col = scenario.locations.get(
        key, scenario.locations.get(fallback_key, (scenario.source or "<scenario>", None, None))
    )
    if key not in scenario.locations and key.split(".")[0] in SECTIONS:
        # a key left at its default: point at its section, if the file has one
        for k, loc in scenario.locations.items():
            if k.startswith(key.split(".")[0] + ".") and loc[1] is not None:
                file, line, col = loc
                break
    return Problem(file, line, col, key, message)


def is_local_terrain(spec: TerrainSpec) -> bool:
    """True if the terrain can be built without the network (grid or a local file)."""
    return spec.kind != "osm" or spec.file is not None


def check_mission_feasible(scenario: Scenario) -> list[Problem]:
    """Draw the landmarks and mission of replication 0 as a run does, and report failures.

    Only local terrains are checked (grids and files); a terrain that would be downloaded
    is skipped, so validation never touches the network.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    list of Problem
        Empty if the mission can be planned; otherwise one problem at the key that the
        failure concerns (``mission.segments`` for a plan the landmark graph cannot hold).
    """
    if not is_local_terrain(scenario.terrain):
        return []
    # heavy imports (networkx, osmnx) only when a terrain is really built; the plan is
    # drawn by the run's own owner (Prepared.plan), with the run's streams
    from mavsim.errors import MavsimError
    from mavsim.sim.prepare import prepare
    from mavsim.sim.streams import streams_for
    from mavsim.terrain import load_terrain

    try:
        terrain = load_terrain(scenario.terrain)
    except MavsimError as exc:
        return [
            _problem_for(
                scenario, exc, "terrain.file" if scenario.terrain.file else "terrain.kind"
            )
        ]
    streams = streams_for(scenario, 0)
    try:
        prepared = prepare(scenario, terrain=terrain, draw_mission=False)
        lgraph = prepared.landmark_graph(streams)
    except MavsimError as exc:
        return [_problem_for(scenario, exc, "landmarks.select")]
    try:
        prepared.mission_for(streams, lgraph)
    except MavsimError as exc:
        key = "mission.landmarks" if scenario.mission.kind == "explicit" else "mission.segments"
        return [_problem_for(scenario, exc, key)]
    return []


# ------------------------------------------------------------------ reference docs


def _yaml_value(value: Any) -> str:
    """A default as it would be written in YAML."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, tuple | list):
        return "[" + ", ".join(_yaml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{}" if not value else json.dumps(value)
    if value == "":
        return '""'
    return str(value)


def _type_short(tp: Any) -> str:
    inner, optional = _strip_optional(tp)
    names = {bool: "boolean", int: "integer", float: "number", str: "string"}
    if inner in names:
        text = names[inner]
    elif typing.get_origin(inner) is tuple:
        args = typing.get_args(inner)
        if len(args) == 2 and args[1] is Ellipsis:
            item = "mapping" if is_dataclass(args[0]) else names.get(args[0], "value")
            text = f"list of {item}s"
        else:
            text = f"list of {len(args)} {names.get(args[0], 'value')}s"
    else:
        text = "mapping"
    return text + " or null" if optional else text


def _md(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _preset_text(key: str) -> str:
    if key in JAVA_PRESET:
        return f"`{_yaml_value(JAVA_PRESET[key])}`"
    parts = [
        f"`{_yaml_value(values[key])}` on {kind}"
        for kind, values in JAVA_PRESET_BY_TERRAIN.items()
        if key in values
    ]
    return ", ".join(parts)


def schema_markdown() -> str:
    """The ``docs/scenarios.md`` reference, generated from the dataclass metadata.

    ``python -m mavsim.scenario > docs/scenarios.md`` writes it; a test checks that the
    committed file equals this text.
    """
    keys = schema()
    out = [
        "# Scenario file reference",
        "",
        "<!-- Generated by `python -m mavsim.scenario > docs/scenarios.md` from the field "
        "metadata in mavsim/scenario.py; do not edit by hand. -->",
        "",
        "A scenario is a YAML file whose top-level keys are `name`, `description`, `model`, "
        "the sections below and `sweep`. Every key is optional: a missing key takes its "
        "default, so `swarm: {size: 7}` (or even `{}`) is a complete scenario; an empty "
        "file is rejected. Check files with `mavsim validate FILE...`; every problem is "
        "reported at once as `FILE:LINE:COL: KEY: message; allowed: ...`.",
        "",
        "- Override any key on the command line with its dotted name: `--set swarm.size=7 "
        "--set errors.recognition=0.2` (the value is read as YAML, e.g. `--set "
        "terrain.bbox=[2.07,48.70,2.23,48.74]`); overrides win over the file and are "
        "validated the same way. A file may also use dotted keys at its top level "
        "(`swarm.size: 7`).",
        "- `--terrain PATH` replaces where the terrain comes from (`kind`, `rows`, `cols`, "
        "`spacing_m`, `place`, `bbox`, `point`, `dist_m`, `file`): `.osm`, `.osm.bz2` or "
        "`.xml` is an OpenStreetMap XML file, `.graphml` a GraphML file, a folder with "
        "`vertices.txt` and `edges.txt` a legacy terrain. `network_type` and "
        "`consolidate_m` are kept.",
        "- Relative paths in `terrain.file` are relative to the scenario file's folder.",
        "- `name` defaults to the file name without `.yaml`.",
        "- Only plain YAML is read: tags that would build Python objects (`!!python/...`) "
        "are rejected.",
        "",
        "## The `mavsim-java` preset",
        "",
        "With `model: mavsim-java` the defaults in the column *mavsim-java* replace the "
        "usual ones, so that a minimal file reproduces the original Java MAVSIM (docs/model.md "
        "3.4). Keys written in the file or given with `--set` always win over the preset. "
        "The landmark defaults depend on the terrain kind: grids draw 25% of the nodes at "
        "random for every replication, legacy maps use the landmarks their files mark "
        "(legacy files that mark none, like the original's grids, are treated as grids). "
        "Ties default to `legacy_hash` (the original's HashMap order) on every legacy "
        "folder, whose vertex lines it needs, and to `random` elsewhere (docs/compat.md).",
        "",
    ]
    header = [
        "| key | type | default | allowed | mavsim-java | description |",
        "|---|---|---|---|---|---|",
    ]

    def row(key: str, info_type: Any, default: Any, meta: dict[str, Any]) -> str:
        choices = meta.get("choices")
        allowed = ", ".join(f"`{c}`" for c in choices) if choices else (_range_text(meta) or "")
        return (
            f"| `{key}` | {_type_short(info_type)} | `{_yaml_value(default)}` | "
            f"{_md(allowed)} | {_preset_text(key)} | {_md(str(meta.get('doc', '')))} |"
        )

    out += ["## Top level", "", *header]
    out += [row(k, keys[k].type, keys[k].default, keys[k].meta) for k in _TOP_LEAVES]
    out.append(
        "| `sweep` | mapping | `{}` | dotted keys of this page -> non-empty lists of values "
        "allowed for the key |  | Sweep grid for `mavsim sweep`: every combination of the "
        "listed values is one cell, e.g. `swarm.size: [1, 3, 5]`, or a range as for "
        "`--grid`, e.g. `swarm.size: 1-21:2`. Nested mappings "
        "(`swarm: {size: [...]}`) name the same keys. |"
    )
    hints = typing.get_type_hints(Scenario)
    for section in SECTIONS:
        cls = hints[section]
        doc = (cls.__doc__ or "").strip().splitlines()[0]
        out += ["", f"## `{section}`", "", doc, "", *header]
        out += [
            row(k, keys[k].type, keys[k].default, keys[k].meta)
            for k in keys
            if k.startswith(section + ".")
        ]
        if section == "faults":
            bhints = typing.get_type_hints(BlackoutSpec)
            out += ["", "Each item of `faults.blackouts`: " + (BlackoutSpec.__doc__ or ""), ""]
            out += header
            out += [
                row(f"faults.blackouts[].{f.name}", bhints[f.name], f.default, dict(f.metadata))
                for f in fields(BlackoutSpec)
            ]
    out += [
        "",
        "## Checks across keys",
        "",
        "- `terrain.kind: osm` needs exactly one of `place`, `bbox`, `point` or `file`; "
        "`graphml` and `legacy` need `file`; a grid uses none of them.",
        "- `terrain.bbox` is `[west, south, east, north]` with west < east, south < north, "
        "longitudes in [-180, 180] and latitudes in [-90, 90]; `terrain.point` is `[lat, "
        "lon]`.",
        "- `terrain.file` must exist (a file for osm and graphml, a folder with "
        "`vertices.txt` and `edges.txt` for legacy).",
        "- `landmarks.select: ids` needs `landmarks.ids`; `file` needs a legacy or graphml "
        "terrain; `tags` needs a map (not a grid).",
        "- `mission.kind: explicit` needs at least 2 `mission.landmarks`; `path` needs "
        "`segments`.",
        "- `faults.blackouts[].end_s >= start_s`.",
        "- `mavsim validate` also builds local terrains (grids and files, never downloads) "
        "and plans the mission of replication 0, so a mission that asks for more segments "
        "than the landmark graph allows is reported at `mission.segments`.",
        "",
    ]
    return "\n".join(out)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m mavsim.scenario [--write PATH]``: print or write the reference."""
    import argparse

    parser = argparse.ArgumentParser(
        prog="python -m mavsim.scenario",
        description="Print the scenario reference (docs/scenarios.md) generated from the schema.",
    )
    parser.add_argument("--write", metavar="PATH", help="write it to PATH instead")
    args = parser.parse_args(argv)
    text = schema_markdown()
    if args.write:
        Path(args.write).write_text(text, encoding="utf-8")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
