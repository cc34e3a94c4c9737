"""Draw docs/figures/correlation.png: the fractional gain against the error correlation.

Run from the repository root: ``python docs/figures/correlation.py``. The closed form
(``mavsim.theory_beyond.correlated_gain``) for m = 3, 5, 9 at p = 0.1 and 0.3, with the
simulated recognition gains of one sweep of scenarios/grid10.yaml (fast engine) over
errors.correlation x swarm.size x errors.recognition, 2000 replications per cell, drawn by
the same code as ``mavsim plot SWEEP --kind correlation``.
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
        "errors.correlation": (0.0, 0.05, 0.1, 0.2, 0.35, 0.5, 0.75),
        "swarm.size": (3, 5, 9),
        "errors.recognition": (0.1, 0.3),
    }
    scn = load_scenario(ROOT / "scenarios" / "grid10.yaml", ["run.engine=fast"])
    out = ROOT / "docs" / "figures" / "correlation.png"
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "correlation"
        batch.run_sweep(scn, grid, replications=2000, out_dir=folder, workers=1)
        plot.plot_results(folder, "correlation", out)
    return out


if __name__ == "__main__":
    print(main())
