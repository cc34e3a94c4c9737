"""The ``correlation`` figure: the curves are the closed form, the limits max_correlation's.

It draws the fractional gain (1 - p_m)/(1 - p) against the error correlation rho; the
simulated points of a sweep over ``errors.correlation`` are its summary's recognition
decision error turned into a gain.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import SCENARIOS
from matplotlib.axes import Axes
from matplotlib.lines import Line2D

from mavsim import batch, plot
from mavsim.cli import main
from mavsim.errors import InputError
from mavsim.plot.correlation import MAX_M, simulated_gain
from mavsim.scenario import load_scenario
from mavsim.theory_beyond import correlated_gain, max_correlation


def _curves(ax: Axes) -> dict[int, Line2D]:
    """The theory line of each m, by its legend label ``m = M: ...``."""
    return {
        int(line.get_label().split(":")[0].removeprefix("m = ")): line
        for line in ax.get_lines()
        if line.get_label().startswith("m = ")
    }


def _markers(ax: Axes, marker: str) -> list[Line2D]:
    return [line for line in ax.get_lines() if line.get_marker() == marker]


@pytest.mark.parametrize("tie", ["optimistic", "random", "pessimistic"])
def test_curves_are_the_closed_form_one_panel_per_p(tie: str) -> None:
    fig = plot.correlation_figure([3, 4, 7, 51], [0.1, 0.3], tie=tie)
    assert len(fig.axes) == 2
    for ax, p in zip(fig.axes, [0.1, 0.3], strict=True):
        assert ax.get_title() == f"p = {p:g} (ties: {tie})"
        curves = _curves(ax)
        assert sorted(curves) == [3, 4, 7, 51]
        for m, line in curves.items():
            rho = np.asarray(line.get_xdata(), dtype=float)
            assert rho[0] == 0.0
            assert rho[-1] == 1.0
            np.testing.assert_allclose(
                line.get_ydata(), correlated_gain(m, p, rho, tie), rtol=0, atol=1e-15
            )
            # the gain of independent errors at rho = 0, one MAV's (1) at rho = 1
            assert line.get_ydata()[-1] == pytest.approx(1.0, abs=1e-12)


def test_each_curve_states_its_largest_useful_rho_and_marks_a_finite_one() -> None:
    """Pessimistic ties: even m stop beating one MAV at rho_max (marked); odd m never do."""
    ax = plot.correlation_figure([2, 4, 5, 6], [0.1], tie="pessimistic").axes[0]
    labels = {m: line.get_label() for m, line in _curves(ax).items()}
    r4, r6 = (max_correlation(m, 0.1, "pessimistic") for m in (4, 6))
    assert r4.status == r6.status == "below"
    assert labels == {
        2: "m = 2: never",
        4: f"m = 4: ρ < {r4.rho_max:.3f}",
        5: "m = 5: every ρ < 1",
        6: f"m = 6: ρ < {r6.rho_max:.3f}",
    }
    assert labels[4] == "m = 4: ρ < 0.249"  # docs/theory.md: 0.2493
    marks = sorted(
        (float(line.get_xdata()[0]), float(line.get_ydata()[0])) for line in _markers(ax, "D")
    )
    assert marks == [(r4.rho_max, 1.0), (r6.rho_max, 1.0)]
    # the gain crosses 1 where the mark is
    assert float(correlated_gain(4, 0.1, r4.rho_max, "pessimistic")) == pytest.approx(1.0)


def test_a_range_that_starts_above_zero_marks_its_start() -> None:
    """Optimistic ties at p >= 1/2: an even swarm helps only once rho exceeds rho_min.

    docs/theory.md: optimistic ties at 1 - p mirror pessimistic ties at p, so m = 4 at
    p = 0.9 starts helping at 0.2493, where pessimistic m = 4 at p = 0.1 stops.
    """
    ax = plot.correlation_figure([4, 6], [0.9], tie="optimistic").axes[0]
    r4, r6 = (max_correlation(m, 0.9, "optimistic") for m in (4, 6))
    assert r4.status == r6.status == "between"
    assert r4.rho_max == r6.rho_max == 1.0
    assert r4.rho_min == pytest.approx(max_correlation(4, 0.1, "pessimistic").rho_max)
    labels = {m: line.get_label() for m, line in _curves(ax).items()}
    assert labels == {4: f"m = 4: ρ > {r4.rho_min:.3f}", 6: f"m = 6: ρ > {r6.rho_min:.3f}"}
    marks = sorted(float(line.get_xdata()[0]) for line in _markers(ax, "D"))
    assert marks == sorted([r4.rho_min, r6.rho_min])


def test_optimistic_ties_below_one_half_never_lose_so_nothing_is_marked() -> None:
    ax = plot.correlation_figure(p_values=[0.2]).axes[0]
    assert sorted(_curves(ax)) == [3, 4, 5, 7, 11, 51]  # the default sizes
    assert all(c.get_label().endswith(": every ρ < 1") for c in _curves(ax).values())
    assert _markers(ax, "D") == []


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"m_values": [0, 3]}, r"swarm sizes must be in 1\.\.10000, got \[0, 3\]"),
        ({"m_values": [MAX_M + 1]}, r"swarm sizes must be in 1\.\.10000"),
        ({"p_values": [0.1, 1.0]}, r"error probabilities p must be in \(0, 1\)"),
        ({"p_values": [0.0]}, r"must be in \(0, 1\)"),
        ({"tie": "own"}, "tie policy 'own' has no closed form; use one of optimistic"),
    ],
)
def test_bad_arguments_are_input_errors(kwargs: dict, match: str) -> None:
    with pytest.raises(InputError, match=match):
        plot.correlation_figure(**kwargs)


# ------------------------------------------------------------------ with a sweep
@pytest.fixture(scope="module")
def corr_sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A small fast-engine sweep over m x rho (p = 0.2) on grid10."""
    out = tmp_path_factory.mktemp("sweeps") / "corr"
    scn = load_scenario(SCENARIOS / "grid10.yaml", ["run.engine=fast", "errors.recognition=0.2"])
    grid = {"swarm.size": (3, 4), "errors.correlation": (0.0, 0.3, 0.8)}
    assert batch.run_sweep(scn, grid, replications=60, out_dir=out, workers=1).ok
    return out


def test_a_sweep_adds_its_simulated_gains_with_intervals(corr_sweep: Path) -> None:
    df = plot.load_summary(corr_sweep)
    fig = plot.correlation_figure(summary=df)
    (ax,) = fig.axes
    assert ax.get_title() == "p = 0.2 (ties: optimistic)"
    assert sorted(_curves(ax)) == [3, 4]  # the sweep's sizes
    points = _markers(ax, "o")
    assert len(points) == 2
    e = "recognition_decision_error"
    for line in points:
        m = 3 if line.get_color() == _curves(ax)[3].get_color() else 4
        rows = df[df["swarm.size"] == m].sort_values("errors.correlation")
        np.testing.assert_allclose(line.get_xdata(), rows["errors.correlation"])
        np.testing.assert_allclose(line.get_ydata(), (1.0 - rows[e]) / 0.8, rtol=1e-12)
    gains = simulated_gain(df)
    assert list(gains.columns) == ["m", "p", "rho", "gain", "gain_lo", "gain_hi"]
    assert len(gains) == 6
    # a higher error is a lower gain: the interval's ends swap
    ordered = df.sort_values(["swarm.size", "errors.correlation"])
    np.testing.assert_allclose(gains["gain_lo"], (1.0 - ordered[f"{e}_hi"].to_numpy()) / 0.8)
    np.testing.assert_allclose(gains["gain_hi"], (1.0 - ordered[f"{e}_lo"].to_numpy()) / 0.8)
    assert bool((gains["gain_lo"] <= gains["gain"]).all())
    assert bool((gains["gain"] <= gains["gain_hi"]).all())


def test_a_sweep_fixes_the_sizes_and_must_vary_the_correlation(
    corr_sweep: Path, tmp_path: Path
) -> None:
    df = plot.load_summary(corr_sweep)
    with pytest.raises(InputError, match="m_values and p_values only without one"):
        plot.correlation_figure([3], summary=df)
    with pytest.raises(InputError, match="the sweep does not vary the error correlation"):
        plot.correlation_figure(summary=df[df["errors.correlation"] == 0.3])
    other = df.assign(**{"radio.loss": np.where(df["swarm.size"] == 3, 0.0, 0.5)})
    with pytest.raises(InputError, match=r"the sweep also varies radio\.loss"):
        plot.correlation_figure(summary=other)
    with pytest.raises(InputError, match="lacks column"):
        plot.correlation_figure(summary=df.drop(columns=["recognition_decision_error_lo"]))


def test_the_cli_draws_theory_or_a_sweep(
    corr_sweep: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "c.png"
    argv = ["plot", "--kind", "correlation", "--m", "3,5", "--p", "0.1,0.3", "-o", str(out)]
    assert main([*argv, "--tie", "pessimistic"]) == 0
    assert out.stat().st_size > 15_000
    swept = tmp_path / "s.svg"
    assert main(["plot", str(corr_sweep), "--kind", "correlation", "-o", str(swept)]) == 0
    assert swept.is_file()
    capsys.readouterr()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--p", "0.1,1.2"], "--p: 1.2 is not in (0, 1); give error probabilities in (0, 1)"),
        (["SWEEP", "--m", "3"], "--m: with RESULTS the swarm sizes and p of --kind correlation"),
        (["--metric", "segment"], "--metric applies only to --kind error-vs-m"),
        (["--log"], "--log applies only to --kind error-vs-m, not to --kind correlation"),
    ],
)
def test_the_cli_refuses_what_does_not_apply(
    extra: list[str],
    message: str,
    corr_sweep: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    out = tmp_path / "c.png"
    extra = [str(corr_sweep) if a == "SWEEP" else a for a in extra]
    assert main(["plot", "--kind", "correlation", "-o", str(out), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert message in err
    assert not out.exists()
