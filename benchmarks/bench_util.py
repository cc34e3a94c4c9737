"""Shared helpers of the benchmark harness: scenarios, timing, child processes, results.

Every benchmark module exposes ``run(quick: bool) -> Section``; ``benchmarks/run.py``
collects the sections into one table of ratios and writes ``benchmarks/RESULTS.md``.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
SHARED_DATA = (REPO.parent / "shared" / "data").resolve()
LEGACY = SHARED_DATA / "mavsim-java"

if str(REPO) not in sys.path:  # run as a script from anywhere
    sys.path.insert(0, str(REPO))

#: Time per round of the original Java MAVSIM on the carleton tour at m = 30 (ms), with
#: its 500 ms pacing removed, on a 2-core Xeon (issue 7), and its resident memory (MB).
ORIGINAL_MS_PER_ROUND = 5.5
ORIGINAL_RSS_MB = 850.0


@dataclass
class Ratio:
    """One headline number of the table: a measured ratio against its target."""

    item: str
    name: str
    value: float
    target: float | None = None
    higher_is_better: bool = True
    unit: str = "x"

    @property
    def met(self) -> bool | None:
        if self.target is None or self.value != self.value:  # NaN: not measured
            return None
        return self.value >= self.target if self.higher_is_better else self.value <= self.target


@dataclass
class Section:
    """The result of one benchmark item."""

    item: str
    title: str
    rows: list[dict[str, Any]] = field(default_factory=list)
    ratios: list[Ratio] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    skipped: str | None = None


def timed(fn: Callable[[], Any]) -> tuple[Any, float]:
    """``(fn(), wall seconds)``."""
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def maxrss_mb() -> float:
    """Peak resident memory of this process (MB): the high-water mark of its own memory.

    Linux's ``ru_maxrss`` carries the peak of the process a child was forked from across
    ``exec``: every child of a 400 MB harness reported at least 400 MB, whatever it did.
    ``VmHWM`` in /proc/self/status belongs to this address space alone (``ru_maxrss``
    where there is no /proc).
    """
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0  # kB
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def run_child(module: str, *args: str, timeout_s: float = 900.0) -> dict[str, Any]:
    """Run ``python benchmarks/<module>.py --child ARGS`` and parse its last JSON line.

    Children measure one engine each in a fresh interpreter, so that peak resident memory
    (:func:`maxrss_mb`) belongs to that run alone.
    """
    cmd = [sys.executable, str(REPO / "benchmarks" / f"{module}.py"), "--child", *args]
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.run(
        cmd, capture_output=True, text=True, timeout=timeout_s, env=env, check=False
    )
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def paper_scenario(m: int = 11, p: float = 0.2, q: float = 0.2, k: int = 10, rows: int = 10):
    """The paper validation configuration: grid, binary, per-MAV advice, optimistic, abort."""
    from mavsim.scenario import scenario_from_dict

    return scenario_from_dict(
        {
            "name": "bench-paper",
            "model": "paper",
            "terrain": {"kind": "grid", "rows": rows, "cols": rows, "spacing_m": 100.0},
            "landmarks": {"select": "all"},
            "mission": {"kind": "path", "segments": k},
            "swarm": {"size": m, "speed_mps": 5.0},
            "errors": {"recognition": p, "advice": q, "alternatives": "binary"},
            "decision": {"rule": "majority", "tie_break": "optimistic", "on_error": "abort"},
            "radio": {"model": "ideal"},
            "run": {"seed": 20210714},
        },
        source="<benchmark>",
    )


def java_scenario(
    terrain: dict[str, Any],
    landmarks: dict[str, Any],
    m: int,
    p: float,
    segments: int | None = None,
):
    """A mavsim-java scenario (the preset) on `terrain`."""
    from mavsim.scenario import scenario_from_dict

    data: dict[str, Any] = {
        "name": "bench-java",
        "model": "mavsim-java",
        "terrain": terrain,
        "landmarks": landmarks,
        "swarm": {"size": m},
        "errors": {"recognition": p, "advice": p},
        "run": {"seed": 4731},
    }
    if segments is not None:
        data["mission"] = {"segments": segments}
    return scenario_from_dict(data, source="<benchmark>")


def legacy_terrain(name: str) -> dict[str, Any]:
    return {"kind": "legacy", "file": str(LEGACY / name)}


def have_legacy(name: str = "carleton") -> bool:
    return (LEGACY / name / "vertices.txt").is_file()
