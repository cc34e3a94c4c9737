"""Text outputs fit in 100 columns (``--wide`` for everything) and print their numbers
through the one formatter (mavsim.fmt): real outputs of run, sweep, report, show, theory
and plan."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from conftest import REPO, SCENARIOS

from mavsim.cli import main
from mavsim.fmt import TEXT_WIDTH, widest_line

GRID10 = str(SCENARIOS / "grid10.yaml")
JAVA10 = str(SCENARIOS / "java-grid10.yaml")
BLOCKS = REPO / "tests" / "fixtures" / "blocks.osm"


def _out(capsys: pytest.CaptureFixture[str], *argv: str) -> str:
    assert main(list(argv)) == 0, argv
    return capsys.readouterr().out


@pytest.fixture(scope="module")
def sweep_folder(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """A sweep over two keys (the widest summary table) and its printed text."""
    import contextlib
    import io

    out = tmp_path_factory.mktemp("sweep") / "s"
    buf = io.StringIO()
    argv = ["sweep", GRID10, "--grid", "swarm.size=1,3", "--grid", "errors.recognition=0.1,0.3"]
    with contextlib.redirect_stdout(buf):
        code = main([*argv, "-r", "6", "-j", "1", "-q", "--out", str(out)])
    assert code == 0
    return out, buf.getvalue()


def test_run_fits(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for scenario in (GRID10, JAVA10):
        text = _out(capsys, "run", scenario, "-r", "12", "-q", "--out", str(tmp_path / "r"))
        assert widest_line(text) <= TEXT_WIDTH, text
        assert "mission success" in text


def test_sweep_and_report_fit(
    sweep_folder: tuple[Path, str], capsys: pytest.CaptureFixture[str]
) -> None:
    folder, printed = sweep_folder
    assert widest_line(printed) <= TEXT_WIDTH, printed
    assert re.search(r"  success +lo +hi +theory\n", printed)
    assert re.search(r"  rec_err +lo +hi +theory\n", printed)  # every metric, wrapped
    report = _out(capsys, "report", str(folder))
    assert widest_line(report) <= TEXT_WIDTH, report
    every = _out(capsys, "report", str(folder), "--all")
    assert widest_line(every) <= TEXT_WIDTH
    wide = _out(capsys, "report", str(folder), "--all", "--wide")
    assert widest_line(wide) > TEXT_WIDTH  # --wide: one line per cell, however wide
    table = wide.split("\ntheory outside")[0].splitlines()
    assert len(table) == 1 + 4


def test_wrapped_blocks_repeat_the_keys(
    sweep_folder: tuple[Path, str], capsys: pytest.CaptureFixture[str]
) -> None:
    report = _out(capsys, "report", str(sweep_folder[0]))
    table = report.split("\ntheory outside")[0]  # the count of cells that may follow
    blocks = [b.splitlines() for b in table.strip().split("\n\n")]
    assert len(blocks) > 1
    for block in blocks:
        assert block[0].split()[:3] == ["cell", "swarm.size", "errors.recognition"]
        assert len(block) == 1 + 4  # a header and the four cells


def test_show_fits(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    osm = tmp_path / "osm.yaml"
    osm.write_text(
        f"terrain: {{kind: osm, file: {BLOCKS}}}\nmission: {{segments: 2}}\n"
        "landmarks: {select: all}\n"
    )
    for scenario in (GRID10, JAVA10, str(osm)):
        text = _out(capsys, "show", scenario)
        assert widest_line(text) <= TEXT_WIDTH, text
    assert "nodes that lie on no kept way" in text  # the OSM loader's note, in words
    assert "on none" not in text


def test_theory_fits(capsys: pytest.CaptureFixture[str]) -> None:
    tables = [
        ["theory", "--m", "1-21", "--p", "0.01,0.2,0.49", "--k", "10", "--q", "0.1,0.3"],
        ["theory", "--table", "optimum", "--m", "2-30", "--tie", "random"],
        ["theory", "--table", "clt", "--m", "1-15", "--p", "0.001,0.3"],
    ]
    for argv in tables:
        text = _out(capsys, *argv)
        assert widest_line(text) <= TEXT_WIDTH, text


def test_plan_fits(capsys: pytest.CaptureFixture[str]) -> None:
    for argv in (
        ["plan", "--p", "0.1", "--q", "0.1", "--k", "10", "--target", "0.95", "--tie", "random"],
        ["plan", GRID10, "--target", "0.9", "--verify", "20", "--seed", "3"],
        ["plan", "--p", "0.6", "--q", "0.1", "--k", "3", "--target", "0.9"],
    ):
        text = _out(capsys, *argv)
        assert widest_line(text) <= TEXT_WIDTH, text


# ------------------------------------------------------------------ one number formatter
def test_run_prints_rates_and_energies_in_their_digits(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A rate has 4 significant digits (scientific below 0.001), an energy whole joules
    with thousands separators; no 6-digit mixtures such as 105.116 or 93.4371."""
    text = _out(
        capsys, "run", GRID10, "-r", "200", "--set", "errors.recognition=0.02", "-q",
        "--set", "errors.advice=0.02", "--out", str(tmp_path / "r"),
    )  # fmt: skip
    rows = {line[2:30].strip(): line[30:].split() for line in text.splitlines()[3:]}
    theory = rows["recognition decision error"][-1]  # p_m = 7.76e-05 at m = 5, p = 0.02
    assert theory == "7.762e-05", theory
    energy = rows["energy per MAV (J)"][0]
    assert re.fullmatch(r"\d{1,3}(,\d{3})+", energy), energy
    # the bundled scenario as it is: its mean flight time printed 105.116 beside 477.6
    text = _out(capsys, "run", GRID10, "-q", "--out", str(tmp_path / "r2"))
    rows = {line[2:30].strip(): line[30:].split() for line in text.splitlines()[3:]}
    for label in ("flight time (s)", "distance per MAV (m)"):
        value = rows[label][0]
        assert len(value.replace(".", "").lstrip("0")) <= 4, (label, value)


def test_cli_modules_have_no_number_formatter_of_their_own() -> None:
    """The five formatters that coexisted (run._num, _common.format_value, report's
    .4g/.3g intervals, plan's rounding, show's .1f) are gone: numbers for a reader go
    through mavsim.fmt. ``:g`` stays for echoing a value the user typed."""
    pattern = re.compile(r"\{[^{}]*:[,]?\.\d+[eEgG]\}|def (_num|format_value|_joules)\b")
    offenders = []
    for path in sorted((REPO / "mavsim" / "cli").glob("*.py")):
        for n, line in enumerate(path.read_text().splitlines(), 1):
            if pattern.search(line):
                offenders.append(f"{path.name}:{n}: {line.strip()}")
    assert offenders == []
