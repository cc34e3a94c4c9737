"""Draw docs/figures/connectivity.png: mission success per quorum rule under a short radio.

Run from the repository root: ``python docs/figures/connectivity.py``. One sweep of
scenarios/grid10.yaml with a disk radio and the MAVs in a line 2 m apart (p = q = 0.2):
decision.quorum x radio.range_m x swarm.size, 200 replications per cell, drawn by the
same code as ``mavsim plot --kind connectivity``.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from mavsim import batch, plot
from mavsim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]


def main() -> Path:
    """Run the sweep and write the figure; return its path."""
    grid = {
        "decision.quorum": ("planned", "alive", "heard"),
        "radio.range_m": (1.5, 2.5, 4.5, 8.5),
        "swarm.size": (3, 5, 9),
    }
    scn = load_scenario(
        ROOT / "scenarios" / "grid10.yaml",
        [
            "radio.model=disk",
            "swarm.formation=line",
            "errors.recognition=0.2",
            "errors.advice=0.2",
        ],
    )
    out = ROOT / "docs" / "figures" / "connectivity.png"
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "connectivity"
        batch.run_sweep(scn, grid, replications=200, out_dir=folder, workers=1)
        plot.plot_results(folder, "connectivity", out)
    return out


if __name__ == "__main__":
    print(main())
