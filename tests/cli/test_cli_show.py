"""``mavsim show``: text, JSON keys and values, --set, --terrain, --plot, bad input."""

from __future__ import annotations

import json
import re
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO, SCENARIOS, refusals_loading

from mavsim.cli import COMMANDS, main

FIXTURE = REPO / "tests" / "fixtures" / "blocks.osm"
REQUIRED = (
    "nodes",
    "edges",
    "landmarks",
    "landmark_edges",
    "extent_m",
    "mission_segments",
    "mission_length_m",
)


@pytest.fixture
def scenario(tmp_path: Path) -> Path:
    path = tmp_path / "g.yaml"
    path.write_text(
        "name: g\n"
        "terrain: {kind: grid, rows: 6, cols: 8, spacing_m: 50}\n"
        "landmarks: {select: all}\n"
        "mission: {kind: path, segments: 4}\n"
        "run: {seed: 7}\n"
    )
    return path


def show_json(capsys: pytest.CaptureFixture[str], *args: str) -> dict:
    assert main(["show", *args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_show_is_registered() -> None:
    assert "show" in COMMANDS


def test_json_keys_and_values(scenario: Path, capsys: pytest.CaptureFixture[str]) -> None:
    facts = show_json(capsys, str(scenario))
    assert set(REQUIRED) <= set(facts)
    assert facts["nodes"] == 48
    assert facts["edges"] == 6 * 7 + 8 * 5
    assert facts["landmarks"] == 48
    assert facts["landmark_edges"] == 82
    assert facts["extent_m"] == [350.0, 250.0]
    assert facts["mission_segments"] == 4
    assert facts["mission_length_m"] == pytest.approx(200.0)
    assert len(facts["mission_waypoints"]) == 5
    # 4 corners of degree 2, 2 * (6 + 4) border nodes of degree 3, 6 * 4 inner of degree 4
    assert facts["landmark_degrees"] == {"2": 4, "3": 20, "4": 24}
    assert facts["street_degrees"] == facts["landmark_degrees"]
    assert len(facts["terrain_hash"]) == 64


def test_set_and_reproducibility(scenario: Path, capsys: pytest.CaptureFixture[str]) -> None:
    a = show_json(capsys, str(scenario), "--set", "mission.segments=9")
    b = show_json(capsys, str(scenario), "--set", "mission.segments=9")
    assert a == b
    assert a["mission_segments"] == 9
    c = show_json(capsys, str(scenario), "--set", "mission.segments=9", "--set", "run.seed=8")
    assert c["mission_waypoints"] != a["mission_waypoints"]


def test_terrain_replacement_and_notes(scenario: Path, capsys: pytest.CaptureFixture[str]) -> None:
    facts = show_json(
        capsys,
        str(scenario),
        "--terrain",
        str(FIXTURE),
        "--set",
        "landmarks.select=intersections",
        "--set",
        "mission.segments=2",
    )
    assert facts["nodes"] == 16
    assert facts["edges"] == 24
    assert facts["terrain"] == "blocks"
    assert any("outside the largest component" in n for n in facts["notes"])


def test_terrain_from_graphml_and_legacy_folder(
    scenario: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from mavsim.scenario import TerrainSpec
    from mavsim.terrain import load_terrain, save_graphml

    saved = tmp_path / "blocks.graphml"
    save_graphml(load_terrain(TerrainSpec(kind="osm", file=str(FIXTURE))), saved)
    facts = show_json(
        capsys, str(scenario), "--terrain", str(saved), "--set", "mission.segments=2"
    )
    assert (facts["nodes"], facts["edges"]) == (16, 24)
    legacy = tmp_path / "tiny"
    legacy.mkdir()
    (legacy / "vertices.txt").write_text("ln1n 0 0\nn2n 2.5 0\nln3n 2.5 2.5\n")
    (legacy / "edges.txt").write_text("n1n n2n 100\nn2n n3n 40\n")
    facts = show_json(
        capsys,
        str(scenario),
        "--terrain",
        str(legacy),
        "--set",
        "landmarks.select=file",
        "--set",
        "mission.segments=1",
    )
    assert facts["landmarks"] == 2
    assert facts["extent_m"] == pytest.approx([100.0, 40.0])
    assert facts["mission_length_m"] == pytest.approx(float(np.hypot(100.0, 40.0)))


def test_text_output(scenario: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["show", str(scenario)]) == 0
    out = capsys.readouterr().out
    assert re.search(r"^nodes +48$", out, re.M)
    assert re.search(r"^extent +350 m x 250 m$", out, re.M)
    assert "path, 4 segments, 200 m" in out


def test_text_columns_are_aligned(scenario: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Every value starts in the same column, the degree lines too (they did not)."""
    assert main(["show", str(scenario)]) == 0
    lines = capsys.readouterr().out.splitlines()
    first = lines[0]
    column = len(first) - len(first.removeprefix("scenario").lstrip())
    assert column > len("degrees (landmark graph)")
    for line in lines:
        assert line[column - 1] == " ", line
        assert line[column] != " ", line
    assert any(line.startswith("degrees (landmark graph)") for line in lines)


def test_plot_writes_a_png(
    scenario: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "plan.png"
    facts = show_json(capsys, str(scenario), "--plot", str(out))
    assert facts["plot"] == str(out)
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])
    assert width > 300
    assert height > 200
    import matplotlib.image as mpimg

    pixels = mpimg.imread(out)
    assert pixels.shape[:2] == (height, width)
    assert pixels[..., :3].std() > 0.05  # something is drawn


def test_plot_of_a_streets_tour(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "java.yaml"
    path.write_text(
        "model: mavsim-java\nterrain: {kind: grid, rows: 5, cols: 5}\nrun: {seed: 3}\n"
    )
    out = tmp_path / "tour.png"
    facts = show_json(capsys, str(path), "--plot", str(out))
    assert facts["mission_kind"] == "tour"
    assert facts["flight"] == "streets"
    assert facts["mission_segments"] == facts["landmarks"] - 1
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_too_many_segments_is_bad_input(
    scenario: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["show", str(scenario), "--set", "mission.segments=30"]) == 2
    err = capsys.readouterr().err
    assert "mission.segments" in err
    assert "at most 12" in err
    assert "Traceback" not in err


def test_bad_plot_extension(
    scenario: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["show", str(scenario), "--plot", str(tmp_path / "plan.bmpx")]) == 2
    assert "plan.bmpx" in capsys.readouterr().err


def test_unwritable_plot_is_bad_input(scenario: Path, capsys: pytest.CaptureFixture[str]) -> None:
    blocker = scenario.parent / "file"
    blocker.write_text("not a folder")
    assert main(["show", str(scenario), "--plot", str(blocker / "plan.png")]) == 2
    err = capsys.readouterr().err
    assert "cannot write" in err
    assert "Traceback" not in err


def test_missing_scenario_is_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["show", str(tmp_path / "absent.yaml")]) == 2
    assert "absent.yaml" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["grid10.yaml", "java-grid10.yaml"])
def test_bundled_grid_scenarios(name: str) -> None:
    path = SCENARIOS / name
    if not path.exists():
        pytest.skip(reason=f"{path} is not in this checkout")
    proc = subprocess.run(
        [sys.executable, "-m", "mavsim", "show", str(path), "--json"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    facts = json.loads(proc.stdout)
    assert facts["nodes"] == 100
    assert facts["edges"] == 180
    assert facts["extent_m"] == [900.0, 900.0]


def test_a_bad_image_path_is_refused_before_matplotlib_loads(
    scenario: Path, tmp_path: Path
) -> None:
    """show --plot, plan --plot and plot -o check the image's format and folder first."""
    (tmp_path / "file").write_text("")
    under_file = str(tmp_path / "file" / "x.png")
    plan = ["plan", "--target", "0.9", "--p", "0.1", "--q", "0.1", "--k", "3"]
    refusals = [
        (["show", str(scenario), "--plot", "out.bmp"], "--plot"),
        (["show", str(scenario), "--plot", under_file], "--plot"),
        ([*plan, "--plot", "out.bmp"], "--plot"),
        (["plot", "--kind", "gain", "-o", under_file], "--out"),
    ]
    argvs = [argv for argv, _ in refusals]
    got = refusals_loading(argvs, ("matplotlib",), tmp_path)
    for (argv, culprit), (code, err, loaded) in zip(refusals, got, strict=True):
        assert code == 2, (argv, err)
        assert culprit in err, (argv, err)
        assert loaded == [], f"{' '.join(argv[:2])} loaded {loaded} before refusing: {err}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "g.yaml"]
