"""The schema read from the dataclasses: every dotted key, and how values are described."""

from __future__ import annotations

import functools
import operator
import types
import typing
from dataclasses import MISSING, dataclass, fields, is_dataclass
from typing import Any

from mavsim.scenario.spec import MAV_ERRORS_ALLOWED, Scenario

#: The sections of a scenario (fields of :class:`Scenario` that are dataclasses).
SECTIONS: tuple[str, ...] = (
    "terrain",
    "landmarks",
    "mission",
    "swarm",
    "errors",
    "byzantine",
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

# ------------------------------------------------------------------ the schema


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
            tp = hints[f.name]
            if is_dataclass(tp):  # a sub-section: its keys are section.sub.key
                sub_hints = typing.get_type_hints(tp)
                for g in fields(tp):
                    key = f"{dotted}.{g.name}"
                    keys[key] = KeyInfo(
                        key, sub_hints[g.name], _field_default(g), dict(g.metadata)
                    )
                continue
            keys[dotted] = KeyInfo(dotted, tp, _field_default(f), dict(f.metadata))
    return keys


def _section_fields(section: str) -> tuple[str, ...]:
    return tuple(k.split(".", 1)[1] for k in schema() if k.startswith(section + "."))


def subsections(section: str) -> tuple[str, ...]:
    """The sub-sections of `section` (``("radio",)`` for ``energy``: ``energy.radio.*``)."""
    return tuple(
        dict.fromkeys(
            k.split(".")[1] for k in schema() if k.count(".") == 2 and k.startswith(section + ".")
        )
    )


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
    if meta.get("per_mav"):
        return "allowed: " + MAV_ERRORS_ALLOWED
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
