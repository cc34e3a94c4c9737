"""Safe YAML loading that remembers where every key and value came from.

The scenario validator needs ``file:line:col`` for each problem, which ``yaml.safe_load``
throws away. This module composes the YAML node tree with a :class:`yaml.SafeLoader`
subclass and converts it to plain Python values itself, recording the 1-based position of
every mapping key and value under its path (a tuple of keys and list indices).

Nothing but plain scalars, lists and mappings is ever constructed: a tag such as
``!!python/object`` is reported as a problem with its position, never executed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import yaml

#: A path into the YAML tree: mapping keys (str) and sequence indices (int).
Path = tuple[str | int, ...]

#: 1-based (line, col).
Pos = tuple[int, int]

_YAML = "tag:yaml.org,2002:"
_SCALAR_TAGS = frozenset(_YAML + t for t in ("null", "bool", "int", "float", "str", "timestamp"))
_MAP_TAG = _YAML + "map"
_SEQ_TAG = _YAML + "seq"
_MERGE_TAG = _YAML + "merge"

#: Limits against hostile input (alias bombs, absurd nesting).
MAX_DEPTH = 64
MAX_NODES = 100_000


class _TooDeepError(Exception):
    """Composing went past :data:`MAX_DEPTH`; ``mark`` is where the deepest node starts."""

    def __init__(self, mark: Any) -> None:
        super().__init__(f"YAML nesting is too deep (limit {MAX_DEPTH} levels)")
        self.mark = mark


class _Loader(yaml.SafeLoader):
    """A SafeLoader used only to compose nodes and construct plain scalars.

    It stops composing one level below :data:`MAX_DEPTH`: the converter would refuse the
    document there anyway, and composing 5,000 nested brackets until Python's recursion
    limit costs most of a second.
    """

    _depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        # the root is level 1 here and depth 0 for the converter, which refuses depth
        # MAX_DEPTH + 1: the same node, position and message
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH + 1:
                raise _TooDeepError(self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


@dataclass
class Located:
    """A YAML document converted to plain values, with positions.

    Attributes
    ----------
    data : Any
        The document as dicts, lists and scalars (``None`` for an empty document).
    value_pos : dict
        Path -> position of the value at that path.
    key_pos : dict
        Path -> position of the mapping key that introduces that path.
    problems : list of (Pos or None, Path, str)
        What could not be read: syntax errors, unsafe tags, duplicate keys, ...
    """

    data: Any = None
    value_pos: dict[Path, Pos] = field(default_factory=dict)
    key_pos: dict[Path, Pos] = field(default_factory=dict)
    problems: list[tuple[Pos | None, Path, str]] = field(default_factory=list)


def _pos(mark: Any) -> Pos | None:
    if mark is None:
        return None
    return (mark.line + 1, mark.column + 1)


def _offset_pos(text: str, offset: int) -> Pos:
    """The 1-based (line, col) of a character offset in ``text``."""
    before = text[:offset]
    line = before.count("\n") + 1
    col = offset - (before.rfind("\n") + 1) + 1
    return (line, col)


def _short(text: str, limit: int = 40) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _tag_name(tag: str) -> str:
    return "!!" + tag[len(_YAML) :] if tag.startswith(_YAML) else tag


def _yaml_error(exc: yaml.YAMLError, text: str) -> tuple[Pos | None, str]:
    """Position and one-line message of a YAML syntax or reader error."""
    if isinstance(exc, yaml.reader.ReaderError):
        pos = _offset_pos(text, exc.position) if isinstance(exc.position, int) else None
        char = exc.character
        shown = f"#x{char:04x}" if isinstance(char, int) else repr(char)
        return pos, f"YAML: unacceptable character {shown}: {exc.reason}"
    if isinstance(exc, yaml.MarkedYAMLError):
        mark = exc.problem_mark or exc.context_mark
        parts = [p for p in (exc.context, exc.problem) if p]
        return _pos(mark), "YAML syntax error: " + ", ".join(parts)
    return None, f"YAML error: {exc}"


def parse(text: str) -> Located:
    """Parse one YAML document safely, recording positions and problems.

    Parameters
    ----------
    text : str
        The document.

    Returns
    -------
    Located
        Never raises for bad input: syntax errors, unsafe tags, duplicate keys, too deep
        nesting and alias bombs are listed in ``problems``.
    """
    out = Located()
    try:
        # the reader checks for unprintable characters as soon as it is built
        loader = _Loader(text)
    except yaml.YAMLError as exc:
        pos, msg = _yaml_error(exc, text)
        out.problems.append((pos, (), msg))
        return out
    try:
        node = loader.get_single_node()
    except yaml.YAMLError as exc:
        pos, msg = _yaml_error(exc, text)
        out.problems.append((pos, (), msg))
        return out
    except _TooDeepError as exc:
        out.problems.append((_pos(exc.mark), (), str(exc)))
        return out
    except RecursionError:
        out.problems.append((None, (), f"YAML nesting is too deep (limit {MAX_DEPTH})"))
        return out
    finally:
        loader.dispose()
    if node is None:
        return out
    conv = _Converter(loader, out)
    try:
        out.data = conv.convert(node, (), 0)
    except _TooBigError as exc:
        out.data = None
        out.problems.append((exc.pos, (), str(exc)))
    return out


class _TooBigError(Exception):
    def __init__(self, pos: Pos | None, message: str) -> None:
        super().__init__(message)
        self.pos = pos


class _Converter:
    """Turns a composed node tree into plain values, recording positions."""

    def __init__(self, loader: _Loader, out: Located) -> None:
        self.loader = loader
        self.out = out
        self.count = 0

    def problem(self, node: Any, path: Path, message: str) -> None:
        self.out.problems.append((_pos(node.start_mark), path, message))

    def convert(self, node: Any, path: Path, depth: int) -> Any:
        self.count += 1
        if self.count > MAX_NODES:
            raise _TooBigError(
                _pos(node.start_mark),
                f"YAML document too large (more than {MAX_NODES} values after expanding aliases)",
            )
        if depth > MAX_DEPTH:
            raise _TooBigError(
                _pos(node.start_mark), f"YAML nesting is too deep (limit {MAX_DEPTH} levels)"
            )
        self.out.value_pos.setdefault(path, _pos(node.start_mark))  # type: ignore[arg-type]
        tag = node.tag
        if isinstance(node, yaml.ScalarNode):
            if tag not in _SCALAR_TAGS:
                self.problem(node, path, self.bad_tag(tag))
                return None
            try:
                return self.loader.construct_object(node, deep=True)
            except (yaml.YAMLError, ValueError, OverflowError) as exc:
                # e.g. an integer with more digits than Python converts, a bad date
                reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
                self.problem(
                    node,
                    path,
                    f"cannot read the value {_short(node.value)!r}: {_short(reason, 80)}",
                )
                return None
        if isinstance(node, yaml.SequenceNode):
            if tag != _SEQ_TAG:
                self.problem(node, path, self.bad_tag(tag))
                return None
            return [self.convert(item, (*path, i), depth + 1) for i, item in enumerate(node.value)]
        if isinstance(node, yaml.MappingNode):
            if tag != _MAP_TAG:
                self.problem(node, path, self.bad_tag(tag))
                return None
            return self.convert_mapping(node, path, depth)
        self.problem(node, path, "unsupported YAML node")  # pragma: no cover
        return None

    @staticmethod
    def bad_tag(tag: str) -> str:
        name = _tag_name(tag)
        if "python/" in tag:
            return (
                f"unsafe YAML tag {name} is not allowed (scenario files are loaded "
                "safely; write plain values)"
            )
        return f"unsupported YAML tag {name}; allowed: plain scalars, lists and mappings"

    def convert_mapping(self, node: Any, path: Path, depth: int) -> dict[Any, Any]:
        # duplicates among the keys written here (merged keys may be overridden)
        seen: dict[Any, Any] = {}
        for key_node, _ in node.value:
            if key_node.tag == _MERGE_TAG or not isinstance(key_node, yaml.ScalarNode):
                continue
            key = key_node.value
            if key in seen:
                first = _pos(seen[key].start_mark)
                where = f" (first at line {first[0]})" if first else ""
                self.problem(key_node, (*path, str(key)), f"duplicate key {key!r}{where}")
            else:
                seen[key] = key_node
        try:
            self.loader.flatten_mapping(node)
        except yaml.YAMLError as exc:
            self.problem(node, path, _yaml_error(exc, "")[1])
            return {}
        except RecursionError:
            raise _TooBigError(_pos(node.start_mark), "YAML merge keys nest too deeply") from None
        result: dict[Any, Any] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode) or key_node.tag not in _SCALAR_TAGS:
                self.problem(key_node, path, "mapping keys must be plain names")
                continue
            # the key's text: `1:` or `true:` is a (wrong) name here, not a number
            key = str(key_node.value)
            sub = (*path, key)
            self.out.key_pos[sub] = _pos(key_node.start_mark)  # type: ignore[assignment]
            # later entries win: explicit keys override merged ones
            self.out.value_pos.pop(sub, None)
            result[key] = self.convert(value_node, sub, depth + 1)
        return result
