"""Fuzzing ``mavsim validate`` with mutated bundled scenarios.

Whatever the bytes, validation answers "FILE: OK" (exit 0) or one ``FILE...`` line per
problem (exit 2), and never a traceback.
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import yaml
from conftest import REPO, SCENARIOS
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mavsim.cli import main
from mavsim.scenario import schema

BUNDLED = sorted(SCENARIOS.glob("*.yaml"))
KEY_NAMES = sorted({k.rsplit(".", 1)[-1] for k in schema()} | {"sweep", "terrain", "x"})

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-3, max_value=30),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.sampled_from(["grid", "osm", "legacy", "graphml", "tour", "explicit", "ids", "random"]),
    # path-like strings for terrain.file: odd, absent, too long, with NUL, a device
    st.sampled_from(["", ".", "/", "..", "~", "a\0b", "x" * 5000, "/dev/zero", "m.osm"]),
)
values = st.one_of(
    scalars,
    st.lists(scalars, max_size=5),
    st.dictionaries(st.sampled_from(KEY_NAMES), scalars, max_size=3),
)


def _paths(data: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path to a value in a nested dict/list document."""
    out = []
    if isinstance(data, dict):
        for k, v in data.items():
            out.append((*prefix, k))
            out.extend(_paths(v, (*prefix, k)))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out.append((*prefix, i))
            out.extend(_paths(v, (*prefix, i)))
    return out


def _mappings(data: Any, prefix: tuple = ()) -> list[tuple]:
    out = [prefix] if isinstance(data, dict) else []
    if isinstance(data, dict):
        for k, v in data.items():
            out.extend(_mappings(v, (*prefix, k)))
    return out


def _parent(data: Any, path: tuple) -> Any:
    for part in path[:-1]:
        data = data[part]
    return data


@st.composite
def mutated(draw: st.DrawFn) -> tuple[str, bytes]:
    """(mutation kind, file content) derived from one bundled scenario."""
    raw = draw(st.sampled_from(BUNDLED)).read_bytes()
    kind = draw(
        st.sampled_from(["delete", "retype", "add", "duplicate", "truncate", "splice", "random"])
    )
    if kind in ("delete", "retype", "add"):
        data = yaml.safe_load(raw)
        for _ in range(draw(st.integers(1, 3))):
            if kind == "add":
                where = draw(st.sampled_from(_mappings(data)))
                target = data
                for part in where:
                    target = target[part]
                target[draw(st.sampled_from(KEY_NAMES))] = draw(values)
                continue
            paths = _paths(data)
            if not paths:
                break
            path = draw(st.sampled_from(paths))
            parent = _parent(data, path)
            if kind == "delete":
                del parent[path[-1]]
            else:
                parent[path[-1]] = draw(values)
        style = draw(st.booleans())
        return kind, yaml.safe_dump(data, sort_keys=False, default_flow_style=style).encode()
    if kind == "duplicate":
        lines = raw.splitlines(keepends=True)
        i = draw(st.integers(0, len(lines) - 1))
        lines.insert(draw(st.integers(0, len(lines))), lines[i])
        return kind, b"".join(lines)
    if kind == "truncate":
        return kind, raw[: draw(st.integers(0, len(raw)))]
    if kind == "splice":
        pos = draw(st.integers(0, len(raw)))
        cut = draw(st.integers(0, 8))
        return kind, raw[:pos] + draw(st.binary(min_size=1, max_size=12)) + raw[pos + cut :]
    return kind, draw(st.binary(max_size=600))


def _validate_in_process(path: Path) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["validate", str(path)])
    return code, out.getvalue(), err.getvalue()


@settings(
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(mutated())
def test_validate_never_crashes(case):
    kind, content = case
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "mutant.yaml"
        path.write_bytes(content)
        code, out, err = _validate_in_process(path)
    assert code in (0, 2), (kind, content, out, err)
    assert "Traceback" not in err
    if code == 0:
        assert out == f"{path}: OK\n"
    else:
        lines = out.splitlines()
        assert lines, "exit 2 names at least one problem"
        # every problem line names the file, and the file's problems carry positions
        assert all(line.startswith(f"{path}") for line in lines), lines


@settings(max_examples=2, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(mutated(), min_size=15, max_size=15))
def test_validate_subprocess_never_crashes(cases):
    with tempfile.TemporaryDirectory() as tmp:
        files = []
        for i, (_, content) in enumerate(cases):
            path = Path(tmp) / f"m{i}.yaml"
            path.write_bytes(content)
            files.append(str(path))
        res = subprocess.run(
            [sys.executable, "-m", "mavsim", "validate", *files],
            capture_output=True,
            text=True,
            env={**os.environ, "PYTHONPATH": str(REPO)},
            timeout=300,
        )
    assert res.returncode in (0, 2), res.stderr
    assert "Traceback" not in res.stderr
    ok = res.stdout.count(": OK\n")
    assert (res.returncode == 0) == (ok == len(files))


@settings(max_examples=60, deadline=None)
@given(
    st.sampled_from(["osm", "graphml", "legacy"]),
    st.one_of(st.text(max_size=40), scalars),
)
def test_any_terrain_file_value_is_handled(kind, file):
    text = yaml.safe_dump({"terrain": {"kind": kind, "file": file}})
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "t.yaml"
        path.write_text(text, encoding="utf-8")
        code, out, err = _validate_in_process(path)
    assert code in (0, 2), (text, out, err)
    assert "Traceback" not in err
    assert out.startswith(str(path))
