"""The maps of the reproduction and the scenarios swept on them (docs/compat.md).

The original maps are the Java MAVSIM files in ``<shared>/mavsim-java`` (``shared`` is
``$MAVSIM_SHARED_DATA``, else ``../shared/data`` next to the repository); without them the
sweeps run on the bundled 10 x 10 and 25 x 25 grids, which the original also used.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mavsim.errors import InputError

if TYPE_CHECKING:
    from collections.abc import Sequence

    from mavsim.scenario import Scenario

#: Swarm sizes of the paper's Figures 5 and 6.
M_VALUES: tuple[int, ...] = (1, 3, 5, 7, 10, 15, 20, 30)

#: Error probabilities p = q of Figures 5 and 6.
P_VALUES: tuple[float, ...] = (0.1, 0.2, 0.3)

#: Replications per cell of a full run (the published runs have 100), and of ``--quick``.
REPLICATIONS = 200
QUICK_REPLICATIONS = 10

#: The original maps (docs/model.md 3.4).
MAPS: tuple[str, ...] = ("grid10", "grid25", "carleton", "paris", "unicamp")

#: Maps of ``--quick``: the smallest grid and the smallest street map.
QUICK_MAPS: tuple[str, ...] = ("grid10", "unicamp")

#: Plan length k of the ``paper`` model's missions (shorter where a map's landmark graph
#: has no k-hop shortest path).
PAPER_SEGMENTS = 5

#: Root seed of every sweep of the reproduction: the bundled scenarios' (scenarios/*.yaml).
SEED = 20210714


def shared_data_dir() -> Path | None:
    """The shared reference data folder, or None when absent.

    ``$MAVSIM_SHARED_DATA`` (the data folder, or its ``mavsim-java`` subfolder) wins;
    otherwise ``../shared/data`` relative to the repository that holds this package.
    """
    env = os.environ.get("MAVSIM_SHARED_DATA")
    if env:
        root = Path(env).expanduser()
        if root.name == "mavsim-java":
            root = root.parent
        return root if (root / "mavsim-java").is_dir() else None
    root = Path(__file__).resolve().parents[2].parent / "shared" / "data"  # mavsim/paper/
    return root if (root / "mavsim-java").is_dir() else None


@dataclass(frozen=True)
class PaperMap:
    """One map of the reproduction.

    Attributes
    ----------
    name : str
        ``grid10``, ``grid25``, ``carleton``, ``paris`` or ``unicamp``.
    terrain : dict
        The scenario's ``terrain`` section.
    java_landmarks, paper_landmarks : dict
        The ``landmarks`` sections of the two models: the original drew 25% of grid nodes
        per run and used the marked landmarks of the street maps; the ``paper`` model's
        plans on grids use every node as a landmark (the paper's grid).
    source : str
        ``"legacy"`` (the original files) or ``"bundled"`` (a generated grid).
    """

    name: str
    terrain: dict[str, Any]
    java_landmarks: dict[str, Any]
    paper_landmarks: dict[str, Any]
    source: str


def paper_maps(shared: Path | None, names: Sequence[str] | None = None) -> list[PaperMap]:
    """The maps to sweep: the original files when ``shared`` holds them, else the grids."""
    grid_java = {"select": "random", "fraction": 0.25, "per_replication": True}
    out = []
    for name in names or MAPS:
        if name not in MAPS:
            raise InputError(f"paper: unknown map {name!r}; allowed: {', '.join(MAPS)}")
        is_grid = name.startswith("grid")
        folder = shared / "mavsim-java" / name if shared else None
        if folder is not None and (folder / "vertices.txt").is_file():
            terrain: dict[str, Any] = {"kind": "legacy", "file": str(folder)}
            source = "legacy"
        elif is_grid:
            n = int(name[4:])
            terrain = {"kind": "grid", "rows": n, "cols": n, "spacing_m": 100.0}
            source = "bundled"
        else:
            continue  # a street map needs the original file
        java_lm = grid_java if is_grid else {"select": "file"}
        paper_lm = {"select": "all"} if is_grid else {"select": "file"}
        out.append(PaperMap(name, terrain, java_lm, paper_lm, source))
    return out


def skipped_maps(shared: Path | None, names: Sequence[str] | None = None) -> dict[str, str]:
    """The maps of `names` that :func:`paper_maps` leaves out, each with the reason."""
    ran = {m.name for m in paper_maps(shared, names)}
    where = shared / "mavsim-java" if shared else None
    reason = (
        f"its original file {where}/<map>/vertices.txt is missing"
        if where
        else "a street map needs the original's files (the shared reference data "
        "mavsim-java/<map>/, found through $MAVSIM_SHARED_DATA or ../shared/data), which "
        "were not found"
    )
    return {n: reason for n in (names or MAPS) if n not in ran}


def java_scenario(pmap: PaperMap, p: float, replications: int, seed: int = SEED) -> Scenario:
    """The ``mavsim-java`` scenario of map `pmap` at p = q (the original program)."""
    from mavsim.scenario import scenario_from_dict

    return scenario_from_dict(
        {
            "name": f"paper-java-{pmap.name}",
            "model": "mavsim-java",
            "terrain": pmap.terrain,
            "landmarks": pmap.java_landmarks,
            "errors": {"recognition": p, "advice": p},
            "run": {"replications": replications, "seed": seed},
        },
        source=f"<paper:{pmap.name}>",
    )


def paper_segments(pmap: PaperMap, seed: int = SEED) -> int:
    """The plan length of the ``paper`` model on this map: 5, or the landmark diameter."""
    import networkx as nx

    from mavsim.scenario import scenario_from_dict
    from mavsim.sim.streams import plan_stream
    from mavsim.terrain import load_terrain
    from mavsim.terrain.landmarks import build_landmark_graph, select_landmarks

    scn = scenario_from_dict({"terrain": pmap.terrain, "landmarks": pmap.paper_landmarks})
    terrain = load_terrain(scn.terrain)
    marks = select_landmarks(terrain, scn.landmarks, plan_stream(seed, "landmarks"))
    lg = build_landmark_graph(terrain, marks, "straight")
    if lg.graph.number_of_nodes() < 2:
        raise InputError(f"paper: map {pmap.name} has fewer than two landmarks")
    return max(1, min(PAPER_SEGMENTS, int(nx.diameter(lg.graph))))


def paper_scenario(
    pmap: PaperMap,
    p: float,
    replications: int,
    segments: int,
    on_error: str = "abort",
    seed: int = SEED,
) -> Scenario:
    """The ``paper`` model's scenario of map `pmap` at p = q: k-segment plans, `on_error`."""
    from mavsim.scenario import scenario_from_dict

    return scenario_from_dict(
        {
            "name": f"paper-paper-{pmap.name}" + ("" if on_error == "abort" else f"-{on_error}"),
            "model": "paper",
            "terrain": pmap.terrain,
            "landmarks": pmap.paper_landmarks,
            "mission": {"kind": "path", "segments": segments, "flight": "straight"},
            "swarm": {"speed_mps": 5.0},
            "errors": {
                "recognition": p,
                "advice": p,
                "alternatives": "binary",
                "advice_scope": "per_mav",
            },
            "decision": {"rule": "majority", "tie_break": "optimistic", "on_error": on_error},
            "radio": {"model": "ideal"},
            "energy": {"model": "difranco2016"},
            "run": {"replications": replications, "seed": seed},
        },
        source=f"<paper:{pmap.name}>",
    )
