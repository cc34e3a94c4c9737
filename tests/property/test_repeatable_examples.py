"""The property tests draw the same examples on every run unless asked to explore."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

DRAWN: list[list[float]] = []


@settings(max_examples=20)
@given(x=st.floats(min_value=0.0, max_value=1.0))
def _draws(x: float) -> None:
    DRAWN[-1].append(x)


def test_two_runs_draw_the_same_examples(pytestconfig: pytest.Config) -> None:
    if pytestconfig.getoption("hypothesis_profile", None) == "explore":
        pytest.skip("--hypothesis-profile explore draws new examples on purpose")
    assert settings.default.derandomize
    for _ in range(2):
        DRAWN.append([])
        _draws()
    assert DRAWN[0] == DRAWN[1]
    assert len(set(DRAWN[0])) > 5  # real draws, not one repeated value
