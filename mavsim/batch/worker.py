"""What a worker does: simulate one chunk and write (or return) its shard."""

from __future__ import annotations

import hashlib
import json
import os
import stat
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from mavsim.analysis import rate_sums
from mavsim.batch.chunks import ChunkOutcome, ChunkTask
from mavsim.batch.store import shard_table
from mavsim.errors import MavsimError

if TYPE_CHECKING:
    from mavsim.scenario import Scenario


#: Per-process cache of prepared terrains (terrain, landmark graph, next hops): a worker
#: mostly receives consecutive chunks of one cell. Small, to keep memory flat.
_PREPARED: dict[str, Any] = {}
_PREPARED_MAX = 4


def _prepare_key(scenario: Scenario) -> str:
    """What :func:`mavsim.sim.prepare.prepare` depends on, as a hash.

    Terrain, landmarks, mission, energy and model; the root seed only when it draws a
    landmark set or a plan shared by all replications. Cells that differ elsewhere (e.g.
    ``swarm.size``, the errors) share one prepared terrain, as ``Prepared`` allows.
    """
    from mavsim.scenario import scenario_to_dict
    from mavsim.sim.streams import plan_seed_of

    data = scenario_to_dict(scenario)
    lm, mission = scenario.landmarks, scenario.mission
    seeded = (lm.select == "random" and not lm.per_replication) or not mission.per_replication
    key = {k: data[k] for k in ("model", "terrain", "landmarks", "mission", "energy")}
    key["seed"] = plan_seed_of(scenario) if seeded else None  # the plan streams' root
    # the terrain file as it is now: in a long-lived process (a notebook, the Python
    # API) a map edited between two sweeps must be read again, so that its terrain hash
    # changes and a resume refuses it
    key["file"] = _file_state(scenario.terrain.file)
    text = json.dumps(key, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def _file_state(path: str | None) -> list[list[Any]] | None:
    """Size and modification time of a terrain file, or of each file of a terrain folder
    (a legacy map); None without a file or when it cannot be read (loading says why)."""
    if path is None:
        return None
    try:
        root = os.stat(path)
        if not stat.S_ISDIR(root.st_mode):
            return [["", root.st_size, root.st_mtime_ns]]
        with os.scandir(path) as entries:
            files = sorted((e.name, e.stat()) for e in entries if e.is_file())
    except OSError:
        return None
    return [[name, st.st_size, st.st_mtime_ns] for name, st in files]


def _prepared_for(scenario: Scenario) -> Any:
    from mavsim.sim.prepare import prepare

    key = _prepare_key(scenario)
    prepared = _PREPARED.pop(key, None)
    if prepared is None:
        while len(_PREPARED) >= _PREPARED_MAX:
            _PREPARED.pop(next(iter(_PREPARED)))  # least recently used first
        prepared = prepare(scenario)
    _PREPARED[key] = prepared  # (re)inserted last: the most recently used
    return prepared


def run_chunk(task: ChunkTask) -> ChunkOutcome:
    """Simulate one chunk and write (or return) its shard. Runs in a worker.

    Raises
    ------
    MavsimError
        If the engine does not return exactly the requested replications.
    """
    from mavsim.record_columns import replication_indices, sorted_by_replication
    from mavsim.records import write_parquet_atomic
    from mavsim.sim import simulate

    t0 = time.perf_counter()
    c = task.chunk
    prepared = _prepared_for(task.scenario)
    if task.terrain_hash is not None and prepared.terrain_hash != task.terrain_hash:
        # e.g. the map file was edited while the sweep ran: never mix two maps in a cell
        raise MavsimError(
            f"the terrain changed during the sweep (hash {prepared.terrain_hash[:12]}, "
            f"the sweep's {task.terrain_hash[:12]})"
        )
    result = simulate(
        task.scenario,
        replications=range(c.first, c.last + 1),
        engine=task.engine,
        prepared=prepared,
    )
    # the fast engine's records stay columns: sorted, checked and tabled without objects
    records = sorted_by_replication(result.records)
    got = replication_indices(records)
    if not np.array_equal(got, np.arange(c.first, c.last + 1)):
        raise MavsimError(
            f"engine returned replications {got[:3].tolist()}... for {c.first}-{c.last}"
        )
    table = shard_table(records, task)
    rec = rate_sums(table, task.target_metric)
    if task.shard_path is not None:
        write_parquet_atomic(table, task.shard_path)
        out_table = None
    else:
        out_table = table
    return ChunkOutcome(c, len(records), rec, time.perf_counter() - t0, out_table)
