"""The reproduction's sweeps and :func:`reproduce`, which writes every artefact."""

from __future__ import annotations

import functools
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from mavsim.errors import InputError
from mavsim.paper.figures import figure5, figure6
from mavsim.paper.maps import (
    M_VALUES,
    MAPS,
    P_VALUES,
    QUICK_MAPS,
    QUICK_REPLICATIONS,
    REPLICATIONS,
    SEED,
    PaperMap,
    java_scenario,
    paper_maps,
    paper_scenario,
    paper_segments,
    shared_data_dir,
    skipped_maps,
)
from mavsim.paper.report import ReportInputs, render_report
from mavsim.paper.tables import FIGURE3_M, gain_table, optimum_table, write_csv

if TYPE_CHECKING:
    import pandas as pd

    from mavsim.scenario import Scenario


@dataclass
class PaperResult:
    """What :func:`reproduce` wrote.

    Attributes
    ----------
    out_dir : Path
        The output folder.
    report : Path
        ``REPORT.md``.
    figures, tables : list of Path
        Every figure and table file.
    summaries : dict
        ``(model, map) -> DataFrame``: the sweep summaries behind Figures 5 and 6.
    wall_s : float
        Wall time (s).
    """

    out_dir: Path
    report: Path
    figures: list[Path] = field(default_factory=list)
    tables: list[Path] = field(default_factory=list)
    summaries: dict[tuple[str, str], pd.DataFrame] = field(default_factory=dict)
    wall_s: float = 0.0
    replications_run: int = 0
    replications_total: int = 0


def _sweep_over_m(
    make: Callable[[float], Scenario],
    folder: Path,
    replications: int,
    m_values: Sequence[int],
    p_values: Sequence[float],
    workers: int | None,
    counts: dict[str, int],
) -> pd.DataFrame:
    """One sweep over m per p = q (the grid is a product, p = q is not), concatenated.

    ``counts["run"]`` and ``counts["total"]`` are increased by the replications simulated
    now and by all replications of the sweeps (resumed ones included).
    """
    import pandas as pd

    from mavsim import batch

    frames = []
    for p in p_values:
        scn = make(p)
        out = folder / f"p{p:g}"
        result = batch.run_sweep(
            scn,
            {"swarm.size": tuple(int(m) for m in m_values)},
            replications=replications,
            out_dir=out,
            workers=workers,
            resume=(out / batch.MANIFEST_FILE).is_file(),
        )
        if not result.ok:
            lines = "; ".join(batch.iter_failures(result))
            raise InputError(f"paper: sweep {out} failed: {lines}")
        df = result.summary.copy()
        df["errors.recognition"] = p
        df["errors.advice"] = p
        frames.append(df)
        counts["run"] = counts.get("run", 0) + int(result.replications_run)
        counts["total"] = counts.get("total", 0) + int(df["replications"].sum())
    return pd.concat(frames, ignore_index=True)


@dataclass
class _Sweeper:
    """Runs the sweeps of the reproduction into `folder`, counting replications."""

    folder: Path
    replications: int
    seed: int
    workers: int | None
    say: Callable[[str], None]
    counts: dict[str, int] = field(default_factory=dict)

    def sweep_map(
        self, pmap: PaperMap, tie: str, k: int
    ) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
        """The three sweeps of one map: ``mavsim-java``, ``paper`` under abort and reroute.

        `tie` is the ``mavsim-java`` sweeps' tie policy (for the log), `k` the ``paper``
        model's plan length.
        """
        reps, seed = self.replications, self.seed
        cells = len(M_VALUES) * len(P_VALUES)
        runs = (
            (
                "java",
                f"mavsim-java model ({tie} ties)",
                functools.partial(java_scenario, pmap, replications=reps, seed=seed),
            ),
            (
                "paper",
                f"paper model (k = {k})",
                functools.partial(paper_scenario, pmap, replications=reps, segments=k, seed=seed),
            ),
            (
                "paper-reroute",
                f"paper model with reroute (k = {k})",
                functools.partial(
                    paper_scenario,
                    pmap,
                    replications=reps,
                    segments=k,
                    on_error="reroute",
                    seed=seed,
                ),
            ),
        )
        frames = []
        for label, what, make in runs:
            self.say(f"{pmap.name}: {what}, {cells} cells x {reps}")
            folder = self.folder / f"{label}-{pmap.name}"
            frames.append(
                _sweep_over_m(make, folder, reps, M_VALUES, P_VALUES, self.workers, self.counts)
            )
        java, paper, reroute = frames
        paper["segments"] = reroute["segments"] = k
        return java, paper, reroute


def reproduce(
    out_dir: str | os.PathLike[str],
    *,
    quick: bool = False,
    replications: int | None = None,
    maps: Sequence[str] | None = None,
    workers: int | None = None,
    log: Callable[[str], None] | None = None,
    seed: int = SEED,
) -> PaperResult:
    """Regenerate the paper's tables and figures and write ``REPORT.md`` into `out_dir`.

    Parameters
    ----------
    out_dir : path-like
        Output folder (created); sweeps already in it are resumed.
    quick : bool
        Fewer replications (:data:`QUICK_REPLICATIONS`) and maps (:data:`QUICK_MAPS`).
    replications : int, optional
        Replications per cell (overrides the default of the mode).
    maps : sequence of str, optional
        Maps to sweep (default: all of :data:`MAPS` that are available).
    workers : int, optional
        Worker processes of each sweep (default: all cores).
    log : callable, optional
        Called with one line per step (the CLI prints them on stderr).
    seed : int
        Root seed of every sweep (default :data:`SEED`, the bundled scenarios'); another
        seed sweeps into folders of its own.

    Returns
    -------
    PaperResult
    """
    from mavsim import plot

    t0 = time.perf_counter()
    say = log or (lambda _msg: None)
    out = Path(out_dir)
    default = QUICK_REPLICATIONS if quick else REPLICATIONS
    reps = int(default if replications is None else replications)  # 0 is an error, not unset
    if reps < 1:
        raise InputError(f"replications: {reps}; give at least 1")
    shared = shared_data_dir()
    chosen = paper_maps(shared, maps or (QUICK_MAPS if quick else MAPS))
    if not chosen:
        raise InputError(
            "paper: none of the maps asked for is available; the street maps need the "
            "shared reference data (set MAVSIM_SHARED_DATA)"
        )
    result = PaperResult(out_dir=out, report=out / "REPORT.md")
    tables, figures = out / "tables", out / "figures"

    say("theory tables and Figure 3")
    gain_rows = gain_table()
    opt_rows = optimum_table()
    result.tables += [
        write_csv(gain_rows, tables / "gain.csv"),
        write_csv(opt_rows, tables / "optimum.csv"),
    ]
    result.figures.append(plot.save_figure(plot.gain_figure(FIGURE3_M), figures / "figure3.png"))

    sweeps = out / ("sweeps-quick" if quick else "sweeps") / f"r{reps}"
    if seed != SEED:  # resumed sweeps must have been run with the same seed
        sweeps = sweeps.with_name(f"r{reps}-seed{seed}")
    sweeper = _Sweeper(sweeps, reps, seed, workers, say)
    segments: dict[str, int] = {}
    ties: dict[str, str] = {}
    for pmap in chosen:
        segments[pmap.name] = k = paper_segments(pmap, seed)
        ties[pmap.name] = java_scenario(pmap, P_VALUES[0], reps, seed).decision.tie_break
        java, paper, reroute = sweeper.sweep_map(pmap, ties[pmap.name], k)
        result.summaries[("mavsim-java", pmap.name)] = java
        result.summaries[("paper", pmap.name)] = paper
        result.summaries[("paper-reroute", pmap.name)] = reroute
        result.figures.append(figure5(java, paper, pmap, figures / f"figure5-{pmap.name}.png"))
        result.figures.append(
            figure6(java, paper, reroute, pmap, figures / f"figure6-{pmap.name}.png")
        )
        for model, df in (("java", java), ("paper", paper), ("paper-reroute", reroute)):
            path = tables / f"sweep-{model}-{pmap.name}.csv"
            df.to_csv(path, index=False)
            result.tables.append(path)

    result.wall_s = time.perf_counter() - t0
    result.replications_run = sweeper.counts.get("run", 0)
    result.replications_total = sweeper.counts.get("total", 0)
    text = render_report(
        ReportInputs(
            quick=quick,
            replications=reps,
            maps=chosen,
            skipped=skipped_maps(shared, maps or (QUICK_MAPS if quick else MAPS)),
            ties=ties,
            shared=shared,
            gain_rows=gain_rows,
            opt_rows=opt_rows,
            summaries=result.summaries,
            segments=segments,
            figures=result.figures,
            wall_s=result.wall_s,
            reps_run=result.replications_run,
            reps_total=result.replications_total,
            seed=seed,
        )
    )
    tmp = result.report.with_suffix(".md.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, result.report)
    say(f"wrote {result.report}")
    return result
