"""Run ``mavsim`` as a subprocess under a memory limit and a timeout, and measure it.

Shared by the hostile-input corpus and the property test: every run gets a fresh, empty
working folder (so anything written shows up), its own HOME and caches, ``RLIMIT_AS``
set with :func:`resource.setrlimit` in the child before mavsim is imported, and a
wall-clock timeout after which the whole process group is killed.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

#: Address space of a child (bytes): a request that tries to allocate more gets a
#: MemoryError instead of swapping the machine.
MEMORY_LIMIT_BYTES = int(1.5 * 2**30)
#: Resident memory a refused request may reach (bytes): imports only, no allocation.
MAX_RSS_BYTES = 700 * 2**20
#: Wall-clock timeout of one run (s); a hang is reported, not waited for.
TIMEOUT_S = 60.0

_LAUNCH = (
    "import resource, runpy, sys\n"
    "limit = int(sys.argv.pop(1))\n"
    "resource.setrlimit(resource.RLIMIT_AS, (limit, limit))\n"
    "sys.argv[0] = 'mavsim'\n"
    "runpy.run_module('mavsim', run_name='__main__', alter_sys=True)\n"
)


@dataclass(frozen=True)
class Outcome:
    """What one run did.

    Attributes
    ----------
    code : int or None
        Exit code; None if it was killed at the timeout.
    stdout, stderr : str
    wall_s : float
        Wall-clock time of the run.
    cpu_s : float
        CPU time of the child (user + system, ``wait4`` rusage): what the run costs on
        a loaded machine, where its wall time mostly measures the others.
    max_rss_bytes : int
        Peak resident memory of the child (``wait4`` rusage).
    written : tuple of str
        Paths (relative) that appeared in the working folder.
    """

    code: int | None
    stdout: str
    stderr: str
    wall_s: float
    cpu_s: float
    max_rss_bytes: int
    written: tuple[str, ...]


def _listing(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


def run_mavsim(
    argv: Sequence[str],
    workdir: Path,
    *,
    env: Mapping[str, str] | None = None,
    stdout_path: str | None = None,
    timeout_s: float = TIMEOUT_S,
    memory_bytes: int = MEMORY_LIMIT_BYTES,
) -> Outcome:
    """Run ``mavsim ARGV`` in ``workdir/cwd`` (created empty) and report what it did.

    Parameters
    ----------
    argv : sequence of str
        Arguments after ``mavsim``.
    workdir : Path
        A folder of this run alone: ``cwd/`` (the working folder, checked for writes),
        ``home/`` (HOME, caches, matplotlib's config) and the captured streams.
    env : mapping, optional
        Extra environment variables.
    stdout_path : str, optional
        Send stdout to this path (e.g. ``/dev/full``) instead of capturing it.
    """
    cwd = workdir / "cwd"
    home = workdir / "home"
    cwd.mkdir(parents=True)
    home.mkdir()
    full_env = {
        k: v for k, v in os.environ.items() if not k.startswith(("MAVSIM_", "PYTEST", "COV"))
    }
    full_env.update(
        HOME=str(home),
        XDG_CACHE_HOME=str(home / "cache"),
        MPLCONFIGDIR=str(home / "mpl"),
        MAVSIM_CACHE_DIR=str(home / "osmnx"),
        OPENBLAS_NUM_THREADS="1",
        OMP_NUM_THREADS="1",
        MKL_NUM_THREADS="1",
        NO_PROXY="127.0.0.1,localhost",
        PYTHONDONTWRITEBYTECODE="1",
        COLUMNS="200",
    )
    full_env.update(env or {})
    before = _listing(cwd)
    out_file = workdir / "stdout.txt"
    err_file = workdir / "stderr.txt"
    cmd = [sys.executable, "-c", _LAUNCH, str(memory_bytes), *argv]
    started = time.monotonic()
    with (
        open(stdout_path or out_file, "wb") as out,
        open(err_file, "wb") as err,
    ):
        proc = subprocess.Popen(
            cmd,
            cwd=cwd,
            env=full_env,
            stdin=subprocess.DEVNULL,
            stdout=out,
            stderr=err,
            start_new_session=True,
        )
        killed = threading.Event()

        def kill() -> None:
            killed.set()
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)

        timer = threading.Timer(timeout_s, kill)
        timer.start()
        try:
            _, status, usage = os.wait4(proc.pid, 0)
        finally:
            timer.cancel()
        proc.returncode = os.waitstatus_to_exitcode(status)  # reaped here, not by Popen
    wall_s = time.monotonic() - started
    stdout = "" if stdout_path else out_file.read_text(errors="replace")
    return Outcome(
        code=None if killed.is_set() else proc.returncode,
        stdout=stdout,
        stderr=err_file.read_text(errors="replace"),
        wall_s=wall_s,
        cpu_s=usage.ru_utime + usage.ru_stime,
        max_rss_bytes=usage.ru_maxrss * 1024,  # kilobytes on Linux
        written=tuple(sorted(_listing(cwd) - before)),
    )
