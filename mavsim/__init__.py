"""mavsim: swarms of Micro Aerial Vehicles that navigate by landmarks and vote.

A discrete-event simulator (SimPy) of the model of Barbeau, Garcia-Alfaro, Kranakis and
Santos, "GPS-Free, Error Tolerant Path Planning for Swarms of Micro Aerial Vehicles with
Quality Amplification", Sensors 21(14):4731, 2021 (doi:10.3390/s21144731), with the
closed-form theory beside it.

The public API (docs/api.md)::

    import mavsim

    out = mavsim.run(mavsim.scenario_path("grid10"), replications=200, seed=7)
    out.records      # pandas DataFrame, one row per replication
    out.summary      # the numbers of ``mavsim run --json``
    mavsim.sweep(mavsim.scenario_path("grid10"), {"swarm.size": [1, 3, 5]}, out_dir="m135")
    mavsim.theory.majority_error(5, 0.2)

Every name of :data:`__all__` is loaded on first use, so ``import mavsim`` (and
``mavsim --help``) stays cheap: no numpy, scipy, osmnx or matplotlib until needed.
"""

from __future__ import annotations

import importlib
from importlib.metadata import PackageNotFoundError, version
from typing import TYPE_CHECKING, Any

try:
    __version__ = version("mavsim")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

if TYPE_CHECKING:  # what the names are, for type checkers ("X as X": a re-export)
    from mavsim import plot as plot
    from mavsim import theory as theory
    from mavsim.api import RunOutput as RunOutput
    from mavsim.api import SweepOutput as SweepOutput
    from mavsim.api import bundled_scenarios as bundled_scenarios
    from mavsim.api import load_scenario as load_scenario
    from mavsim.api import power_model as power_model
    from mavsim.api import report as report
    from mavsim.api import run as run
    from mavsim.api import scenario_path as scenario_path
    from mavsim.api import sweep as sweep
    from mavsim.errors import InputError as InputError
    from mavsim.errors import MavsimError as MavsimError

#: Public name -> the module that defines it (None: the name is that module itself).
_LAZY: dict[str, tuple[str, str | None]] = {
    "load_scenario": ("mavsim.api", "load_scenario"),
    "run": ("mavsim.api", "run"),
    "sweep": ("mavsim.api", "sweep"),
    "report": ("mavsim.api", "report"),
    "scenario_path": ("mavsim.api", "scenario_path"),
    "bundled_scenarios": ("mavsim.api", "bundled_scenarios"),
    "power_model": ("mavsim.api", "power_model"),
    "RunOutput": ("mavsim.api", "RunOutput"),
    "SweepOutput": ("mavsim.api", "SweepOutput"),
    "MavsimError": ("mavsim.errors", "MavsimError"),
    "InputError": ("mavsim.errors", "InputError"),
    "theory": ("mavsim.theory", None),
    "plot": ("mavsim.plot", None),
}

__all__ = ["__version__", *_LAZY]


def __getattr__(name: str) -> Any:
    """Load a public name on first use (PEP 562) and keep it."""
    try:
        module, attr = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'mavsim' has no attribute {name!r}") from None
    value = importlib.import_module(module)
    if attr is not None:
        value = getattr(value, attr)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
