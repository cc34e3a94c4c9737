"""The drawing modules import downward: no circle among plot, replay, camera and viewer.

Every ``import``, at module top or inside a function, counts: an import inside a function
still ties the modules together.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "mavsim"
#: The modules that draw or export flights, and what they share.
MODULES = ("plot", "replay", "camera", "viewer", "flight", "mapdraw", "style")


def _module_of(path: Path) -> str:
    rel = path.relative_to(PACKAGE).with_suffix("")
    parts = [p for p in rel.parts if p != "__init__"]
    return "mavsim." + ".".join(parts)


def _group(module: str) -> str | None:
    """The member of :data:`MODULES` that `module` belongs to (a package counts as one)."""
    parts = module.split(".")
    if len(parts) >= 2 and parts[0] == "mavsim" and parts[1] in MODULES:
        return parts[1]
    return None


def _imports(path: Path) -> set[str]:
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found.update(f"{node.module}.{a.name}" for a in node.names)  # from mavsim import x
    return found


def _graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {m: set() for m in MODULES}
    for path in PACKAGE.rglob("*.py"):
        src = _group(_module_of(path))
        if src is None:
            continue
        for name in _imports(path):
            dst = _group(name)
            if dst is not None and dst != src:
                graph[src].add(dst)
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}

    def visit(node: str, path: list[str]) -> list[str] | None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return [*path, node, nxt]
            if nxt not in state and (found := visit(nxt, [*path, node])):
                return found
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node, [])):
            return found
    return None


def test_the_cycle_finder_finds_one() -> None:
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_circle_among_the_drawing_modules() -> None:
    graph = _graph()
    assert _cycle(graph) is None, " -> ".join(_cycle(graph) or [])
    assert graph["replay"] >= {"flight", "mapdraw", "style"}  # the scan sees imports


def test_the_flight_and_its_style_draw_on_nothing_above_them() -> None:
    graph = _graph()
    assert graph["style"] == set()
    assert graph["flight"] == set()
    assert graph["mapdraw"] <= {"style", "flight"}
