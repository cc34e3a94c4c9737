"""Draw docs/figures/energy-on-error.png: energy per MAV against m under each on_error.

Run from the repository root: ``python docs/figures/energy_on_error.py``. Three small
sweeps of scenarios/grid10.yaml (m x p, 60 replications per cell) with abort, backtrack
and reroute; one panel each, from the same plotting code as ``mavsim plot energy-vs-m``
(the closed form dashed where it holds: abort).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from mavsim import batch, plot
from mavsim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
POLICIES = ("abort", "backtrack", "reroute")


def main() -> Path:
    """Run the sweeps and write the figure; return its path."""
    grid = {"swarm.size": (1, 3, 5, 7, 9), "errors.recognition+errors.advice": (0.1, 0.3)}
    out = ROOT / "docs" / "figures" / "energy-on-error.png"
    with tempfile.TemporaryDirectory() as tmp, plot.plot_style():
        fig = plot.new_figure(8.4, 3.0)
        axes = fig.subplots(1, len(POLICIES))
        for ax, policy in zip(axes, POLICIES, strict=True):
            scn = load_scenario(
                ROOT / "scenarios" / "grid10.yaml",
                [f"decision.on_error={policy}"],
            )
            folder = Path(tmp) / policy
            batch.run_sweep(scn, grid, replications=60, out_dir=folder, workers=1)
            plot.draw_energy_vs_m(ax, plot.load_summary(folder), legend=policy == "abort")
            note = plot.ON_ERROR_NOTES[policy].replace(": ", ":\n")
            ax.set_title(f"on_error: {policy}; {note}", fontsize=7)
        plot.save_figure(fig, out)
    return out


if __name__ == "__main__":
    print(main())
