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
    # -- validation: DES cases whose code path a default-tier DES case keeps, and long
    # variants of what a cheaper default-tier test proves (suite cost, issue 20)
    "tests/validation/test_validation_unequal.py::"
    "test_one_vote_matches_the_closed_form[p1-random-majority-des]": (
        "tests/validation/test_validation_unequal.py::test_one_vote_matches_the_closed_form",
        "the DES's Poisson-binomial majority (p0, 5 MAVs, random ties; p2, 4 MAVs, an even "
        "swarm's optimistic tie); this case's even swarm with random ties is the tie path every "
        "scenario shares (test_validation_paper's random ties)",
    ),
    "tests/validation/test_validation_unequal.py::"
    "test_one_vote_matches_the_closed_form[p3-optimistic-majority-des]": (
        "tests/validation/test_validation_unequal.py::test_one_vote_matches_the_closed_form",
        "the DES's Poisson-binomial majority with optimistic ties (p2, 4 MAVs) and random ties "
        "(p0); the 3-MAV swarm adds no code path",
    ),
    "tests/validation/test_validation_unequal.py::"
    "test_one_vote_matches_the_closed_form[p4-random-majority-des]": (
        "tests/validation/test_validation_unequal.py::test_one_vote_matches_the_closed_form",
        "the DES's Poisson-binomial majority with random ties (p0) and optimistic ties (p2); a "
        "certain MAV (p = 0) is a certain vote only under the weighted rule, kept by "
        "p4-random-weighted-des",
    ),
    "tests/validation/test_validation_unequal.py::"
    "test_one_vote_matches_the_closed_form[p0-random-weighted-des]": (
        "tests/validation/test_validation_unequal.py::test_one_vote_matches_the_closed_form",
        "the DES's weighted vote with random ties (p4, a certain vote among 3) and with a "
        "weighted tie settled optimistically (p3); the fast engine keeps this very case",
    ),
    "tests/validation/test_validation_unequal.py::"
    "test_one_vote_matches_the_closed_form[p1-random-weighted-des]": (
        "tests/validation/test_validation_unequal.py::test_one_vote_matches_the_closed_form",
        "the DES's weighted vote with random ties (p4) and optimistic ties (p3, a weighted tie of"
        " probability 0.1125); the fast engine keeps this very case",
    ),
    "tests/validation/test_validation_unequal.py::"
    "test_one_vote_matches_the_closed_form[p2-optimistic-weighted-des]": (
        "tests/validation/test_validation_unequal.py::test_one_vote_matches_the_closed_form",
        "the DES's weighted vote with optimistic ties on a tie that counts (p3) and with random "
        "ties (p4); the fast engine keeps this very case",
    ),
    "tests/validation/test_validation_unequal.py::"
    "test_a_distribution_gives_the_binomial_of_its_mean_for_one_decision[des]": (
        "tests/validation/test_validation_unequal.py::"
        "test_a_distribution_gives_the_binomial_of_its_mean_for_one_decision",
        "the fast engine's Beta draws against the binomial of their mean; the DES's own Beta path"
        " is test_a_distribution_draws_from_its_own_stream_only[des] (each replication flies "
        "exactly as the list of its drawn p_i) with the list's DES path held to theory by "
        "test_one_vote_matches_the_closed_form[p0-random-majority-des]",
    ),
    "tests/validation/test_validation_paper.py::test_decision_errors_equal_pm_qm[7]": (
        "tests/validation/test_validation_paper.py::test_decision_errors_equal_pm_qm",
        "p_m and q_m of the DES's majority for m = 1 to 5 (odd and even, 1,200 replications "
        "each); m = 7 runs the same vote, and the slow exhaustive grid has m up to 21",
    ),
    "tests/validation/test_validation_paper.py::test_decision_errors_equal_pm_qm[10]": (
        "tests/validation/test_validation_paper.py::test_decision_errors_equal_pm_qm",
        "p_m and q_m of the DES's majority for m = 1 to 5 (odd and even, 1,200 replications "
        "each); m = 10 runs the same vote, and the slow exhaustive grid has m up to 21",
    ),
    "tests/validation/test_validation_paper.py::"
    "test_random_ties_make_even_m_behave_like_m_minus_1[4]": (
        "tests/validation/test_validation_paper.py::"
        "test_random_ties_make_even_m_behave_like_m_minus_1",
        "random ties of an even swarm against the closed form (m = 2: every disagreement is a "
        "tie); m = 4 ties in the same code",
    ),
    "tests/validation/test_validation_paper.py::test_shared_advice_error_stays_q[10]": (
        "tests/validation/test_validation_paper.py::test_shared_advice_error_stays_q",
        "a shared sign keeps the advice error q and recognition keeps p_m (m = 1 and m = 5); m = "
        "10 reads the same one sign",
    ),
    "tests/validation/test_validation_paper.py::test_error_rises_monotonically_with_loss": (
        "tests/unit/test_recovery.py::test_planned_quorum_detects_a_loss_rate_applied_short",
        "the DES under independent loss 0.5 against the exact binomial mixture at m = 15 (a loss"
        " applied at 0.7 of its rate fails it by 11 standard errors; the m = 5 planned and heard"
        " mixture tests are too weak for that); test_isolated_mavs_decide_alone[loss-1] keeps"
        " loss 1 and test_mission_success_equals_plan_success loss 0",
    ),
    "tests/unit/test_recovery.py::test_backtrack_no_trap_on_the_paris_legacy_map": (
        "tests/unit/test_recovery.py::test_backtrack_escapes_the_triangle_trap",
        "no run is trapped after a false confirmation (the same fault, built on a triangle that "
        "reaches it 25 times in 3,000 runs; the slow test replays the issue on the paris map)",
    ),
    "tests/unit/test_recovery.py::test_planned_quorum_cannot_tell_neighbours_from_nobody": (
        "tests/unit/test_recovery.py::test_planned_quorum_decides_alone_with_or_without_neighbours",
        "near (2.01 m) and far (1.99 m) lines fly the same outcomes, messages are heard only "
        "near, and the success is that of five lone MAVs within 4 standard errors (400 "
        "replications; the slow test pins the issue's 2,000 and their 55,268 messages)",
    ),
    "tests/unit/test_recovery.py::test_backtrack_matches_its_closed_form[1-2-3000]": (
        "tests/unit/test_recovery.py::test_backtrack_matches_its_closed_form",
        "backtrack's success against backtrack_success(k, p_m, q_m, R) (m = 3, R = 1, 1,000 "
        "replications); the single MAV with R = 2 walks the same retry count",
    ),
    "tests/validation/test_validation_correlation.py::"
    "test_majority_vote_matches_beta_binomial[4-0.3-0.25-des]": (
        "tests/validation/test_validation_correlation.py::test_majority_vote_matches_beta_binomial",
        "the DES's common error probability against the beta-binomial majority (m = 5, rho 0.3, "
        "and rho = 1, where every MAV errs together); the fast engine keeps this case",
    ),
    "tests/validation/test_validation_correlation.py::"
    "test_majority_vote_matches_beta_binomial[7-0.1-0.6-des]": (
        "tests/validation/test_validation_correlation.py::test_majority_vote_matches_beta_binomial",
        "the DES's common error probability against the beta-binomial majority (m = 5, rho 0.3, "
        "and rho = 1, where every MAV errs together); the fast engine keeps this case",
    ),
    "tests/validation/test_validation_byzantine.py::"
    "test_vote_matches_byzantine_theory[7-3-0.05-collude-optimistic-des]": (
        "tests/validation/test_validation_byzantine.py::test_vote_matches_byzantine_theory",
        "the DES's colluding liars with optimistic ties (m = 5, f = 1) and random liars with "
        "random ties (m = 6, f = 2) against the exact theory; the fast engine keeps this case",
    ),
    "tests/validation/test_validation_java.py::"
    "test_move_accuracy_per_degree_equals_plurality_accuracy[3]": (
        "tests/validation/test_validation_java.py::"
        "test_move_accuracy_per_degree_equals_plurality_accuracy",
        "the move accuracy per degree against plurality_accuracy for m = 1, 2, 4 and 5 (the slow "
        "exhaustive grid has m up to 30)",
    ),
    "tests/validation/test_validation_java.py::"
    "test_move_accuracy_per_degree_equals_plurality_accuracy[10]": (
        "tests/validation/test_validation_java.py::"
        "test_move_accuracy_per_degree_equals_plurality_accuracy",
        "the move accuracy per degree against plurality_accuracy for m = 1, 2, 4 and 5 (the slow "
        "exhaustive grid has m up to 30)",
    ),
    # processes, pools, clusters, timeouts: waits for a real deadline at its default
    "tests/unit/test_terrain_download.py::test_silent_server_times_out_within_10_s": (
        "tests/unit/test_terrain_download.py::test_the_default_timeouts_are_the_documented_ones",
        "osmnx's reads wait 6 s, not its own 180 s, without MAVSIM_OSM_TIMEOUT_S (the value, "
        "in process; it fails with 180 when the setting is dropped), and "
        "test_silent_server_times_out_at_a_lowered_deadline runs the same silent server "
        "with a deadline of 1 s; the slow test waits the default 6 s for real",
    ),
    # validation and recovery, round 2 (suite cost, issue 20)
    "tests/validation/test_validation_paper.py::test_mission_success_equals_plan_success[4]": (
        "tests/validation/test_validation_paper.py::test_mission_success_equals_plan_success",
        "m = 1, 3 and 5 keep the per-replication plans and the product over five segments; "
        "the four-MAV optimistic-tie decision errors that enter m = 4's product are checked "
        "by test_decision_errors_equal_pm_qm[4] (1,200 replications of the same DES)",
    ),
}


def in_slow_tier(nodeid: str) -> bool:
    """Whether a test (or one case of a parametrized test) is listed in :data:`SLOW_TIER`."""
    return nodeid in SLOW_TIER or base_id(nodeid) in SLOW_TIER


def base_id(nodeid: str) -> str:
    """A node id without its parameters (``test_x[a]`` -> ``test_x``)."""
    return nodeid.split("[", 1)[0]
