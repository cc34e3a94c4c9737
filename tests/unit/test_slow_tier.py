"""The slow tier's table: every test moved there names a default-tier sibling that exists."""

from __future__ import annotations

import ast

from conftest import REPO
from slow_tier import SLOW_TIER, base_id


def _functions(path: str) -> dict[str, ast.FunctionDef]:
    tree = ast.parse((REPO / path).read_text())
    return {n.name: n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}


def _marked_slow(node: ast.FunctionDef) -> bool:
    return any("slow" in ast.unparse(d) for d in node.decorator_list)


def test_every_slow_test_and_its_sibling_exist_and_the_sibling_is_not_slow() -> None:
    assert SLOW_TIER
    for slow, (sibling, keeps) in SLOW_TIER.items():
        path, name = base_id(slow).split("::")
        assert name in _functions(path), slow
        s_path, s_name = sibling.split("::")
        funcs = _functions(s_path)
        assert s_name in funcs, sibling
        assert not _marked_slow(funcs[s_name]), f"{sibling} is in the slow tier too"
        assert sibling not in SLOW_TIER
        if slow != base_id(slow):  # one case moved: the sibling is the test's other cases
            assert sibling == base_id(slow)
        assert len(keeps) > 20
