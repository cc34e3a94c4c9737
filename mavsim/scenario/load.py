"""Loading a scenario: file or mapping -> validated, resolved :class:`Scenario`; and back."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import typing
from collections.abc import Mapping, Sequence
from dataclasses import asdict, fields, is_dataclass
from pathlib import Path
from typing import Any

from mavsim._yaml import parse
from mavsim.errors import OVERRIDE_FILE, TERRAIN_FILE, InputError, Problem, ScenarioError
from mavsim.scenario.checks import _cross_checks
from mavsim.scenario.overrides import _apply_overrides
from mavsim.scenario.paths import _resolve_terrain_file, _stat_kind, infer_terrain_spec
from mavsim.scenario.presets import _resolve
from mavsim.scenario.schema import (
    _TERRAIN_SOURCE_KEYS,
    SECTIONS,
    _section_fields,
    schema,
)
from mavsim.scenario.spec import Scenario
from mavsim.scenario.validate import _collect, _Ctx, _suggest

#: Largest scenario file read (bytes); anything bigger is not a scenario.
MAX_FILE_BYTES = 2_000_000


def _build(
    values: dict[str, Any],
    source: str | None,
    where: dict[str, tuple[str, int | None, int | None]],
) -> Scenario:
    sections: dict[str, Any] = {}
    top_hints = typing.get_type_hints(Scenario)
    for section in SECTIONS:
        cls = top_hints[section]
        hints = typing.get_type_hints(cls)
        kwargs: dict[str, Any] = {}
        for f in fields(cls):
            key = f"{section}.{f.name}"
            sub: Any = hints[f.name]
            if isinstance(sub, type) and is_dataclass(sub):  # a sub-section (energy.radio)
                kwargs[f.name] = sub(**{g.name: values[f"{key}.{g.name}"] for g in fields(sub)})
            else:
                kwargs[f.name] = values[key]
        sections[section] = cls(**kwargs)
    return Scenario(
        name=values["name"],
        description=values["description"],
        model=values["model"],
        sweep=dict(values["sweep"]),
        source=source,
        locations=dict(where),
        **sections,
    )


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
    if where.get("terrain.file", ("",))[0] == OVERRIDE_FILE:
        _resolve_terrain_file(explicit, Path.cwd(), where, problems)
    if terrain is not None:
        try:
            spec = infer_terrain_spec(terrain)
        except InputError as exc:
            # the message starts with the path: the problem is the path's, not a key's
            problems.append(Problem(TERRAIN_FILE, None, None, "", str(exc)))
        else:
            for k in _TERRAIN_SOURCE_KEYS:
                explicit.pop(f"terrain.{k}", None)
                where.pop(f"terrain.{k}", None)
            for k, v in spec.items():
                explicit[f"terrain.{k}"] = v
                where[f"terrain.{k}"] = (TERRAIN_FILE, None, None)
    if default_name is not None and "name" not in explicit:
        explicit["name"] = default_name
    values = _resolve(explicit)
    bad_keys = frozenset(p.key for p in problems)
    problems.extend(_cross_checks(values, explicit, where, ctx.file, bad_keys))
    if problems:
        raise ScenarioError(_sorted(problems))
    return _build(values, source, where)


def _sorted(problems: list[Problem]) -> list[Problem]:
    """File problems in document order, then the overrides', then the terrain path's."""

    def rank(p: Problem) -> int:
        return 1 if p.file == OVERRIDE_FILE else 2 if p.file == TERRAIN_FILE else 0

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
        ``"KEY=VALUE"`` strings; values are YAML scalars or flow
        collections and win over the file.
    terrain : path, optional
        A terrain path: replaces where the terrain comes from, inferring the kind (see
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
            *parents, leaf = key.split(".")
            node = data
            for part in parents:  # energy.radio.send_j lives in data["energy"]["radio"]
                node = node[part]
            node[leaf] = _plain(value)
        else:
            data[key] = _plain(value)
    if problems:
        raise ScenarioError(problems)
    new = scenario_from_dict(data, source)
    return dataclasses.replace(new, source=scenario.source, locations=scenario.locations)
