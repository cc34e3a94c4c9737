"""Shared test fixtures: paths to the repository, its scenarios and ../shared/data."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "scenarios"
SHARED_DATA = (REPO.parent / "shared" / "data").resolve()
HAVE_SHARED = SHARED_DATA.is_dir()

#: Mark for tests that read ../shared/data; they skip with a reason on a bare clone.
needs_shared = pytest.mark.skipif(
    not HAVE_SHARED, reason=f"shared reference data not found at {SHARED_DATA}"
)


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The ../shared/data folder, or skip the test when it is absent."""
    if not HAVE_SHARED:
        pytest.skip(f"shared reference data not found at {SHARED_DATA}")
    return SHARED_DATA
