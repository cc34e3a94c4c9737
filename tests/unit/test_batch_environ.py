"""Pool workers see the sweep process's environment, not the fork server's.

The fork server starts with the first sweep of a process and keeps that moment's
environment; a variable set or removed afterwards (a notebook changing
``MAVSIM_CACHE_DIR`` between sweeps) must still reach the workers of the next sweep.
"""

from __future__ import annotations

import os

import pytest

from mavsim.batch.executors import _ProcessExecutor

PROBE = "MAVSIM_TEST_PROBE"


def _read_in_a_worker() -> str | None:
    executor = _ProcessExecutor(1)
    try:
        return executor.submit(os.getenv, PROBE).result(timeout=60)  # type: ignore[arg-type]
    finally:
        executor.shutdown(cancel=False)


def test_pool_workers_follow_the_environment_from_sweep_to_sweep(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.delenv(PROBE, raising=False)
    seen = [_read_in_a_worker()]  # starts the fork server, if no test did before
    monkeypatch.setenv(PROBE, "first")
    seen.append(_read_in_a_worker())
    monkeypatch.setenv(PROBE, "second")
    seen.append(_read_in_a_worker())
    monkeypatch.delenv(PROBE)
    seen.append(_read_in_a_worker())
    assert seen == [None, "first", "second", None]
