"""``mavsim validate``: one line per file, every problem on its own line, exit code 2."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import REPO, SCENARIOS

from mavsim.cli import COMMANDS, main

BUNDLED = sorted(SCENARIOS.glob("*.yaml"))


def write(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def run(capsys, *argv: str) -> tuple[int, list[str], str]:
    code = main(["validate", *argv])
    out, err = capsys.readouterr()
    return code, out.splitlines(), err


def test_validate_is_registered():
    assert "validate" in COMMANDS


def test_bundled_scenarios_are_ok(capsys):
    code, lines, err = run(capsys, *map(str, BUNDLED))
    assert code == 0
    assert lines == [f"{p}: OK" for p in BUNDLED]
    assert err == ""


def test_problems_one_per_line_and_exit_2(capsys, tmp_path):
    bad = write(tmp_path, "swarm:\n  size: 0\n  sise: 3\nerrors: {recognition: 2}\n")
    good = SCENARIOS / "grid10.yaml"
    code, lines, err = run(capsys, str(good), str(bad))
    assert code == 2
    assert lines == [
        f"{good}: OK",
        f"{bad}:2:9: swarm.size: 0 is out of range; allowed: an integer in [1, 100000]",
        f"{bad}:3:3: swarm.sise: unknown key 'sise'; did you mean swarm.size?",
        f"{bad}:4:23: errors.recognition: 2 is out of range; allowed: a number in [0, 1]",
    ]
    assert "1 of 2 files has problems" in err
    assert "Traceback" not in err


def test_missing_file_and_folder(capsys, tmp_path):
    code, lines, _ = run(capsys, str(tmp_path / "none.yaml"), str(tmp_path))
    assert code == 2
    assert lines == [
        f"{tmp_path / 'none.yaml'}: no such file",
        f"{tmp_path}: is a folder, not a scenario file; give a .yaml file",
    ]


def test_set_applies_to_every_file(capsys):
    files = [str(SCENARIOS / "grid10.yaml"), str(SCENARIOS / "grid25.yaml")]
    code, lines, _ = run(capsys, *files, "--set", "swarm.size=0")
    assert code == 2
    want = "--set: swarm.size: 0 is out of range; allowed: an integer in [1, 100000]"
    assert lines == [want] * 2
    code, lines, _ = run(capsys, *files, "--set", "swarm.size=9", "--set", "errors.advice=0.3")
    assert code == 0


def test_mission_too_long_for_the_landmark_graph(capsys, tmp_path):
    path = write(tmp_path, "terrain: {rows: 4, cols: 4}\nmission:\n  kind: path\n  segments: 7\n")
    code, lines, _ = run(capsys, str(path))
    assert code == 2
    (line,) = lines
    assert line.startswith(f"{path}:4:13: mission.segments: 7 segments asked")
    assert "at most 6" in line
    code, lines, _ = run(capsys, str(path), "--no-mission-check")
    assert code == 0


def test_terrain_option(capsys, tmp_path):
    folder = tmp_path / "tiny"
    folder.mkdir()
    (folder / "vertices.txt").write_text("ln0n 0 0\nn1n 1 0\nln2n 2 0\nln3n 2 1\n")
    (folder / "edges.txt").write_text("n0n n1n 100\nn1n n2n 100\nn2n n3n 100\n")
    scen = str(SCENARIOS / "java-grid10.yaml")
    code, lines, _ = run(capsys, scen, "--terrain", str(folder))
    assert code == 0, lines
    code, lines, _ = run(capsys, scen, "--terrain", str(tmp_path / "x.csv"))
    assert code == 2
    assert lines == [f"--terrain {tmp_path / 'x.csv'}: no such file or folder"]


def test_unsafe_tag_is_not_executed(capsys, tmp_path):
    marker = tmp_path / "pwned"
    path = write(tmp_path, f"name: !!python/object/apply:os.system ['touch {marker}']\n")
    code, lines, _ = run(capsys, str(path))
    assert code == 2
    assert lines[0].startswith(f"{path}:1:7: name: unsafe YAML tag !!python/object/apply")
    assert not marker.exists()


@pytest.mark.parametrize(
    "content",
    [
        os.urandom(64) + b"\xff\xfe",
        b"\x00\x01\x02",
        b"[" * 20000,
        b"a: " + b"9" * 100000,
        b"swarm: {size: 1e99999}",
        b"- " * 3000 + b"x",
    ],
    ids=["random", "nul", "deep", "huge-int", "huge-float", "deep-list"],
)
def test_hostile_bytes_give_exit_2_without_traceback(capsys, tmp_path, content):
    path = tmp_path / "evil.yaml"
    path.write_bytes(content)
    code, lines, err = run(capsys, str(path))
    assert code == 2
    assert lines
    assert all(line.startswith(str(path)) for line in lines)
    assert "Traceback" not in err


def test_usage_errors_exit_2(capsys):
    with pytest.raises(SystemExit) as info:
        main(["validate"])
    assert info.value.code == 2
    assert "the following arguments are required: FILE" in capsys.readouterr().err


def test_subprocess_entry_point(tmp_path):
    bad = write(tmp_path, "swarm: {size: -1}\n")
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    ok = subprocess.run(
        [sys.executable, "-m", "mavsim", "validate", *map(str, BUNDLED)],
        capture_output=True,
        text=True,
        env=env,
        cwd=REPO,
        timeout=120,
    )
    assert ok.returncode == 0, ok.stderr
    assert ok.stdout.count(": OK") == len(BUNDLED)
    res = subprocess.run(
        [sys.executable, "-m", "mavsim", "validate", str(bad)],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert res.returncode == 2
    assert res.stdout == (
        f"{bad}:1:15: swarm.size: -1 is out of range; allowed: an integer in [1, 100000]\n"
    )
    assert "Traceback" not in res.stderr


def test_local_osm_file_is_loaded_to_check_the_mission(capsys, tmp_path):
    osm = REPO / "tests" / "fixtures" / "blocks.osm"  # the terrain tests' XML fixture
    path = write(
        tmp_path,
        f"terrain: {{kind: osm, file: {osm}}}\nlandmarks: {{select: intersections}}\n"
        "mission:\n  segments: 50\n",
    )
    code, lines, _ = run(capsys, str(path))
    assert code == 2
    (line,) = lines
    assert line.startswith(f"{path}:4:13: mission.segments: 50 segments asked")
    code, lines, _ = run(capsys, str(path), "--set", "mission.segments=2")
    assert (code, lines) == (0, [f"{path}: OK"])
