"""What a new k-hop plan costs the fast engine (issue 18: 150 x 150 grids).

On a big map nearly every replication draws endpoints not met before. Their plans must
come from searches over the whole batch, not from a hop search and landmark-graph
lookups per plan; the plans of strings are built only when read. Only
``mavsim.models.paper.fast`` is imported, the engine's own entry to the sampler.
"""

from __future__ import annotations

import numpy as np
import pytest

from mavsim.mission import _plan_between
from mavsim.models.paper import fast as paper_fast
from mavsim.terrain.grid import grid_terrain
from mavsim.terrain.landmarks import LandmarkGraph, build_landmark_graph


def refuse(*args: object, **kwargs: object) -> None:
    raise AssertionError("a per-plan search or landmark-graph lookup")


def test_new_plans_need_no_per_plan_search_or_lookups(monkeypatch: pytest.MonkeyPatch) -> None:
    t = grid_terrain(40, 40, 100.0)
    lg = build_landmark_graph(t, sorted(t.graph.nodes))
    sampler = paper_fast._PathSampler.build(lg, 10)
    with monkeypatch.context() as patch:
        patch.setattr("mavsim.terrain.csgraph.hop_rows", refuse)
        patch.setattr(LandmarkGraph, "hop_distances", refuse)
        patch.setattr(LandmarkGraph, "length_m", refuse)
        patch.setattr(LandmarkGraph, "candidates", refuse)
        u = np.random.default_rng(8).random((400, 2))
        plans, (legs, n_adv, n_rec) = sampler.draw_many(u)
    assert len(plans) == 400
    assert legs.shape == n_adv.shape == n_rec.shape == (400, 10)
    # read afterwards, the plans are make_mission's and agree with the kernel's arrays
    index = {v: i for i, v in enumerate(lg.landmarks)}
    for row in range(0, 400, 7):
        plan = plans[row]
        s, e = plan.waypoints[0], plan.waypoints[-1]
        assert index[e] in sampler.targets[index[s]].tolist()
        assert plan.waypoints == tuple(_plan_between(lg, s, e, lg.hop_distances([s], 10)[0]))
        assert np.array_equal(legs[row], plan.leg_m)
        assert np.array_equal(n_adv[row], plan.n_adv)
        assert np.array_equal(n_rec[row], plan.n_rec)
