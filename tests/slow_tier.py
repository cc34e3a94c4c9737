"""Tests that run in the slow tier only (``make test-slow``), each with the cheaper test
of the default tier that guards the same fault.

A test is listed here, rather than marked in its own file, when it is an end-to-end
variant of a check the default tier already makes more cheaply: ``tests/conftest.py``
marks every test listed here ``slow`` at collection, and ``tests/unit/test_slow_tier.py``
checks that each sibling exists and stays in the default tier.
"""

from __future__ import annotations

#: node id (a whole test, or one case ``test_x[case]``) -> (its sibling in the default
#: tier, what the sibling keeps guarding).
SLOW_TIER: dict[str, tuple[str, str]] = {
    "tests/regression/test_sweep_integrity.py::"
    "test_a_second_sweep_on_a_locked_folder_exits_2_naming_the_pid": (
        "tests/unit/test_batch.py::test_the_folder_lock_is_exclusive_and_released",
        "the folder lock refuses a second holder, names the pid, is released (in process; "
        "the slow test adds two real processes, 4,000 replications and kill -9)",
    ),
    "tests/regression/test_paper.py::test_fresh_clone_compares_the_regenerated_grids": (
        "tests/regression/test_paper.py::test_reproduce_smoke",
        "reproduce() writes every artefact from real sweeps (one map; the slow test runs "
        "both regenerated grids without the shared data)",
    ),
    "tests/regression/test_sweep_cluster.py::test_a_worker_killed_mid_sweep_changes_no_row": (
        "tests/regression/test_sweep_dask.py::test_dask_reschedules_a_chunk_whose_worker_died",
        "a Dask worker that dies mid-chunk changes no row (a local cluster; the slow test "
        "kills the worker process of an external cluster from outside)",
    ),
    "tests/regression/test_sweep_cluster.py::"
    "test_losing_the_scheduler_ends_the_sweep_within_30_s_with_a_resume_hint": (
        "tests/regression/test_sweep_cluster.py::"
        "test_losing_every_worker_ends_the_sweep_with_a_resume_hint",
        "a cluster that goes away ends the sweep with the resume hint, the finished chunks "
        "kept (the slow test loses the scheduler itself and times the end)",
    ),
    "tests/regression/test_sweep_dask.py::test_dask_scheduler_address_gives_identical_rows": (
        "tests/regression/test_sweep_dask.py::test_dask_local_cluster_gives_identical_rows",
        "a Dask sweep gives the rows of the process pool (the same executor; the slow test "
        "starts its own cluster and connects by address)",
    ),
    "tests/regression/test_sweep_integrity.py::"
    "test_a_damaged_shard_is_named_by_report_and_run_again_by_resume[truncated]": (
        "tests/regression/test_sweep_integrity.py::"
        "test_a_damaged_shard_is_named_by_report_and_run_again_by_resume",
        "an unreadable shard is named by report and run again by resume (its garbage and "
        "wrong-schema cases stay in the default tier; truncation fails the same read)",
    ),
    "tests/regression/test_validate_agrees_with_run.py::"
    "test_validate_and_run_agree_for_300_seeds": (
        "tests/regression/test_validate_agrees_with_run.py::"
        "test_validate_and_run_agree_for_100_seeds",
        "validate accepts exactly the seeds whose replication 0 runs, in every mode (100 "
        "seeds: the old fault disagreed on 37 of 300; the slow test checks all 300)",
    ),
    # processes, pools, clusters, timeouts: waits for a real deadline at its default
    "tests/unit/test_terrain_download.py::test_silent_server_times_out_within_10_s": (
        "tests/unit/test_terrain_download.py::test_the_default_timeouts_are_the_documented_ones",
        "osmnx's reads wait 6 s, not its own 180 s, without MAVSIM_OSM_TIMEOUT_S (the value, "
        "in process; it fails with 180 when the setting is dropped), and "
        "test_silent_server_times_out_at_a_lowered_deadline runs the same silent server "
        "with a deadline of 1 s; the slow test waits the default 6 s for real",
    ),
}


def in_slow_tier(nodeid: str) -> bool:
    """Whether a test (or one case of a parametrized test) is listed in :data:`SLOW_TIER`."""
    return nodeid in SLOW_TIER or base_id(nodeid) in SLOW_TIER


def base_id(nodeid: str) -> str:
    """A node id without its parameters (``test_x[a]`` -> ``test_x``)."""
    return nodeid.split("[", 1)[0]
