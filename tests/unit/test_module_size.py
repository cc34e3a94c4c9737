"""The house rule on module size: none over 800 lines without a reason at its top.

A long module says why in its docstring's opening lines, in the form "(Over 800 lines on
purpose: ...)", so a grab-bag cannot grow back unnoticed.
"""

from __future__ import annotations

from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "mavsim"
LIMIT = 800
MODULES = sorted(PACKAGE.rglob("*.py"))


def test_the_package_is_found() -> None:
    assert len(MODULES) > 50


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_a_long_module_gives_its_reason(path: Path) -> None:
    lines = path.read_text(encoding="utf-8").splitlines()
    if len(lines) <= LIMIT:
        return
    head = " ".join(lines[:12])
    assert "(Over 800 lines on purpose:" in head, (
        f"{path.relative_to(PACKAGE)} has {len(lines)} lines and no reason at its top; split "
        "it, or say why in its docstring"
    )
