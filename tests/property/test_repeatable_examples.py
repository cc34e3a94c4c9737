"""The property tests draw the same examples on every run unless asked to explore."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

DRAWN: list[list[float]] = []


@settings(settings.get_profile("repeatable"), max_examples=20)
@given(x=st.floats(min_value=0.0, max_value=1.0))
def _draws(x: float) -> None:
    DRAWN[-1].append(x)


def test_the_default_profile_is_the_repeatable_one(pytestconfig: pytest.Config) -> None:
    """Without ``--hypothesis-profile`` (or with ``repeatable``) examples are derandomized."""
    asked = pytestconfig.getoption("hypothesis_profile", None)
    default = settings.default
    assert default is not None
    assert default.derandomize is (asked in (None, "repeatable"))
    assert not settings.get_profile("explore").derandomize


def test_two_runs_of_the_repeatable_profile_draw_the_same_examples() -> None:
    for _ in range(2):
        DRAWN.append([])
        _draws()
    assert DRAWN[-2] == DRAWN[-1]
    assert len(set(DRAWN[-1])) > 5  # real draws, not one repeated value
