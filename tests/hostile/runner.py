"""Run ``mavsim`` as a subprocess under a memory limit and a timeout, and measure it.

Used by the hostile-input corpus: every run gets a fresh, empty working folder (so
anything written shows up), its own HOME and caches, ``RLIMIT_AS`` set with
:func:`resource.setrlimit` in the child before the command runs, and a wall-clock timeout
after which the whole process group is killed.

Two ways to start the child. :func:`run_mavsim` starts a new interpreter (``python -c``,
then ``python -m mavsim``): the real entry point, start to exit. :class:`Launcher` keeps
one interpreter that has imported :mod:`mavsim.cli` (what every command imports first,
light: ``tests/cli/test_cli_main.py``) and the libraries the commands import when they
need them (:data:`PRELOAD`), and forks a child per run, which sets its session, folder,
streams, environment and memory limit, then runs the entry point's
:func:`mavsim.cli.main` and exits as the interpreter would (streams flushed, code
returned). A fork costs milliseconds where a new interpreter costs about 0.15 CPU-s and
each child importing osmnx on its own about 0.9 CPU-s, so the corpus forks and keeps a
few cases on the real interpreter.

A forked child shares the preloaded modules' pages with its parent and counts them as
its own: its peak resident memory includes those it touches (150 to 220 MiB measured), an
upper bound of what a new interpreter that imports only what its command needs reaches,
so :data:`MAX_RSS_BYTES` bounds it at least as tightly as before; and its address-space
limit is raised by what the preloaded modules map, so its room for its own allocations is
that of a child of the light interpreter.
"""

from __future__ import annotations

import contextlib
import json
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
#: What :class:`Launcher` imports before it forks: the libraries and mavsim's modules that
#: the commands import lazily, when they need them (numerics, street graphs, tables,
#: figures, OpenStreetMap; each command and what it calls). mavsim's modules read their
#: environment when called, not when imported, so a child forked after importing them
#: runs as one that imports them itself; the cases on the real interpreter, and
#: ``test_a_forked_child_ends_as_a_new_interpreter_does``, keep the imports of a command
#: in the test.
PRELOAD = (
    "numpy",
    "scipy.optimize",
    "scipy.sparse.csgraph",
    "scipy.special",
    "scipy.stats",
    "networkx",
    "simpy",
    "yaml",
    "pandas",
    "pyarrow",
    "pyarrow.parquet",
    "matplotlib.animation",
    "matplotlib.backends.backend_agg",
    "matplotlib.figure",
    "osmnx",
    *(
        f"mavsim.cli.{command}"
        for command in (
            "paper",
            "plan",
            "plot",
            "replay",
            "report",
            "run",
            "show",
            "sweep",
            "theory",
            "validate",
            "view",
        )
    ),
    "mavsim.api",
    "mavsim.feasibility",
    "mavsim.models.registry",
    "mavsim.paper",
    "mavsim.plan",
    "mavsim.plot",
    "mavsim.replay",
    "mavsim.sim.prepare",
    "mavsim.terrain.csgraph",
    "mavsim.terrain.graphml",
    "mavsim.terrain.grid",
    "mavsim.terrain.landmarks",
    "mavsim.terrain.legacy",
    "mavsim.terrain.osm",
    "mavsim.theory",
    "mavsim.theory_beyond",
    "mavsim.viewer",
)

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


def _base_env() -> dict[str, str]:
    """The environment of every child: this one without mavsim's and pytest's variables,
    one thread per numerical library, no proxy for the loopback, wide lines."""
    full_env = {
        k: v for k, v in os.environ.items() if not k.startswith(("MAVSIM_", "PYTEST", "COV"))
    }
    full_env.update(
        OPENBLAS_NUM_THREADS="1",
        OMP_NUM_THREADS="1",
        MKL_NUM_THREADS="1",
        NO_PROXY="127.0.0.1,localhost",
        PYTHONDONTWRITEBYTECODE="1",
        COLUMNS="200",
    )
    return full_env


def _prepare(workdir: Path, env: Mapping[str, str] | None) -> tuple[Path, dict[str, str]]:
    """Make the run's empty working folder and HOME; return it and the run's environment."""
    cwd = workdir / "cwd"
    home = workdir / "home"
    cwd.mkdir(parents=True)
    home.mkdir()
    full_env = _base_env()
    full_env.update(
        HOME=str(home),
        XDG_CACHE_HOME=str(home / "cache"),
        MPLCONFIGDIR=str(home / "mpl"),
        MAVSIM_CACHE_DIR=str(home / "osmnx"),
    )
    full_env.update(env or {})
    return cwd, full_env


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
    cwd, full_env = _prepare(workdir, env)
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


#: The forking interpreter of :class:`Launcher`: one request (a JSON line) at a time on
#: stdin; it answers the child's pid at once and, once the child has ended, its exit status
#: and resource usage.
_SERVER = r"""
import importlib, json, os, resource, sys, traceback
import mavsim.cli

def mapped_bytes():
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")

light = mapped_bytes()
for name in json.loads(sys.argv[1]):
    importlib.import_module(name)
preloaded = mapped_bytes() - light

def child(req):
    os.setsid()  # its own process group: a timeout kills it and whatever it started
    os.chdir(req["cwd"])
    null = os.open(os.devnull, os.O_RDONLY)
    out = os.open(req["stdout"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    err = os.open(req["stderr"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    for fd, target in ((null, 0), (out, 1), (err, 2)):
        os.dup2(fd, target)
        os.close(fd)
    os.environ.clear()
    os.environ.update(req["env"])
    limit = req["memory"] + preloaded
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    sys.argv = ["mavsim", *req["argv"]]
    try:
        code = mavsim.cli.main()
    except SystemExit as exc:  # argparse's refusals, as the interpreter turns them
        code = exc.code
        if code is not None and not isinstance(code, int):
            print(code, file=sys.stderr)
            code = 1
    except BaseException:  # what the interpreter would print, uncaught
        traceback.print_exc()
        code = 1
    # the interpreter's exit: flush the streams; a failure is printed and exits 120
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except BaseException:
            traceback.print_exc()
            code = 120
    os._exit(code or 0)

for line in sys.stdin:
    req = json.loads(line)
    sys.stdout.flush()
    pid = os.fork()
    if pid == 0:
        try:
            child(req)
        finally:
            os._exit(121)  # never back into this loop
    print(pid, flush=True)
    _, status, usage = os.wait4(pid, 0)
    print(json.dumps([os.waitstatus_to_exitcode(status), usage.ru_utime + usage.ru_stime,
                      usage.ru_maxrss]), flush=True)
"""


class Launcher:
    """One interpreter with :mod:`mavsim.cli` and `preload` imported that forks a child per
    run.

    Use as a context manager; :meth:`run` takes the arguments of :func:`run_mavsim`.

    Parameters
    ----------
    home : Path
        A folder of the launcher alone (created): its HOME and caches, so that importing
        matplotlib writes its font cache there.
    preload : sequence of str
        Modules to import before forking (:data:`PRELOAD`).
    """

    def __init__(self, home: Path, preload: Sequence[str] = PRELOAD) -> None:
        home.mkdir(parents=True)
        env = _base_env()
        env.update(
            HOME=str(home), XDG_CACHE_HOME=str(home / "cache"), MPLCONFIGDIR=str(home / "mpl")
        )
        self.proc = subprocess.Popen(
            [sys.executable, "-c", _SERVER, json.dumps(list(preload))],
            cwd=home,
            env=env,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )

    def __enter__(self) -> Launcher:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """End the forking interpreter (it ends when its stdin closes)."""
        assert self.proc.stdin is not None
        self.proc.stdin.close()
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()

    def run(
        self,
        argv: Sequence[str],
        workdir: Path,
        *,
        env: Mapping[str, str] | None = None,
        stdout_path: str | None = None,
        timeout_s: float = TIMEOUT_S,
        memory_bytes: int = MEMORY_LIMIT_BYTES,
    ) -> Outcome:
        """Run ``mavsim ARGV`` in a forked child, as :func:`run_mavsim` does in a new
        interpreter, and report what it did."""
        cwd, full_env = _prepare(workdir, env)
        before = _listing(cwd)
        out_file = workdir / "stdout.txt"
        err_file = workdir / "stderr.txt"
        request = {
            "argv": list(argv),
            "cwd": str(cwd),
            "env": full_env,
            "stdout": stdout_path or str(out_file),
            "stderr": str(err_file),
            "memory": memory_bytes,
        }
        assert self.proc.stdin is not None
        assert self.proc.stdout is not None
        started = time.monotonic()
        self.proc.stdin.write(json.dumps(request) + "\n")
        self.proc.stdin.flush()
        pid = int(self.proc.stdout.readline())
        killed = threading.Event()

        def kill() -> None:
            killed.set()
            with contextlib.suppress(ProcessLookupError):
                os.killpg(pid, signal.SIGKILL)

        timer = threading.Timer(timeout_s, kill)
        timer.start()
        try:
            code, cpu_s, max_rss_kb = json.loads(self.proc.stdout.readline())
        finally:
            timer.cancel()
        wall_s = time.monotonic() - started
        return Outcome(
            code=None if killed.is_set() else code,
            stdout="" if stdout_path else out_file.read_text(errors="replace"),
            stderr=err_file.read_text(errors="replace"),
            wall_s=wall_s,
            cpu_s=cpu_s,
            max_rss_bytes=max_rss_kb * 1024,  # kilobytes on Linux
            written=tuple(sorted(_listing(cwd) - before)),
        )
