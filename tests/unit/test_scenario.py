"""Scenario files: loading, defaults, the mavsim-java preset, overrides, and bad input.

Every bad-input case checks the problem's file, line, column, dotted key and what the
message says is allowed.
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

import pytest
import yaml
from conftest import REPO, SCENARIOS

from mavsim.errors import OVERRIDE_FILE, InputError, Problem, ScenarioError
from mavsim.feasibility import check_mission_feasible
from mavsim.scenario import (
    JAVA_PRESET,
    Scenario,
    infer_terrain_spec,
    is_local_terrain,
    load_scenario,
    replace_dotted,
    scenario_from_dict,
    scenario_hash,
    scenario_to_dict,
    schema,
    schema_markdown,
)

BUNDLED = sorted(SCENARIOS.glob("*.yaml"))


def write(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def problems_of(path: Path, overrides: tuple[str, ...] = (), terrain: str | None = None):
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, overrides, terrain)
    return info.value.problems


def one(problems: list[Problem], key: str) -> Problem:
    found = [p for p in problems if p.key == key]
    assert len(found) == 1, f"expected one problem at {key}, got {problems}"
    return found[0]


def at(problem: Problem, file: Path | str, line: int | None, col: int | None) -> None:
    assert (problem.file, problem.line, problem.col) == (str(file), line, col), problem


# ----------------------------------------------------------------------- valid files


def test_bundled_scenarios_exist():
    names = {p.stem for p in BUNDLED}
    assert {"grid10", "grid25", "carleton", "ipp", "unicamp", "java-grid10"} <= names


@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: p.stem)
def test_bundled_scenario_is_valid_and_described(path):
    s = load_scenario(path)
    assert s.name == path.stem
    assert len(s.description) > 80, "each bundled scenario says what it studies"
    assert s.source == str(path.resolve())
    if is_local_terrain(s.terrain):
        assert check_mission_feasible(s) == []


def test_osm_bundled_scenarios_use_the_original_extents():
    # README of the shared data: the original tool's lon/lat extents
    expected = {
        "carleton": (-75.732635, 45.351329, -75.661886, 45.441642),
        "ipp": (2.077910, 48.700143, 2.237991, 48.747366),
        "unicamp": (-47.230712, -22.869486, -47.047832, -22.750422),
    }
    for name, bbox in expected.items():
        s = load_scenario(SCENARIOS / f"{name}.yaml")
        assert s.terrain.kind == "osm"
        assert s.terrain.bbox == bbox


def test_grid10_is_the_papers_setting():
    s = load_scenario(SCENARIOS / "grid10.yaml")
    assert s.model == "paper"
    assert (s.terrain.kind, s.terrain.rows, s.terrain.cols, s.terrain.spacing_m) == (
        "grid",
        10,
        10,
        100.0,
    )
    assert s.mission.kind == "path"
    assert 200 <= s.run.replications <= 1000


def test_java_grid10_gets_the_preset():
    s = load_scenario(SCENARIOS / "java-grid10.yaml")
    assert s.model == "mavsim-java"
    assert (s.swarm.size, s.errors.recognition, s.errors.advice) == (5, 0.1, 0.1)
    assert (s.landmarks.select, s.landmarks.fraction, s.landmarks.per_replication) == (
        "random",
        0.25,
        True,
    )
    assert (s.mission.kind, s.mission.segments, s.mission.flight) == ("tour", None, "streets")
    assert s.decision.rule == "plurality"
    assert s.energy.model == "legacy_quadratic"


def test_minimal_file_takes_every_default(tmp_path):
    s = load_scenario(write(tmp_path, "swarm:\n  size: 7\n", "mini.yaml"))
    expected = dataclasses.replace(
        Scenario(), name="mini", swarm=dataclasses.replace(Scenario().swarm, size=7)
    )
    assert s == expected


def test_empty_mapping_and_empty_sections_are_all_defaults(tmp_path):
    a = load_scenario(write(tmp_path, "{}\n", "a.yaml"))
    b = load_scenario(write(tmp_path, "swarm:\nerrors:\n", "a.yaml"))
    assert a == b == dataclasses.replace(Scenario(), name="a")


def test_ints_are_accepted_for_floats_and_lists_for_tuples(tmp_path):
    s = load_scenario(
        write(
            tmp_path,
            "terrain: {kind: osm, bbox: [2, 48, 3, 49]}\nswarm: {speed_mps: 7}\n"
            "landmarks: {select: ids, ids: [12, n3n]}\n",
        )
    )
    assert s.swarm.speed_mps == 7.0
    assert isinstance(s.swarm.speed_mps, float)
    assert s.terrain.bbox == (2.0, 48.0, 3.0, 49.0)
    assert s.landmarks.ids == ("12", "n3n")  # YAML integers as node names


def test_dotted_keys_at_the_top_level(tmp_path):
    path = write(tmp_path, "swarm.size: 7\nerrors.advice: 0.3\nswarm.speed_mps: 0\n")
    p = one(problems_of(path), "swarm.speed_mps")
    at(p, path, 3, 18)
    s = load_scenario(write(tmp_path, "swarm.size: 7\nerrors.advice: 0.3\n"))
    assert (s.swarm.size, s.errors.advice) == (7, 0.3)


def test_null_where_optional(tmp_path):
    s = load_scenario(write(tmp_path, "swarm: {battery_j: 5000}\n"), ("swarm.battery_j=null",))
    assert s.swarm.battery_j is None


def test_name_defaults_to_file_stem_but_file_wins(tmp_path):
    assert load_scenario(write(tmp_path, "run: {seed: 1}\n", "my-run.yml")).name == "my-run"
    assert load_scenario(write(tmp_path, "name: x\n", "my-run.yml")).name == "x"


def test_yaml_anchors_and_merge_keys(tmp_path):
    text = "base: &b {size: 3}\n"
    probs = problems_of(write(tmp_path, text))
    assert one(probs, "base").message.startswith("unknown key 'base'")
    s = load_scenario(write(tmp_path, "swarm: &s {size: 3, speed_mps: 4}\nerrors: {}\n"))
    assert s.swarm.size == 3
    s = load_scenario(
        write(
            tmp_path,
            "errors: &e {recognition: 0.2, advice: 0.3}\nradio: {model: disk}\nswarm: {size: 4}\n",
        )
    )
    assert (s.errors.recognition, s.errors.advice) == (0.2, 0.3)


# ----------------------------------------------------------------------- wrong types


@pytest.mark.parametrize(
    ("text", "key", "col", "allowed"),
    [
        ("swarm:\n  size: 5.5\n", "swarm.size", 9, "allowed: an integer in [1, 100000]"),
        ("swarm:\n  size: five\n", "swarm.size", 9, "allowed: an integer in [1, 100000]"),
        ("swarm:\n  size: true\n", "swarm.size", 9, "allowed: an integer in [1, 100000]"),
        ("errors:\n  advice: yes\n", "errors.advice", 11, "allowed: a number in [0, 1]"),
        ("errors:\n  advice: '0.1'\n", "errors.advice", 11, "allowed: a number in [0, 1]"),
        ("mission:\n  per_replication: 1\n", "mission.per_replication", 20, "true or false"),
        ("swarm:\n  size: null\n", "swarm.size", 9, "allowed: an integer in [1, 100000]"),
        ("name:\n  [1, 2]\n", "name", 3, "allowed: a string"),
        ("terrain:\n  bbox: 3\n", "terrain.bbox", 9, "a list of 4 numbers or null"),
        ("landmarks:\n  ids: n1n\n", "landmarks.ids", 8, "a list of strings"),
        ("swarm: 5\n", "swarm", 8, "size, speed_mps"),
        ("faults:\n  blackouts: {start_s: 1}\n", "faults.blackouts", 14, "list of mappings"),
    ],
)
def test_wrong_type(tmp_path, text, key, col, allowed):
    path = write(tmp_path, text)
    p = one(problems_of(path), key)
    line = 2 if "\n  " in text else 1
    at(p, path, line, col)
    assert allowed in p.message


def test_bad_value_is_named_in_the_message(tmp_path):
    p = one(problems_of(write(tmp_path, "swarm: {speed_mps: fast}\n")), "swarm.speed_mps")
    assert "'fast'" in p.message
    assert "allowed: a number > 0" in p.message


def test_bbox_with_wrong_length(tmp_path):
    path = write(tmp_path, "terrain:\n  kind: osm\n  bbox: [1, 2, 3]\n")
    p = one(problems_of(path), "terrain.bbox")
    at(p, path, 3, 9)
    assert "3 values" in p.message
    assert "a list of 4 numbers" in p.message


def test_wrong_item_in_a_list_points_at_the_item(tmp_path):
    path = write(tmp_path, "terrain:\n  kind: osm\n  bbox: [1, 2, x, 4]\n")
    p = one(problems_of(path), "terrain.bbox[2]")
    at(p, path, 3, 16)
    assert "'x'" in p.message


# ----------------------------------------------------------------------- out of range


@pytest.mark.parametrize(
    ("text", "key", "col", "allowed"),
    [
        ("errors:\n  recognition: 1.5\n", "errors.recognition", 16, "in [0, 1]"),
        ("errors:\n  advice: -0.1\n", "errors.advice", 11, "in [0, 1]"),
        ("swarm:\n  size: 0\n", "swarm.size", 9, "in [1, 100000]"),
        ("swarm:\n  speed_mps: 0\n", "swarm.speed_mps", 14, "> 0"),
        ("swarm:\n  battery_j: -1\n", "swarm.battery_j", 14, "> 0"),
        ("landmarks:\n  fraction: 0\n", "landmarks.fraction", 13, "in (0, 1]"),
        ("run:\n  replications: 0\n", "run.replications", 17, "in [1, 1000000000]"),
        ("terrain:\n  rows: 100000\n", "terrain.rows", 9, "in [1, 1000]"),
        ("radio:\n  loss: 2\n", "radio.loss", 9, "in [0, 1]"),
        ("terrain:\n  spacing_m: -100\n", "terrain.spacing_m", 14, "> 0"),
    ],
)
def test_out_of_range(tmp_path, text, key, col, allowed):
    path = write(tmp_path, text)
    p = one(problems_of(path), key)
    at(p, path, 2, col)
    assert "out of range" in p.message
    assert allowed in p.message.split("allowed: ")[1]


def test_choice_not_allowed_lists_choices_and_suggests(tmp_path):
    path = write(tmp_path, "terrain:\n  kind: gird\n")
    p = one(problems_of(path), "terrain.kind")
    at(p, path, 2, 9)
    assert "did you mean grid?" in p.message
    assert "allowed: grid, osm, graphml, legacy" in p.message


def test_non_finite_and_huge_numbers(tmp_path):
    path = write(
        tmp_path,
        "swarm:\n  speed_mps: .inf\n  size: 1e999\nrun:\n  replications: " + "9" * 5000 + "\n",
    )
    probs = problems_of(path)
    at(one(probs, "swarm.speed_mps"), path, 2, 14)
    assert "not a finite number" in one(probs, "swarm.speed_mps").message
    assert "wrong type" in one(probs, "swarm.size").message
    big = one(probs, "run.replications")
    at(big, path, 5, 17)
    assert "cannot read the value" in big.message


def test_big_but_readable_integer_is_a_range_problem_not_a_crash(tmp_path):
    path = write(tmp_path, "swarm:\n  speed_mps: " + "9" * 400 + "\n")
    p = one(problems_of(path), "swarm.speed_mps")
    assert "too large" in p.message


# ----------------------------------------------------------------------- unknown keys


def test_unknown_key_in_section_suggests_the_close_key(tmp_path):
    path = write(tmp_path, "swarm:\n  size: 3\n  sise: 4\n")
    p = one(problems_of(path), "swarm.sise")
    at(p, path, 3, 3)
    assert p.message == "unknown key 'sise'; did you mean swarm.size?"


def test_unknown_top_level_key_found_in_another_section(tmp_path):
    path = write(tmp_path, "name: x\nsize: 7\n")
    p = one(problems_of(path), "size")
    at(p, path, 2, 1)
    assert "did you mean swarm.size?" in p.message


def test_unknown_key_in_wrong_section(tmp_path):
    path = write(tmp_path, "swarm:\n  recognition: 0.2\n")
    p = one(problems_of(path), "swarm.recognition")
    assert "did you mean errors.recognition?" in p.message


def test_misspelled_section(tmp_path):
    path = write(tmp_path, "swarms:\n  size: 3\n")
    p = one(problems_of(path), "swarms")
    at(p, path, 1, 1)
    assert "did you mean swarm?" in p.message


def test_unknown_key_without_close_match_lists_allowed(tmp_path):
    path = write(tmp_path, "energy:\n  zzzzzz: 1\n")
    p = one(problems_of(path), "energy.zzzzzz")
    assert "allowed: model" in p.message


def test_unknown_key_in_a_blackout(tmp_path):
    path = write(tmp_path, "faults:\n  blackouts:\n    - {start_s: 1, end: 3}\n")
    p = one(problems_of(path), "faults.blackouts[0].end")
    at(p, path, 3, 20)
    assert "did you mean faults.blackouts[0].end_s?" in p.message


# ----------------------------------------------------------------------- the file itself


def test_yaml_syntax_error_has_its_position(tmp_path):
    path = write(tmp_path, "swarm:\n  size: 3\n  speed_mps: [1, 2\nerrors: {}\n")
    probs = problems_of(path)
    assert len(probs) == 1
    p = probs[0]
    assert p.file == str(path)
    assert (p.line, p.col) == (4, 7)
    assert p.message.startswith("YAML syntax error")


def test_yaml_bad_indentation(tmp_path):
    path = write(tmp_path, "swarm:\n  size: 3\n speed_mps: 2\n")
    (p,) = problems_of(path)
    assert (p.line, p.col) == (3, 2)
    assert "YAML syntax error" in p.message


def test_two_documents_are_a_syntax_problem(tmp_path):
    path = write(tmp_path, "swarm: {size: 3}\n---\nswarm: {size: 4}\n")
    (p,) = problems_of(path)
    assert p.line == 2
    assert "single document" in p.message


def test_missing_file(tmp_path):
    path = tmp_path / "nope.yaml"
    (p,) = problems_of(path)
    at(p, path, None, None)
    assert p.message == "no such file"


def test_directory_given_as_file(tmp_path):
    (p,) = problems_of(tmp_path)
    assert p.file == str(tmp_path)
    assert "is a folder" in p.message


def test_unreadable_file(tmp_path):
    path = write(tmp_path, "swarm: {size: 3}\n")
    path.chmod(0)
    try:
        if path.open("rb"):  # root can read anything: nothing to test then
            pytest.skip(reason="running as a user who can read a mode-000 file")
    except PermissionError:
        (p,) = problems_of(path)
        assert "permission denied" in p.message
    finally:
        path.chmod(0o644)


@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment\n", "---\n"])
def test_empty_file(tmp_path, text):
    path = write(tmp_path, text)
    (p,) = problems_of(path)
    at(p, path, None, None)
    assert "the file is empty" in p.message


@pytest.mark.parametrize(
    ("text", "shown"), [("- swarm\n- errors\n", "a list"), ("42\n", "42"), ("hello\n", "hello")]
)
def test_top_level_not_a_mapping(tmp_path, text, shown):
    path = write(tmp_path, text)
    (p,) = problems_of(path)
    at(p, path, 1, 1)
    assert "top level must be a mapping" in p.message
    assert shown in p.message


@pytest.mark.parametrize(
    ("text", "key", "col", "tag"),
    [
        (
            "swarm:\n  size: !!python/object/apply:os.system ['touch {marker}']\n",
            "swarm.size",
            9,
            "!!python/object/apply:os.system",
        ),
        ("name: !!python/name:os.system\n", "name", 7, "!!python/name:os.system"),
        (
            "errors: !!python/object:collections.OrderedDict {recognition: 0.1}\n",
            "errors",
            9,
            "!!python/object:collections.OrderedDict",
        ),
        ("swarm:\n  size: !!python/tuple [1]\n", "swarm.size", 9, "!!python/tuple"),
    ],
)
def test_unsafe_tags_are_reported_never_constructed(tmp_path, text, key, col, tag):
    marker = tmp_path / "pwned"
    path = write(tmp_path, text.replace("{marker}", str(marker)))
    p = one(problems_of(path), key)
    line = 2 if text.startswith("swarm:\n") else 1
    at(p, path, line, col)
    assert f"unsafe YAML tag {tag}" in p.message
    assert not marker.exists()


def test_custom_tag_is_unsupported(tmp_path):
    path = write(tmp_path, "swarm:\n  size: !int 3\n")
    p = one(problems_of(path), "swarm.size")
    at(p, path, 2, 9)
    assert "unsupported YAML tag !int" in p.message


def test_bad_tag_and_other_problems_reported_together(tmp_path):
    path = write(tmp_path, "name: !!python/name:os.system\nswarm: {size: 0}\n")
    probs = problems_of(path)
    assert {p.key for p in probs} == {"name", "swarm.size"}


def test_non_utf8_bytes(tmp_path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes("name: ok\ndescription: caf\xe9\n".encode("latin-1"))
    (p,) = problems_of(path)
    at(p, path, 2, 17)
    assert "not UTF-8" in p.message
    assert "0xe9" in p.message


def test_utf8_bom_and_non_ascii_text_are_fine(tmp_path):
    path = tmp_path / "bom.yaml"
    path.write_bytes("\ufeffdescription: Campinas, São Paulo\n".encode())
    assert load_scenario(path).description == "Campinas, São Paulo"


def test_control_character_is_reported_with_position(tmp_path):
    path = write(tmp_path, "name: a\x07b\n")
    (p,) = problems_of(path)
    at(p, path, 1, 8)
    assert "unacceptable character #x0007" in p.message


def test_duplicate_keys_are_reported(tmp_path):
    path = write(tmp_path, "swarm:\n  size: 3\n  size: 4\n")
    p = one(problems_of(path), "swarm.size")
    at(p, path, 3, 3)
    assert "duplicate key 'size' (first at line 2)" in p.message


def test_deep_nesting_is_a_problem_not_a_crash(tmp_path):
    path = write(tmp_path, "name: " + "[" * 5000 + "]" * 5000 + "\n")
    probs = problems_of(path)
    assert any("too deep" in p.message for p in probs)


@pytest.mark.parametrize("depth", [65, 5000])
def test_too_deep_nesting_is_named_where_the_first_node_past_the_limit_starts(tmp_path, depth):
    """Composing stops one level past the limit: 5,000 brackets get the message and position
    of 65 (they used to compose until Python's recursion limit: 0.7 s, no position)."""
    path = write(tmp_path, "name: " + "[" * depth + "]" * depth + "\n")
    (p,) = problems_of(path)
    assert p.message == "YAML nesting is too deep (limit 64 levels)"
    at(p, path, 1, len("name: ") + 65)  # the 65th bracket: depth 65 below the root mapping


def test_alias_bomb_is_stopped_quickly(tmp_path):
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 9):
        prev = f"*a{i - 1}"
        lines.append(f"a{i}: &a{i} [{', '.join([prev] * 10)}]")
    path = write(tmp_path, "\n".join(lines) + "\n")
    start = time.perf_counter()
    probs = problems_of(path)
    assert time.perf_counter() - start < 5
    assert any("too large" in p.message for p in probs)


def test_recursive_alias(tmp_path):
    path = write(tmp_path, "name: &a [*a]\n")
    probs = problems_of(path)
    assert probs, "a recursive value is a problem"


def test_every_problem_is_reported_at_once(tmp_path):
    path = write(
        tmp_path,
        "swarm:\n  size: 0\n  speed: 3\nerrors:\n  recognition: 2\n  advice: x\n"
        "radio:\n  model: wifi\nrun:\n  seed: -1\n",
    )
    probs = problems_of(path)
    assert [p.key for p in probs] == [
        "swarm.size",
        "swarm.speed",
        "errors.recognition",
        "errors.advice",
        "radio.model",
        "run.seed",
    ]
    assert [p.line for p in probs] == [2, 3, 5, 6, 8, 10]
    assert str(probs[0]) == (
        f"{path}:2:9: swarm.size: 0 is out of range; allowed: an integer in [1, 100000]"
    )


def test_scenario_error_is_an_input_error(tmp_path):
    with pytest.raises(InputError) as info:
        load_scenario(write(tmp_path, "swarm: {size: 0}\n"))
    assert info.value.exit_code == 2
    assert "swarm.size" in str(info.value)


# ----------------------------------------------------------------------- cross-field checks


def test_blackout_end_before_start(tmp_path):
    path = write(tmp_path, "faults:\n  blackouts:\n    - start_s: 10\n      end_s: 5\n")
    p = one(problems_of(path), "faults.blackouts[0].end_s")
    at(p, path, 4, 14)
    assert "allowed: end_s >= start_s" in p.message


def test_blackouts_load(tmp_path):
    s = load_scenario(write(tmp_path, "faults:\n  blackouts: [{start_s: 1, end_s: 2.5}]\n"))
    assert s.faults.blackouts[0].end_s == 2.5


def test_osm_needs_a_source(tmp_path):
    path = write(tmp_path, "terrain:\n  kind: osm\n")
    p = one(problems_of(path), "terrain")
    at(p, path, 2, 9)  # at the kind that needs it
    assert "exactly one of place, bbox, point or file" in p.message


def test_osm_with_two_sources(tmp_path):
    path = write(tmp_path, "terrain:\n  kind: osm\n  place: Ottawa\n  point: [45.4, -75.7]\n")
    p = one(problems_of(path), "terrain.point")
    at(p, path, 4, 10)
    assert "got place, point" in p.message


@pytest.mark.parametrize("kind", ["graphml", "legacy"])
def test_file_kinds_need_a_file(tmp_path, kind):
    path = write(tmp_path, f"terrain:\n  kind: {kind}\n")
    p = one(problems_of(path), "terrain.file")
    at(p, path, 2, 9)
    assert f"a {kind} terrain needs terrain.file" in p.message


def test_grid_with_a_map_source(tmp_path):
    path = write(tmp_path, "terrain:\n  place: Ottawa\n")
    p = one(problems_of(path), "terrain.place")
    assert "not used by a grid terrain" in p.message


@pytest.mark.parametrize(
    ("bbox", "reason"),
    [
        ("[3, 48, 2, 49]", "west must be less than east"),
        ("[2, 49, 3, 48]", "south must be less than north"),
        ("[2, 48, 3, 95]", "latitudes must be in [-90, 90]"),
        ("[-190, 48, 3, 49]", "longitudes must be in [-180, 180]"),
    ],
)
def test_bad_bbox(tmp_path, bbox, reason):
    path = write(tmp_path, f"terrain:\n  kind: osm\n  bbox: {bbox}\n")
    p = one(problems_of(path), "terrain.bbox")
    at(p, path, 3, 9)
    assert reason in p.message
    assert "allowed: [west, south, east, north]" in p.message


def test_bad_point(tmp_path):
    path = write(tmp_path, "terrain:\n  kind: osm\n  point: [95, 10]\n")
    p = one(problems_of(path), "terrain.point")
    assert "lat in [-90, 90]" in p.message


def test_landmark_ids_need_ids(tmp_path):
    path = write(tmp_path, "landmarks:\n  select: ids\n")
    p = one(problems_of(path), "landmarks.ids")
    at(p, path, 2, 11)  # points at select: the ids are missing
    assert "no ids are listed" in p.message


def test_landmarks_from_file_need_a_legacy_terrain(tmp_path):
    path = write(tmp_path, "landmarks:\n  select: file\n")
    p = one(problems_of(path), "landmarks.select")
    assert "graphml or legacy" in p.message


def test_explicit_mission_needs_two_landmarks(tmp_path):
    path = write(tmp_path, "mission:\n  kind: explicit\n  landmarks: [a]\n")
    p = one(problems_of(path), "mission.landmarks")
    at(p, path, 3, 14)
    assert "at least 2 landmarks, got 1" in p.message


def test_path_mission_needs_segments(tmp_path):
    path = write(tmp_path, "mission:\n  segments: null\n")
    p = one(problems_of(path), "mission.segments")
    at(p, path, 2, 13)


def test_tour_with_null_segments_is_fine(tmp_path):
    s = load_scenario(write(tmp_path, "mission: {kind: tour, segments: null}\n"))
    assert s.mission.segments is None


# ----------------------------------------------------------------------- sweeps


def test_sweep_loads_as_tuples(tmp_path):
    s = load_scenario(
        write(tmp_path, "sweep:\n  swarm.size: [1, 3]\n  errors:\n    recognition: [0.1, 0.2]\n")
    )
    assert s.sweep == {"swarm.size": (1, 3), "errors.recognition": (0.1, 0.2)}


def test_sweep_unknown_key(tmp_path):
    path = write(tmp_path, "sweep:\n  swarm.sise: [1, 3]\n")
    p = one(problems_of(path), "sweep.swarm.sise")
    at(p, path, 2, 3)
    assert "did you mean swarm.size?" in p.message


def test_sweep_value_must_be_a_list(tmp_path):
    path = write(tmp_path, "sweep:\n  swarm.size: 3\n")
    p = one(problems_of(path), "sweep.swarm.size")
    at(p, path, 2, 15)
    assert "non-empty list" in p.message


def test_sweep_accepts_the_grid_range_syntax(tmp_path):
    path = write(tmp_path, "sweep:\n  swarm.size: 1-7:2\n  errors.advice: '0.1,0.2'\n")
    s = load_scenario(path)
    assert s.sweep == {"swarm.size": (1, 3, 5, 7), "errors.advice": (0.1, 0.2)}


def test_sweep_range_values_are_checked_and_located(tmp_path):
    path = write(tmp_path, "sweep:\n  swarm.size: 0-2\n  errors.advice: 1-x\n")
    probs = problems_of(path)
    size = one(probs, "sweep.swarm.size[0]")
    assert size.line == 2
    adv = one(probs, "sweep.errors.advice[0]")
    assert adv.line == 3
    assert "allowed: a number in [0, 1]" in adv.message


def test_sweep_values_are_checked_like_the_key(tmp_path):
    path = write(tmp_path, "sweep:\n  errors.advice: [0.1, 1.2]\n  radio.model: [ideal, wifi]\n")
    probs = problems_of(path)
    p = one(probs, "sweep.errors.advice[1]")
    at(p, path, 2, 24)
    assert "allowed: a number in [0, 1]" in p.message
    assert "allowed: ideal, disk, log_distance" in one(probs, "sweep.radio.model[1]").message


# ----------------------------------------------------------------------- terrain files


def legacy_folder(tmp_path: Path) -> Path:
    folder = tmp_path / "maps" / "tiny"
    folder.mkdir(parents=True)
    (folder / "vertices.txt").write_text("ln0n 0 0\nn1n 1 0\nln2n 2 0\n")
    (folder / "edges.txt").write_text("n0n n1n 100\nn1n n2n 100\n")
    return folder


def test_relative_terrain_file_is_resolved_against_the_scenario(tmp_path):
    folder = legacy_folder(tmp_path)
    sub = tmp_path / "scen"
    sub.mkdir()
    path = write(sub, "terrain:\n  kind: legacy\n  file: ../maps/tiny\n")
    s = load_scenario(path)
    assert s.terrain.file == str(folder.resolve())
    assert Path(s.terrain.file).is_absolute()


def test_missing_terrain_file(tmp_path):
    path = write(tmp_path, "terrain:\n  kind: graphml\n  file: nothere.graphml\n")
    p = one(problems_of(path), "terrain.file")
    at(p, path, 3, 9)
    assert "no such file" in p.message
    assert str(tmp_path / "nothere.graphml") in p.message


def test_legacy_folder_without_files(tmp_path):
    (tmp_path / "empty").mkdir()
    path = write(tmp_path, "terrain:\n  kind: legacy\n  file: empty\n")
    p = one(problems_of(path), "terrain.file")
    assert "has no vertices.txt, edges.txt" in p.message


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ('""', "'' is an empty path"),
        ('"a\\0b"', "is a path with a NUL character"),
        ("x" * 5000, "File name too long"),
    ],
    ids=["empty", "nul", "too-long"],
)
def test_unusable_terrain_path(tmp_path, value, message):
    path = write(tmp_path, f"terrain:\n  kind: graphml\n  file: {value}\n")
    p = one(problems_of(path), "terrain.file")
    at(p, path, 3, 9)
    assert message in p.message


def test_infer_terrain_spec(tmp_path):
    folder = legacy_folder(tmp_path)
    for name, kind in [
        ("a.osm", "osm"),
        ("a.OSM.BZ2", "osm"),
        ("a.xml", "osm"),
        ("a.graphml", "graphml"),
    ]:
        f = tmp_path / name
        f.write_text("x")
        assert infer_terrain_spec(f) == {"kind": kind, "file": str(f.resolve())}
    assert infer_terrain_spec(folder) == {"kind": "legacy", "file": str(folder.resolve())}


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda d: d / "missing.osm", "no such file or folder"),
        (lambda d: d / ("x" * 5000), "cannot read it"),
        (lambda d: str(d / "a\0b"), "cannot read it"),
        (lambda d: d, "missing: vertices.txt, edges.txt"),
        (lambda d: (d / "map.csv").touch() or d / "map.csv", "cannot tell the terrain kind"),
    ],
)
def test_infer_terrain_spec_errors(tmp_path, make, message):
    target = make(tmp_path)
    with pytest.raises(InputError, match=message):
        infer_terrain_spec(target)


def test_terrain_override_replaces_the_source_and_keeps_options(tmp_path):
    folder = legacy_folder(tmp_path)
    path = write(
        tmp_path,
        "terrain:\n  kind: osm\n  bbox: [2, 48, 3, 49]\n  consolidate_m: 4\nmodel: mavsim-java\n",
    )
    s = load_scenario(path, terrain=str(folder))
    assert (s.terrain.kind, s.terrain.file, s.terrain.bbox) == ("legacy", str(folder), None)
    assert s.terrain.consolidate_m == 4.0
    assert s.landmarks.select == "file"  # the preset follows the new terrain kind


def test_bad_terrain_override_is_a_problem(tmp_path):
    path = write(tmp_path, "swarm: {size: 0}\n")
    probs = problems_of(path, terrain=str(tmp_path / "none.osm"))
    assert [p.key for p in probs] == ["swarm.size", ""]
    assert str(probs[1]) == f"<terrain>: {tmp_path / 'none.osm'}: no such file or folder"


# ----------------------------------------------------------------------- overrides


def test_overrides_win_and_are_parsed_as_yaml(tmp_path):
    path = write(tmp_path, "swarm: {size: 3}\n")
    s = load_scenario(
        path,
        (
            "swarm.size=7",
            "errors.recognition=0.25",
            "terrain.kind=osm",
            "terrain.bbox=[2.07, 48.70, 2.23, 48.74]",
            "name=x y",
            "sweep.swarm.size=[1, 3]",
        ),
    )
    assert s.swarm.size == 7
    assert s.errors.recognition == 0.25
    assert s.terrain.bbox == (2.07, 48.70, 2.23, 48.74)
    assert s.name == "x y"
    assert s.sweep == {"swarm.size": (1, 3)}


def test_later_override_wins(tmp_path):
    s = load_scenario(write(tmp_path, "{}\n"), ("swarm.size=3", "swarm.size=4"))
    assert s.swarm.size == 4


@pytest.mark.parametrize(
    ("override", "key", "message"),
    [
        ("swarm.size=0", "swarm.size", "allowed: an integer in [1, 100000]"),
        ("swarm.size=seven", "swarm.size", "allowed: an integer in [1, 100000]"),
        ("swarm.sise=3", "swarm.sise", "did you mean swarm.size?"),
        ("size=3", "size", "did you mean swarm.size?"),
        ("swarm.size", "swarm.size", "expected KEY=VALUE"),
        ("swarm.size=[1", "swarm.size", "YAML syntax error"),
        ("swarm.size=!!python/name:os.system", "swarm.size", "unsafe YAML tag"),
        ("radio.model=wifi", "radio.model", "allowed: ideal, disk, log_distance"),
        ("sweep.swarm.size=[0]", "sweep.swarm.size[0]", "in [1, 100000]"),
    ],
)
def test_bad_override(tmp_path, override, key, message):
    probs = problems_of(write(tmp_path, "{}\n"), (override,))
    p = one(probs, key)
    at(p, OVERRIDE_FILE, None, None)
    assert message in p.message


def test_override_problems_come_after_file_problems(tmp_path):
    path = write(tmp_path, "swarm: {size: 0}\n")
    probs = problems_of(path, ("errors.advice=3",))
    assert [(p.file, p.key) for p in probs] == [
        (str(path), "swarm.size"),
        (OVERRIDE_FILE, "errors.advice"),
    ]


def test_override_fixes_a_bad_file_value_only_if_the_file_value_is_valid(tmp_path):
    # the file is still checked on its own: an override does not hide its problems
    path = write(tmp_path, "swarm: {size: 0}\n")
    probs = problems_of(path, ("swarm.size=3",))
    assert [p.key for p in probs] == ["swarm.size"]


def test_override_terrain_file_is_relative_to_cwd(tmp_path, monkeypatch):
    folder = legacy_folder(tmp_path)
    monkeypatch.chdir(folder.parent)
    path = write(tmp_path, "terrain: {kind: legacy}\n")
    s = load_scenario(path, ("terrain.file=tiny",))
    assert s.terrain.file == str(folder.resolve())


# ----------------------------------------------------------------------- the preset


def test_preset_sets_the_java_defaults(tmp_path):
    s = load_scenario(write(tmp_path, "model: mavsim-java\n"))
    d = scenario_to_dict(s)
    for key, value in JAVA_PRESET.items():
        section, leaf = key.split(".")
        assert d[section][leaf] == value, key
    assert s.landmarks.select == "random"


def test_explicit_keys_win_over_the_preset(tmp_path):
    path = write(
        tmp_path, "model: mavsim-java\ndecision: {rule: majority}\nlandmarks: {fraction: 0.5}\n"
    )
    s = load_scenario(path, ("mission.flight=straight",))
    assert s.decision.rule == "majority"
    assert s.mission.flight == "straight"
    assert s.landmarks.fraction == 0.5
    assert s.landmarks.select == "random"  # still the preset where not set
    assert s.energy.model == "legacy_quadratic"


def test_preset_from_an_override(tmp_path):
    s = load_scenario(write(tmp_path, "swarm: {size: 3}\n"), ("model=mavsim-java",))
    assert s.decision.rule == "plurality"
    assert s.swarm.size == 3


def test_paper_model_ignores_the_preset(tmp_path):
    s = load_scenario(write(tmp_path, "model: paper\n"))
    assert s == dataclasses.replace(Scenario(), name="s")


def test_preset_on_a_legacy_file_without_landmarks_draws_them(tmp_path):
    folder = tmp_path / "grid"
    folder.mkdir()
    (folder / "vertices.txt").write_text("n0n 0 0\nn1n 1 0\n")
    (folder / "edges.txt").write_text("n0n n1n 100\n")
    s = load_scenario(write(tmp_path, "model: mavsim-java\n"), terrain=str(folder))
    assert (s.landmarks.select, s.landmarks.fraction, s.landmarks.per_replication) == (
        "random",
        0.25,
        True,
    )


def test_preset_on_legacy_terrain_uses_the_file_landmarks(tmp_path):
    folder = legacy_folder(tmp_path)
    path = write(tmp_path, f"model: mavsim-java\nterrain: {{kind: legacy, file: {folder}}}\n")
    s = load_scenario(path)
    assert s.landmarks.select == "file"
    assert s.landmarks.per_replication is False


# ----------------------------------------------------------------------- dicts, hashes


@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: p.stem)
def test_round_trip_through_dict_json_and_yaml(path, tmp_path):
    s = load_scenario(path)
    d = scenario_to_dict(s)
    assert json.loads(json.dumps(d)) == d  # plain types only
    assert scenario_from_dict(d) == s
    dumped = write(tmp_path, yaml.safe_dump(d, sort_keys=False), f"{s.name}.yaml")
    assert load_scenario(dumped) == s
    assert scenario_hash(load_scenario(dumped)) == scenario_hash(s)


def test_hash_changes_with_any_value():
    s = scenario_from_dict({})
    assert len(scenario_hash(s)) == 64
    assert scenario_hash(s) != scenario_hash(replace_dotted(s, {"swarm.size": 6}))
    assert scenario_hash(s) == scenario_hash(replace_dotted(s, {"swarm.size": 5}))


def test_scenario_from_dict_validates_like_a_file():
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict({"swarm": {"size": 0, "sise": 1}}, source="cell")
    assert [(p.file, p.line, p.key) for p in info.value.problems] == [
        ("cell", None, "swarm.size"),
        ("cell", None, "swarm.sise"),
    ]


def test_scenario_from_dict_accepts_tuples_and_relative_paths(tmp_path):
    folder = legacy_folder(tmp_path)
    s = scenario_from_dict(
        {"terrain": {"kind": "legacy", "file": "maps/tiny"}, "faults": {"blackouts": ()}},
        base_dir=tmp_path,
    )
    assert s.terrain.file == str(folder.resolve())


def test_replace_dotted():
    s = load_scenario(SCENARIOS / "grid10.yaml")
    t = replace_dotted(s, {"swarm.size": 9, "errors.recognition": 0.3, "name": "cell"})
    assert (t.swarm.size, t.errors.recognition, t.name) == (9, 0.3, "cell")
    assert t.source == s.source
    assert t.terrain == s.terrain
    with pytest.raises(ScenarioError) as info:
        replace_dotted(s, {"swarm.size": 0})
    message = one(info.value.problems, "swarm.size").message
    assert message.endswith("allowed: an integer in [1, 100000]")
    with pytest.raises(ScenarioError) as info:
        replace_dotted(s, {"swarm.sise": 3})
    assert "did you mean swarm.size?" in info.value.problems[0].message


def test_locations_are_recorded(tmp_path):
    path = write(tmp_path, "swarm:\n  size: 3\n")
    s = load_scenario(path, ("run.seed=4",))
    assert s.locations["swarm.size"] == (str(path), 2, 9)
    assert s.locations["run.seed"] == (OVERRIDE_FILE, None, None)


# ----------------------------------------------------------------------- mission feasibility


def test_mission_with_too_many_segments_points_at_segments(tmp_path):
    path = write(tmp_path, "terrain: {rows: 3, cols: 3}\nmission:\n  segments: 9\n")
    s = load_scenario(path)
    (p,) = check_mission_feasible(s)
    at(p, path, 3, 13)
    assert p.key == "mission.segments"
    assert "at most 4" in p.message


def test_mission_segments_from_an_override(tmp_path):
    s = load_scenario(SCENARIOS / "grid10.yaml", ("mission.segments=40",))
    (p,) = check_mission_feasible(s)
    at(p, OVERRIDE_FILE, None, None)
    assert p.key == "mission.segments"


def test_tour_larger_than_the_landmarks(tmp_path):
    s = load_scenario(SCENARIOS / "java-grid10.yaml", ("mission.segments=60",))
    (p,) = check_mission_feasible(s)
    assert p.key == "mission.segments"
    assert "25 landmarks" in p.message


def test_unknown_landmark_ids(tmp_path):
    path = write(tmp_path, "landmarks:\n  select: ids\n  ids: [nope, nada]\n")
    (p,) = check_mission_feasible(load_scenario(path))
    assert p.key == "landmarks.ids"
    at(p, path, 3, 8)


def test_download_terrains_are_not_fetched():
    s = load_scenario(SCENARIOS / "carleton.yaml")
    start = time.perf_counter()
    assert check_mission_feasible(s) == []
    assert time.perf_counter() - start < 1.0


# ----------------------------------------------------------------------- docs


def test_docs_reference_is_up_to_date():
    committed = (REPO / "docs" / "scenarios.md").read_text(encoding="utf-8")
    assert committed == schema_markdown(), (
        "docs/scenarios.md is stale: run python -m mavsim.scenario --write docs/scenarios.md"
    )


def test_docs_document_every_key():
    text = schema_markdown()
    for key, info in schema().items():
        assert f"| `{key}` |" in text
        assert info.meta.get("doc"), f"{key} has no documentation"


def test_file_that_cannot_be_opened(tmp_path):
    loop = tmp_path / "loop.yaml"
    loop.symlink_to(loop)  # opening it fails with ELOOP, for every user
    (p,) = problems_of(loop)
    at(p, loop, None, None)
    assert p.message.startswith("cannot read the file: ")


def test_cross_field_problems_come_with_the_others(tmp_path):
    path = write(
        tmp_path,
        "swarm: {size: 0}\nmission: {kind: explicit, landmarks: [a]}\n"
        "faults: {blackouts: [{start_s: 3, end_s: 1}]}\n",
    )
    keys = [p.key for p in problems_of(path)]
    assert keys == ["swarm.size", "mission.landmarks", "faults.blackouts[0].end_s"]


def test_no_follow_up_problems_from_a_bad_key(tmp_path):
    # kind is wrong: do not also complain that a grid has no use for place
    path = write(tmp_path, "terrain:\n  kind: osmm\n  place: Ottawa\n")
    probs = problems_of(path)
    assert [p.key for p in probs] == ["terrain.kind"]
    assert "did you mean osm?" in probs[0].message
    path = write(tmp_path, "mission:\n  kind: tours\n  segments: null\n")
    assert [p.key for p in problems_of(path)] == ["mission.kind"]


@pytest.mark.parametrize(
    ("scenario", "terrain"),
    [
        ("carleton", "mavsim-java/carleton"),
        ("ipp", "mavsim-java/paris"),
        ("unicamp", "osm/unicamp.osm"),
        ("java-grid10", "mavsim-java/grid10"),
    ],
)
def test_bundled_missions_fit_the_real_maps(shared_data, scenario, terrain):
    s = load_scenario(SCENARIOS / f"{scenario}.yaml", terrain=str(shared_data / terrain))
    assert s.terrain.file == str((shared_data / terrain).resolve())
    assert check_mission_feasible(s) == []
