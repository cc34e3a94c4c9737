"""Figures of mavsim.plot from small real sweeps: valid images, the right data, bad input."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import SCENARIOS
from PIL import Image

from mavsim import batch, plot, theory
from mavsim.cli import main
from mavsim.cli import plot as cli_plot
from mavsim.cli._common import IMAGE_FORMATS
from mavsim.errors import InputError
from mavsim.scenario import load_scenario

GRID10 = SCENARIOS / "grid10.yaml"


def _sweep(
    tmp_path_factory: pytest.TempPathFactory,
    name: str,
    overrides: list[str],
    grid: dict[str, tuple],
    reps: int,
) -> Path:
    out = tmp_path_factory.mktemp("sweeps") / name
    scn = load_scenario(GRID10, overrides)
    result = batch.run_sweep(scn, grid, replications=reps, out_dir=out, workers=1)
    assert result.ok
    return out


@pytest.fixture(scope="module")
def m_sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Paper model on grid10: m x p, where the closed form applies."""
    return _sweep(
        tmp_path_factory, "m", [], {"swarm.size": (1, 3, 5), "errors.recognition": (0.1, 0.3)}, 40
    )


@pytest.fixture(scope="module")
def k_sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _sweep(tmp_path_factory, "k", ["swarm.size=3"], {"mission.segments": (1, 3, 6)}, 40)


@pytest.fixture(scope="module")
def radio_sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _sweep(
        tmp_path_factory,
        "radio",
        ["radio.model=disk"],
        {"radio.range_m": (1.0, 3.0, 50.0), "radio.loss": (0.0, 0.5)},
        15,
    )


def _check_png(path: Path, min_px: int = 300) -> tuple[int, int]:
    assert path.is_file()
    assert path.stat().st_size > 15_000  # a real figure, not an empty canvas
    with Image.open(path) as im:
        im.verify()
    with Image.open(path) as im:
        w, h = im.size
        assert im.format == "PNG"
        # mostly white background with drawn content: not a blank image
        arr = np.asarray(im.convert("L"))
        assert (arr < 200).mean() > 0.005
    assert min(w, h) >= min_px
    return w, h


def test_cli_kinds_and_formats_match_module() -> None:
    assert cli_plot.KINDS == plot.KINDS
    assert IMAGE_FORMATS == plot.FORMATS
    assert tuple(plot.METRICS) == cli_plot.METRICS


def test_gain_figure_marks_the_optimum(tmp_path: Path) -> None:
    fig = plot.gain_figure((2, 3, 4, 5, 6, 7))
    odd, even = fig.axes[:2]
    assert "odd" in odd.get_title()
    assert "even" in even.get_title()
    markers = [ln for ln in odd.lines if ln.get_marker() == "o"]
    opt5 = theory.optimal_error(5)
    xs = [float(ln.get_xdata()[0]) for ln in markers]
    ys = [float(ln.get_ydata()[0]) for ln in markers]
    assert any(
        math.isclose(x, opt5.p_opt) and math.isclose(y, opt5.gain_opt)
        for x, y in zip(xs, ys, strict=True)
    )
    # the m = 5 curve is the fractional gain itself
    curve = next(ln for ln in odd.lines if ln.get_label() == "m = 5")
    p = np.asarray(curve.get_xdata())
    np.testing.assert_allclose(curve.get_ydata(), theory.fractional_gain(5, p), rtol=1e-12)
    w, h = _check_png(plot.save_figure(fig, tmp_path / "gain.png"))
    assert w > h  # two panels side by side


@pytest.mark.parametrize("ext", [".pdf", ".svg"])
def test_vector_formats(tmp_path: Path, ext: str) -> None:
    out = plot.save_figure(plot.gain_figure(), tmp_path / f"gain{ext}")
    head = out.read_bytes()[:200]
    assert head.startswith(b"%PDF") if ext == ".pdf" else b"<svg" in out.read_bytes()[:2000]
    assert out.stat().st_size > 5_000


def test_error_vs_m_curves_are_the_summary(m_sweep: Path, tmp_path: Path) -> None:
    df = plot.load_summary(m_sweep)
    fig = plot.error_vs_m_figure(df, "recognition")
    ax = fig.axes[0]
    assert "swarm size" in ax.get_xlabel()
    assert "recognition" in ax.get_ylabel()
    for p in (0.1, 0.3):
        line = next(ln for ln in ax.lines if ln.get_label() == f"p = {p:g}")
        rows = df[df["errors.recognition"] == p].sort_values("swarm_size")
        np.testing.assert_allclose(line.get_xdata(), rows["swarm_size"])
        np.testing.assert_allclose(line.get_ydata(), rows["recognition_decision_error"])
        # the dashed closed form beside it is p_m
        dashed = [
            ln
            for ln in ax.lines
            if ln.get_linestyle() == "--" and ln.get_color() == line.get_color()
        ]
        assert len(dashed) == 1
        np.testing.assert_allclose(
            dashed[0].get_ydata(), theory.majority_error(rows["swarm_size"].to_numpy(), p)
        )
    _check_png(plot.save_figure(fig, tmp_path / "err.png"))


@pytest.mark.parametrize(
    ("kind", "fixture", "options"),
    [
        ("error-vs-m", "m_sweep", {"metric": "segment", "log_y": True}),
        ("energy-vs-m", "m_sweep", {}),
        ("success-vs-k", "k_sweep", {}),
        ("radio", "radio_sweep", {"metric": "recognition"}),
        ("radio", "radio_sweep", {"x_key": "radio.loss"}),
    ],
)
def test_each_kind_writes_an_image(
    kind: str, fixture: str, options: dict, request: pytest.FixtureRequest, tmp_path: Path
) -> None:
    folder = request.getfixturevalue(fixture)
    out = plot.plot_results(folder, kind, tmp_path / f"{kind}.png", **options)
    _check_png(out)


def test_energy_per_success_is_swarm_energy_over_success(m_sweep: Path) -> None:
    df = plot.load_summary(m_sweep)
    fig = plot.energy_vs_m_figure(df)
    assert len(fig.axes) == 3
    ax = fig.axes[2]
    assert "successful mission" in ax.get_ylabel()
    scale = {"(J)": 1.0, "(kJ)": 1e3, "(MJ)": 1e6}[ax.get_ylabel().split()[-1]]
    line = next(ln for ln in ax.lines if ln.get_label() == "p = 0.1")
    rows = df[df["errors.recognition"] == 0.1].sort_values("swarm_size")
    np.testing.assert_allclose(
        np.asarray(line.get_ydata()) * scale, rows["energy_j_swarm"] / rows["mission_success"]
    )


def test_success_vs_k_theory_is_plan_success(k_sweep: Path) -> None:
    df = plot.load_summary(k_sweep)
    ax = plot.success_vs_k_figure(df).axes[0]
    dashed = [ln for ln in ax.lines if ln.get_linestyle() == "--"]
    assert len(dashed) == 1
    k = np.asarray(dashed[0].get_xdata())
    np.testing.assert_allclose(dashed[0].get_ydata(), theory.plan_success(k, 3, 0.1, 0.1))


def test_map_figure(tmp_path: Path) -> None:
    out = plot.plot_results(
        GRID10, "map", tmp_path / "map.png", overrides=["errors.recognition=0.3"], replication=2
    )
    _check_png(out)
    plan_only = plot.plot_results(GRID10, "map", tmp_path / "plan.png", routes=False)
    _check_png(plan_only)


def test_bad_input(tmp_path: Path, m_sweep: Path) -> None:
    with pytest.raises(InputError, match="no such results"):
        plot.plot_results(tmp_path / "nope", "error-vs-m", tmp_path / "a.png")
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(InputError, match=r"summary\.parquet"):
        plot.plot_results(empty, "energy-vs-m", tmp_path / "a.png")
    with pytest.raises(InputError, match=r"mission\.segments"):
        plot.plot_results(m_sweep, "success-vs-k", tmp_path / "a.png")
    with pytest.raises(InputError, match="radio"):
        plot.plot_results(m_sweep, "radio", tmp_path / "a.png")
    with pytest.raises(InputError, match="round_accuracy"):
        plot.plot_results(m_sweep, "error-vs-m", tmp_path / "a.png", metric="round-error")
    with pytest.raises(InputError, match=r"\.png"):
        plot.plot_results(None, "gain", tmp_path / "a.jpg")
    with pytest.raises(InputError, match="scenario"):
        plot.plot_results(tmp_path / "x.yaml", "map", tmp_path / "a.png")
    assert not list(tmp_path.glob("*.png"))


def test_cli_plot(tmp_path: Path, m_sweep: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "e.svg"
    assert (
        main(["plot", str(m_sweep), "--kind", "error-vs-m", "--metric", "advice", "-o", str(out)])
        == 0
    )
    assert out.is_file()
    assert str(out) in capsys.readouterr().out
    assert main(["plot", "--kind", "gain", "--m", "3-6", "-o", str(tmp_path / "g.png")]) == 0
    assert (
        main(
            [
                "plot",
                str(tmp_path / "missing"),
                "--kind",
                "energy-vs-m",
                "-o",
                str(tmp_path / "x.png"),
            ]
        )
        == 2
    )
    assert "no such results" in capsys.readouterr().err


def test_radio_references_are_the_ideal_closed_form(radio_sweep: Path, tmp_path: Path) -> None:
    df = plot.load_summary(radio_sweep)
    ax = plot.radio_figure(df, "success", segments=5).axes[0]
    dashed = {round(float(ln.get_ydata()[0]), 12) for ln in ax.lines if ln.get_linestyle() == "--"}
    dotted = {round(float(ln.get_ydata()[0]), 12) for ln in ax.lines if ln.get_linestyle() == ":"}
    # grid10: m = 5, p = q = 0.1, optimistic ties; one MAV: ((1-p)(1-q))^k
    assert dashed == {round(float(theory.plan_success(5, 5, 0.1, 0.1)), 12)}
    assert dotted == {round(0.81**5, 12)}
    # the CLI path reads k and the tie policy from the sweep's manifest
    _check_png(plot.plot_results(radio_sweep, "radio", tmp_path / "s.png", metric="success"))


def test_round_error_of_a_java_sweep(tmp_path_factory: pytest.TempPathFactory) -> None:
    out = tmp_path_factory.mktemp("java") / "j"
    scn = load_scenario(SCENARIOS / "java-grid10.yaml")
    assert batch.run_sweep(
        scn, {"swarm.size": (1, 3, 5)}, replications=6, out_dir=out, workers=1
    ).ok
    df = plot.load_summary(out)
    ax = plot.error_vs_m_figure(df, "round-error").axes[0]
    (line,) = [ln for ln in ax.lines if ln.get_linestyle() == "-"]
    np.testing.assert_allclose(
        line.get_ydata(), 1 - df.sort_values("swarm_size")["round_accuracy"]
    )
    # the closed form: per-landmark plurality accuracy weighted by the landmark rounds
    (dashed,) = [ln for ln in ax.lines if ln.get_linestyle() == "--"]
    np.testing.assert_allclose(
        dashed.get_ydata(), 1 - df.sort_values("swarm_size")["round_accuracy_theory"]
    )
    _check_png(plot.plot_results(out, "energy-vs-m", tmp_path_factory.mktemp("f") / "e.png"))


def test_energy_vs_m_dashes_its_closed_form_and_states_the_policy(
    m_sweep: Path, tmp_path: Path
) -> None:
    """grid10 with abort: the closed form holds (no splits), dashed per curve; the figure
    says which on_error policy produced it."""
    df = plot.load_summary(m_sweep)
    fig = plot.energy_vs_m_figure(df, on_error="abort")
    ax = fig.axes[0]
    scale = {"(J)": 1.0, "(kJ)": 1e3, "(MJ)": 1e6}[ax.get_ylabel().split()[-1]]
    dashed = [ln for ln in ax.lines if ln.get_linestyle() == "--"]
    assert len(dashed) == 2  # one per p
    rows = df[df["errors.recognition"] == 0.1].sort_values("swarm_size")
    ys = {tuple(np.round(np.asarray(ln.get_ydata()) * scale, 6)) for ln in dashed}
    assert tuple(np.round(rows["energy_j_per_mav_theory"].to_numpy(), 6)) in ys
    assert "decision.on_error: abort" in fig._suptitle.get_text()
    # plot_results reads the policy from the sweep's manifest
    out = plot.plot_results(m_sweep, "energy-vs-m", tmp_path / "e.png")
    _check_png(out)
