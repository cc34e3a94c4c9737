"""Whether the mission of replication 0 can be planned: the check ``mavsim validate`` adds.

The schema (:mod:`mavsim.scenario`) checks keys and their combinations without building
anything; this module builds a local terrain and draws the landmarks and the mission of
replication 0 with the run's own code (:func:`mavsim.sim.prepare.prepare`). It sits above
the engines so that the scenario package stays a leaf.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mavsim.errors import InputError, MavsimError, Problem, TerrainError
from mavsim.scenario import SECTIONS, is_local_terrain, schema

if TYPE_CHECKING:
    from mavsim.scenario import Scenario

__all__ = ["check_mission_feasible"]


def _problem_for(scenario: Scenario, exc: Exception, fallback_key: str) -> Problem:
    """Point a terrain/landmark/mission error at the key its message names."""
    message = str(exc).strip() or type(exc).__name__
    key = fallback_key
    head, sep, rest = message.partition(": ")
    if sep and head in schema():
        key, message = head, rest
    file, line, col = scenario.locations.get(
        key, scenario.locations.get(fallback_key, (scenario.source or "<scenario>", None, None))
    )
    if key not in scenario.locations and key.split(".")[0] in SECTIONS:
        # a key left at its default: point at its section, if the file has one
        for k, loc in scenario.locations.items():
            if k.startswith(key.split(".")[0] + ".") and loc[1] is not None:
                file, line, col = loc
                break
    return Problem(file, line, col, key, message)


def check_mission_feasible(scenario: Scenario) -> list[Problem]:
    """Draw the landmarks and mission of replication 0 as a run does, and report failures.

    Only local terrains are checked (grids and files); a terrain that would be downloaded
    is skipped, so validation never touches the network.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    list of Problem
        Empty if the mission can be planned; otherwise one problem at the key that the
        failure concerns (``mission.segments`` for a plan the landmark graph cannot hold).
    """
    if not is_local_terrain(scenario.terrain):
        return []
    # heavy imports (networkx, osmnx) only when a terrain is really built; the plan is
    # drawn by the run's own owner (Prepared.plan), with the run's streams
    from mavsim.sim.prepare import prepare
    from mavsim.sim.streams import streams_for
    from mavsim.terrain import load_terrain

    try:
        terrain = load_terrain(scenario.terrain)
    except MavsimError as exc:
        if isinstance(exc, InputError) and not isinstance(exc, TerrainError):
            raise  # the environment's fault (MAVSIM_TERRAIN_CACHE), not the scenario's
        return [
            _problem_for(
                scenario, exc, "terrain.file" if scenario.terrain.file else "terrain.kind"
            )
        ]
    streams = streams_for(scenario, 0)
    try:
        prepared = prepare(scenario, terrain=terrain, draw_mission=False)
        lgraph = prepared.landmark_graph(streams)
    except MavsimError as exc:
        return [_problem_for(scenario, exc, "landmarks.select")]
    try:
        prepared.mission_for(streams, lgraph)
    except MavsimError as exc:
        key = "mission.landmarks" if scenario.mission.kind == "explicit" else "mission.segments"
        return [_problem_for(scenario, exc, key)]
    return []
