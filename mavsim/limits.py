"""Bounds on every size that user input controls, checked before anything is allocated.

A few characters of input (``swarm.size: 1-100000000``, ``--grid p=0-1:1e-9``) must not
turn into gigabytes. Every bound here is documented in docs/architecture.md ("Limits and
the error path") and in the messages that refuse a request. Where the bound is memory, the
request's memory is estimated and compared with :func:`memory_limit_bytes`, which
``$MAVSIM_MEMORY_LIMIT_GB`` raises on a big machine.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sized

from mavsim.errors import InputError

__all__ = [
    "MAX_DPI",
    "MAX_FRAMES",
    "MAX_GRID_CELLS",
    "MAX_REPLICATIONS",
    "MAX_SEED",
    "MAX_SWARM_SIZE",
    "MAX_VALUES",
    "check_count",
    "check_grid_cells",
    "check_memory",
    "format_bytes",
    "memory_limit_bytes",
]

#: Values of one ``--grid`` / ``sweep:`` key, or of one ``theory`` range.
MAX_VALUES = 10_000
#: Cells of a sweep (the product of the value counts of its keys).
MAX_GRID_CELLS = 100_000
#: Replications of a run, of a sweep cell, and ``--max-replications``.
MAX_REPLICATIONS = 1_000_000_000
#: Largest root seed: seeds are 63-bit (0 <= seed < 2**63).
MAX_SEED = 2**63 - 1
#: MAVs in one swarm.
MAX_SWARM_SIZE = 100_000
#: Frames of a replay and its resolution (dots per inch of a 7.2 x 4.8 inch frame).
MAX_FRAMES = 10_000
MAX_DPI = 600
#: Default memory a single request may plan to use (GB), unless $MAVSIM_MEMORY_LIMIT_GB.
DEFAULT_MEMORY_LIMIT_GB = 4.0
MEMORY_ENV = "MAVSIM_MEMORY_LIMIT_GB"


def format_bytes(n: float) -> str:
    """``1.2 GB``, ``340 MB``, ``12 kB`` (decimal units)."""
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} bytes"


def memory_limit_bytes() -> float:
    """The memory one request may plan to use: ``$MAVSIM_MEMORY_LIMIT_GB`` (default 4 GB).

    Raises
    ------
    InputError
        If the variable is not a positive number.
    """
    return positive_env(MEMORY_ENV, DEFAULT_MEMORY_LIMIT_GB, "gigabytes") * 1e9


def positive_env(name: str, default: float, unit: str) -> float:
    """The positive finite number in environment variable `name`, or `default` if unset.

    Raises
    ------
    InputError
        If the variable is set to anything but a positive finite number (of `unit`).
    """
    text = os.environ.get(name, "").strip()
    if not text:
        return default
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"{name} must be a positive number of {unit}; got {text!r}")
    return value


def check_memory(needed_bytes: float, what: str, hint: str) -> None:
    """Refuse a request whose estimated memory exceeds :func:`memory_limit_bytes`.

    Parameters
    ----------
    needed_bytes : float
        The estimate.
    what : str
        The request in the user's words, e.g. ``"a 1000 x 1000 grid with all landmarks"``.
    hint : str
        What to lower, e.g. ``"lower terrain.rows or terrain.cols"``.
    """
    limit = memory_limit_bytes()
    if needed_bytes > limit:
        raise InputError(
            f"{what} needs about {format_bytes(needed_bytes)} of memory; at most "
            f"{format_bytes(limit)} here; {hint} (or raise {MEMORY_ENV})"
        )


def check_count(count: float, limit: int, what: str, hint: str, unit: str = "values") -> None:
    """Refuse ``count`` items when it exceeds ``limit`` (before building any of them)."""
    if not count <= limit:
        shown = f"{count:.3g}" if isinstance(count, float) else f"{count:,}"
        raise InputError(f"{what} gives {shown} {unit}; at most {limit:,} allowed; {hint}")


def check_grid_cells(grid: Mapping[str, Sized], what: str = "the sweep grid") -> None:
    """Refuse a grid of more than :data:`MAX_GRID_CELLS` cells before any is expanded."""
    cells = math.prod(len(v) for v in grid.values())
    shape = " x ".join(f"{len(v)} {k}" for k, v in grid.items())
    check_count(cells, MAX_GRID_CELLS, f"{what} ({shape})", "sweep fewer values per key", "cells")
