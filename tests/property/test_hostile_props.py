"""Property: mutated scenarios, terrains and command lines never crash mavsim.

A hypothesis strategy takes a valid scenario, a valid terrain file or a valid command line
and replaces one value with a hostile one (huge, negative, NaN, the wrong type, a path to
a device). Whatever comes out, the entry point answers with exit code 0 or 2, no
traceback, no internal error, in bounded time, and without running out of memory: the
address space is capped (``RLIMIT_AS``) while the command runs, so an allocation that the
bounds failed to refuse shows up as "out of memory" and fails the property.

Values that are valid but merely expensive (a swarm of 50,000 MAVs for a thousand
replications) are not drawn: they are slow by design, not hostile.
"""

from __future__ import annotations

import contextlib
import io
import re
import resource
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mavsim.cli import main

#: Room for a command's own allocations above what the test process already maps.
HEADROOM_BYTES = 1536 * 2**20
#: Wall time of one command (s).
MAX_S = 30.0

BASE = {
    "terrain": {"kind": "grid", "rows": 3, "cols": 3},
    "swarm": {"size": 3},
    "mission": {"segments": 2},
    "run": {"replications": 2},
}

#: Keys a mutation may set, with the section they live in.
KEYS = [
    "terrain.rows",
    "terrain.cols",
    "terrain.spacing_m",
    "terrain.kind",
    "terrain.file",
    "swarm.size",
    "swarm.speed_mps",
    "errors.recognition",
    "errors.advice",
    "run.seed",
    "run.replications",
    "mission.segments",
    "mission.kind",
    "landmarks.select",
    "landmarks.fraction",
    "radio.loss",
    "sweep.swarm.size",
    "sweep.errors.recognition",
]

hostile_numbers = st.sampled_from(
    [
        0,
        -1,
        1,
        2,
        10**9,
        10**12,
        2**63,
        2**63 - 1,
        -(2**63),
        10**400,
        1e-300,
        1e300,
        float("nan"),
        float("inf"),
        -float("inf"),
        0.5,
        1.5,
    ]
)
hostile_text = st.sampled_from(
    [
        "",
        "abc",
        "1-100000000",
        "0-1:1e-9",
        "1-1000000000000",
        "0-inf",
        "nan",
        "/dev/zero",
        "/proc/self/mem",
        ".",
        "/",
        "a\x00b",
        "x" * 3000,
        "grid",
        "osm",
        "graphml",
        "legacy",
        "{size: 3}",
        "[1, 2, 3]",
    ]
)
hostile_values = st.one_of(
    hostile_numbers,
    hostile_text,
    st.none(),
    st.booleans(),
    st.lists(hostile_numbers, max_size=3),
    st.dictionaries(st.sampled_from(["size", "rows", "x"]), hostile_numbers, max_size=2),
)


@contextlib.contextmanager
def _capped_memory() -> Iterator[None]:
    """Cap the address space of this process for the duration (soft limit only)."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    status = Path("/proc/self/status").read_text()
    vm_kb = int(re.search(r"VmSize:\s+(\d+)", status).group(1))  # type: ignore[union-attr]
    cap = vm_kb * 1024 + HEADROOM_BYTES
    if hard != resource.RLIM_INFINITY:
        cap = min(cap, hard)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def _mavsim(argv: list[str]) -> tuple[int, str, str, float]:
    out, err = io.StringIO(), io.StringIO()
    started = time.monotonic()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), _capped_memory():
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse
            code = int(exc.code or 0)
    return code, out.getvalue(), err.getvalue(), time.monotonic() - started


def _assert_sound(argv: list[str], code: int, out: str, err: str, wall_s: float) -> None:
    shown = f"mavsim {' '.join(argv)[:300]}\nstdout: {out[-500:]}\nstderr: {err[-800:]}"
    assert code in (0, 2), shown
    assert "Traceback" not in err, shown
    assert "internal error" not in err, shown
    assert "out of memory" not in err, shown
    assert wall_s < MAX_S, f"took {wall_s:.1f} s: {shown}"
    if code == 2 and argv[0] != "validate":
        # the error path: a "mavsim CMD: error:" line (a scenario may list several problems)
        assert f"mavsim {argv[0]}: error:" in err or "mavsim: error:" in err, shown


@pytest.fixture
def workdir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MAVSIM_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("MAVSIM_OSM_TIMEOUT_S", "2")
    monkeypatch.setenv("MAVSIM_OVERPASS_URL", "http://127.0.0.1:9/api")  # discard port
    monkeypatch.setenv("MAVSIM_NOMINATIM_URL", "http://127.0.0.1:9/")
    return tmp_path


def _set(doc: dict, dotted: str, value: object) -> dict:
    doc = yaml.safe_load(yaml.safe_dump(doc))
    if dotted.startswith("sweep."):
        doc.setdefault("sweep", {})[dotted[len("sweep.") :]] = value
        return doc
    section, key = dotted.split(".")
    doc.setdefault(section, {})[key] = value
    return doc


_SETTINGS = settings(
    max_examples=30,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


@_SETTINGS
@given(
    mutations=st.lists(st.tuples(st.sampled_from(KEYS), hostile_values), min_size=1, max_size=2),
    command=st.sampled_from(["validate", "run"]),
)
def test_mutated_scenarios_never_crash(
    workdir: Path, mutations: list[tuple[str, object]], command: str
) -> None:
    doc = BASE
    for key, value in mutations:
        doc = _set(doc, key, value)
    path = workdir / "s.yaml"
    try:
        path.write_text(yaml.safe_dump(doc, allow_unicode=True))
    except (ValueError, yaml.YAMLError):  # a NUL in a path: YAML cannot write it
        return
    argv = [command, str(path)]
    if command == "run":
        argv += ["-q", "--out", str(workdir / "out")]
    _assert_sound(argv, *_mavsim(argv))


def _graphml_text() -> str:
    import networkx as nx

    g = nx.Graph(mavsim_terrain=1, name="t", source="t", notes="[]", landmark_flags="[]")
    for i, n in enumerate("abcd"):
        g.add_node(n, x=float(100 * i), y=float(50 * (i % 2)), tags="{}")
    for u, v in ("ab", "bc", "cd"):
        g.add_edge(u, v, length_m=100.0)
    buf = io.BytesIO()
    nx.write_graphml(g, buf)
    return buf.getvalue().decode()


@_SETTINGS
@given(
    which=st.integers(min_value=0, max_value=40),
    value=st.one_of(hostile_numbers.map(repr), hostile_text),
    command=st.sampled_from(["validate", "run"]),
)
def test_mutated_terrains_never_crash(workdir: Path, which: int, value: str, command: str) -> None:
    text = _graphml_text()
    # replace the text of one <data> element of the file (node x/y/tags, edge length_m, ...)
    spots = list(re.finditer(r"(<data key=\"d\d+\">)([^<]*)(</data>)", text))
    spot = spots[which % len(spots)]
    safe = value.replace("&", "&amp;").replace("<", "&lt;").replace("\x00", "")
    mutated = text[: spot.start(2)] + safe + text[spot.end(2) :]
    terrain = workdir / "t.graphml"
    terrain.write_text(mutated)
    scenario = workdir / "s.yaml"
    scenario.write_text(yaml.safe_dump({**BASE, "mission": {"segments": 1}}))
    argv = [command, str(scenario), "--terrain", str(terrain)]
    if command == "run":
        argv += ["-q", "--out", str(workdir / "out")]
    _assert_sound(argv, *_mavsim(argv))


_OPTIONS = {
    "theory": ["--m", "--p", "--q", "--k", "--table"],
    "run": ["--seed", "-r", "--out", "--set", "--terrain", "--engine"],
    "sweep": [
        "--grid",
        "-r",
        "--max-replications",
        "--dask",
        "--dask-workers",
        "--workers",
        "--chunk-size",
        "--target-ci",
        "--out",
    ],
    "replay": ["--dpi", "--max-frames", "--fps", "--seed", "--replication", "-o"],
    "plan": ["--target", "--p", "--q", "--k", "--max-m", "--verify"],
}


@_SETTINGS
@given(
    command=st.sampled_from(sorted(_OPTIONS)),
    picks=st.lists(
        st.tuples(st.integers(0, 8), st.one_of(hostile_numbers.map(str), hostile_text)),
        min_size=1,
        max_size=2,
    ),
)
def test_mutated_command_lines_never_crash(
    workdir: Path, command: str, picks: list[tuple[int, str]]
) -> None:
    scenario = workdir / "s.yaml"
    scenario.write_text(yaml.safe_dump(BASE))
    argv = [command]
    if command != "theory" and command != "plan":
        argv.append(str(scenario))
    if command == "plan":
        argv += ["--target", "0.9", "--p", "0.1", "--q", "0.1", "--k", "2"]
    for index, value in picks:
        option = _OPTIONS[command][index % len(_OPTIONS[command])]
        if "\x00" in value:
            continue  # argv cannot hold a NUL
        argv += [option, value]
    if command == "sweep":
        # keep a valid sweep small and in this process; what is drawn still comes first
        argv += ["--workers", "1", "-r", "1", "-q"] if "--workers" not in argv else ["-q"]
    if command in ("run", "sweep") and "--out" not in argv:
        argv += ["--out", str(workdir / "out")]
    if command == "replay" and "-o" not in argv:
        argv += ["-o", str(workdir / "r.gif"), "--max-frames", "2", "--dpi", "20"]
    _assert_sound(argv, *_mavsim(argv))
