"""The paper reproduced end to end: tables, figures and a report (``mavsim paper``).

Barbeau, Garcia-Alfaro, Kranakis and Santos, "GPS-Free, Error Tolerant Path Planning for
Swarms of Micro Aerial Vehicles with Quality Amplification", Sensors 21(14):4731, 2021.
:func:`reproduce` writes into one folder:

- ``tables/``: the fractional gain ``(1 - p_m)/(1 - p)`` for m = 2..7 and the optimum
  (the p maximising the gain, by root finding) for m = 2..21, from :mod:`mavsim.theory`;
- ``figures/figure3.png``: the gain against p for m = 2..21, odd and even m in two panels;
- ``figures/figure5-<map>.png`` and ``figure6-<map>.png``: error and energy against the
  swarm size m in {1, 3, 5, 7, 10, 15, 20, 30} for p = q in {0.1, 0.2, 0.3}, from sweeps
  of the ``mavsim-java`` model (the original program) on the original maps, the published
  means of the original's runs drawn as points beside them (:mod:`mavsim.published`), and
  the same sweeps of the ``paper`` model (abort, and reroute for the energy);
- ``sweeps/``: the sweep folders (reusable: a second run resumes them);
- ``REPORT.md``: every table beside the values the paper prints, where they are known,
  every published cell beside the simulated one (z scores), and the differences explained.

One module per part, each importing only those before it:

========== =====================================================================
``maps``    the maps (original files or bundled grids), the swept scenarios, constants
``tables``  the closed-form tables (gain, optimum) and the m = 5 erratum
``figures`` Figures 5 and 6 of one map
``report``  ``REPORT.md``, every number through :mod:`mavsim.fmt`
``sweeps``  the sweeps over m and :func:`reproduce`
========== =====================================================================
"""

from __future__ import annotations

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
    shared_data_dir,
)
from mavsim.paper.report import SMOKE_BELOW
from mavsim.paper.sweeps import PaperResult, reproduce
from mavsim.paper.tables import (
    FIGURE3_M,
    GAIN_P_VALUES,
    PAPER_PRINTED,
    gain_table,
    m5_derivative,
    optimum_table,
)

__all__ = [
    "FIGURE3_M",
    "GAIN_P_VALUES",
    "MAPS",
    "M_VALUES",
    "PAPER_PRINTED",
    "P_VALUES",
    "QUICK_MAPS",
    "QUICK_REPLICATIONS",
    "REPLICATIONS",
    "SEED",
    "SMOKE_BELOW",
    "PaperMap",
    "PaperResult",
    "gain_table",
    "java_scenario",
    "m5_derivative",
    "optimum_table",
    "paper_maps",
    "paper_scenario",
    "reproduce",
    "shared_data_dir",
]
