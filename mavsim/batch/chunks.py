"""The units of work of a sweep: chunks of replications, and what a worker gets and reports."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import pyarrow as pa

from mavsim.analysis import RateSums

if TYPE_CHECKING:
    from mavsim.scenario import Scenario


#: The default metric whose interval ``target_ci`` drives (``target_metric``).
TARGET_METRIC = "mission_success"


# -- chunks --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Chunk:
    """Replications ``first..last`` (inclusive) of one cell."""

    cell: int
    first: int
    last: int

    @property
    def size(self) -> int:
        """Number of replications."""
        return self.last - self.first + 1

    @property
    def shard_name(self) -> str:
        """File name of its shard."""
        return f"chunk-{self.cell}-{self.first}-{self.last}.parquet"


# -- running one chunk (in a worker) ---------------------------------------------------------


@dataclass(frozen=True)
class ChunkTask:
    """Everything a worker needs to run one chunk (picklable).

    ``shard_path`` None means: return the table to the parent, which writes it.
    """

    chunk: Chunk
    seed: int
    values: tuple[tuple[str, Any], ...]
    grid_types: tuple[tuple[str, str], ...]
    scenario: Scenario
    engine: str
    shard_path: str | None
    cell_key: str = ""
    scenario_hash: str = ""
    terrain_hash: str | None = None
    attempt: int = 0
    target_metric: str = TARGET_METRIC

    def describe(self) -> str:
        """Cell, values, seed and replications, for error messages."""
        vals = ", ".join(f"{k}={v}" for k, v in self.values) or "no grid"
        c = self.chunk
        return f"cell {c.cell} ({vals}), seed {self.seed}, replications {c.first}-{c.last}"


@dataclass(frozen=True)
class ChunkOutcome:
    """What a finished chunk reports to the parent: counters, never all rows."""

    chunk: Chunk
    rows: int
    recognition: RateSums  # the target-ci metric's sums over the chunk's replications
    wall_s: float
    table: pa.Table | None = None


@dataclass(frozen=True)
class ChunkFailure:
    """A chunk that raised (or whose worker kept dying)."""

    chunk: Chunk
    seed: int
    values: dict[str, Any]
    error: str
    disk_full: bool = False

    def __str__(self) -> str:
        vals = ", ".join(f"{k}={v}" for k, v in self.values.items()) or "no grid"
        c = self.chunk
        return (
            f"chunk failed: cell {c.cell} ({vals}), seed {self.seed}, "
            f"replications {c.first}-{c.last}: {self.error}"
        )
