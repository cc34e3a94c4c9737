"""Shared test fixtures: paths to the repository, its scenarios and ../shared/data."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pytest
from hypothesis import settings

# Property tests draw the same examples on every run, so a failure in CI replays anywhere
# from the seed the test prints (a new random draw each run once failed CI on an example no
# one had run). `pytest --hypothesis-profile explore` draws new examples.
settings.register_profile("repeatable", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, print_blob=True)
settings.load_profile("repeatable")

# The tests exercise the terrain loaders themselves and write nothing to the user's cache
# folder; the tests of the terrain cache turn it on with a folder of their own.
os.environ["MAVSIM_TERRAIN_CACHE"] = "off"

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


def effective_counts(records: Any, wrong: str, total: str) -> tuple[float, float]:
    """A pooled decision rate as (events, trials) in effective independent trials.

    The MAVs of a group decide alike, so ``sum(wrong) / sum(total)`` pools correlated
    decisions; tests against binomial theory need the effective number of trials with
    replications as clusters (:class:`mavsim.analysis.RateSums`).
    """
    from mavsim.analysis import RateSums

    if hasattr(records, "columns"):  # a DataFrame of replication rows
        k, n = records[wrong].to_numpy(), records[total].to_numpy()
    else:
        k = [getattr(r, wrong) for r in records]
        n = [getattr(r, total) for r in records]
    sums = RateSums.of(k, n)
    n_eff = sums.effective_trials()
    return (sums.rate * n_eff if n_eff else 0.0), n_eff


# the tests name each changed key as a keyword of its own, with the rest at defaults
def grid_paper_scenario(  # noqa: PLR0913
    m: int,
    p: float = 0.2,
    q: float = 0.2,
    k: int = 10,
    *,
    seed: int = 2021,
    alternatives: str = "binary",
    scope: str = "per_mav",
    rule: str = "majority",
    tie: str = "optimistic",
) -> Any:
    """A ``paper``-model scenario on the 10 x 10 grid (ideal radio, abort), as a dataclass."""
    from mavsim.scenario import (
        DecisionSpec,
        ErrorsSpec,
        MissionSpec,
        RunSpec,
        Scenario,
        SwarmSpec,
        TerrainSpec,
    )

    return Scenario(
        terrain=TerrainSpec(kind="grid", rows=10, cols=10, spacing_m=100.0),
        mission=MissionSpec(kind="path", segments=k),
        swarm=SwarmSpec(size=m, speed_mps=5.0),
        errors=ErrorsSpec(recognition=p, advice=q, alternatives=alternatives, advice_scope=scope),
        decision=DecisionSpec(rule=rule, tie_break=tie),
        run=RunSpec(seed=seed),
    )


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark the tests of :data:`tests.slow_tier.SLOW_TIER` slow (before ``-m`` selects)."""
    from slow_tier import in_slow_tier

    for item in items:
        if in_slow_tier(item.nodeid):
            item.add_marker(pytest.mark.slow)


def success_majority_rate(sc: Any, engine: str, n: int) -> float:
    """The share of `n` replications of `sc` (engine `engine`) that end in majority success."""
    import numpy as np

    from mavsim.sim import simulate
    from mavsim.sim.prepare import prepare

    res = simulate(sc, range(n), engine=engine, prepared=prepare(sc))
    assert res.engine == engine
    return float(np.mean([r.success_majority for r in res.records]))


def assert_within_se(observed: float, expected: float, n: int, what: str, z: float) -> None:
    """`observed` (a rate over `n` trials) lies within `z` standard errors of the exact
    `expected` rate."""
    import math

    se = math.sqrt(max(expected * (1.0 - expected), 1e-12) / n)
    assert abs(observed - expected) <= z * se, (
        f"{what}: simulated {observed:.4f}, theory {expected:.4f} (z se = {z * se:.4f})"
    )


def refusals_loading(
    argvs: Sequence[Sequence[str]], modules: Sequence[str], cwd: Path
) -> list[tuple[int, str, list[str]]]:
    """Run ``mavsim ARGV`` for each of `argvs` in one fresh interpreter (in process, via
    :func:`mavsim.cli.main`); for each, its exit code, its stderr and which of `modules`
    were loaded by then. A command that refuses its input must exit before loading them,
    so once one appears every later entry shows it: the first entry that shows it is the
    culprit."""
    import json
    import subprocess
    import sys

    probe = f"""
import contextlib, io, json, sys
from mavsim.cli import main
seen = []
for argv in {[list(a) for a in argvs]!r}:
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's own refusals
            code = exc.code
    seen.append([code, err.getvalue(), sorted(m for m in {list(modules)!r} if m in sys.modules)])
print(json.dumps(seen))
"""
    done = subprocess.run(
        [sys.executable, "-c", probe],
        cwd=cwd,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    return [(code, err, loaded) for code, err, loaded in json.loads(done.stdout)]


def markdown_table(text: str, after: str) -> list[list[str]]:
    """Rows (cells as strings) of the first markdown table after the line starting `after`.

    The separator row (dashes only) is left out; the header row is the first row.
    """
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(after))
    rows: list[list[str]] = []
    for line in lines[start + 1 :]:
        if not line.startswith("|"):
            if rows:
                break
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if not set("".join(cells)) <= set("-"):
            rows.append(cells)
    return rows
