"""A pi2 job through the Python client: learn a few updates, walk the test phase, then continue
the learning in a second job from the first one's gait (the Θ it tested) and final x0."""

import numpy as np

from core.models.rabbit import walk as W

TINY = {"kind": "pi2", "scenario": "flat", "updates": 2, "rollouts": 2, "steps": 30, "test_steps": 1}
# three updates whose cheapest noiseless rollout is update 2's: the gait is not the last Θ
FIRST = {**TINY, "updates": 3, "learned_gait": "best"}
SUMMARY = {"scenario", "model_error", "gait", "updates", "update_rule", "degree", "wall_s",
           "updates_per_s", "rollouts_per_s", "cost_initial", "cost_final", "cost_best",
           "best_update", "test", "continued_from", "job_id", "spec_hash", "code_version", "seed"}
TEST = {"steps_walked", "outcome", "speed_last_step", "speed_error", "delta_zero_sq", "cr",
        "v_zero_minus", "v_zero_max", "peak_torque", "mu_req", "avg_speed", "nec4", "nec5"}
TEST_ARRAYS = {"test_states", "test_torques", "test_contact_forces", "test_impacts"}


def test_pi2_job_learns_and_a_second_job_continues_it(client):
    job = client.submit(FIRST).wait(progress=False, timeout=240)
    assert job.data["kind"] == "pi2"
    summary = job.result
    assert SUMMARY <= set(summary), set(summary) ^ SUMMARY
    assert set(summary["test"]) == TEST
    assert (summary["scenario"], summary["gait"], summary["updates"], summary["degree"]) == ("flat", "G1", 3, 6)
    assert summary["continued_from"] is None and summary["seed"] == 0
    assert job.progress["update"] == 3 and job.progress["cost"] == summary["cost_final"]

    names = {a["name"] for a in job.artifacts}
    assert names == {"theta", "gait", "learning_curve", "rollout_costs", "rho", "x0"} | TEST_ARRAYS
    theta = job.artifact("theta")
    assert theta.array.shape == (4, 4, 7)
    gait = job.artifact("gait")
    assert gait.meta["attrs"]["update"] == summary["gait_update"] == summary["best_update"] == 2
    np.testing.assert_array_equal(gait.array, theta.array[2])
    assert theta.axes[1]["labels"] == ["q1", "q2", "q3", "q4"]
    curve = job.artifact("learning_curve").array
    assert curve.shape == (4,) and np.isfinite(curve).all()
    assert curve[0] == summary["cost_initial"] and curve[-1] == summary["cost_final"]
    assert job.artifact("rollout_costs").array.shape == (3, 2)
    assert job.artifact("rho").array.shape == (3,)
    x0 = job.artifact("x0").array
    assert x0.shape == (10,) and np.isfinite(x0).all()
    states = job.artifact("test_states")
    assert states.array.shape[1] == 10 and states.array.shape[0] >= 1
    assert states.axes[1]["labels"][5] == "q1_dot"
    torques = job.artifact("test_torques")
    # a walk that fails at a sample keeps that sample's torques, so one row per state
    failed_at_sample = summary["test"]["outcome"] in [W.OUTCOMES[o] for o in W.SAMPLE_FAILURES]
    assert torques.array.shape == (states.array.shape[0] - (0 if failed_at_sample else 1), 4)
    assert torques.meta["attrs"]["dt"] == states.meta["attrs"]["dt"] == 0.01

    follow = client.submit({**TINY, "continue_from": job.id, "seed": 1}).wait(progress=False, timeout=240)
    assert follow.result["continued_from"] == job.id
    assert follow.data["spec"]["continue_from"] == job.id
    np.testing.assert_array_equal(follow.artifact("theta").array[0], gait.array)
    # its first noiseless walk is the gait's from the first job's final x0
    assert follow.artifact("learning_curve").array[0] == summary["cost_gait"]


def test_wait_counts_a_pi2_jobs_updates_and_every_artifact_reads(client, capsys):
    """Found by probing (2026-12-20): the bar stayed at 0 (the progress's null iteration hid
    its update), and a test walk that fell before its first strike left `test_impacts` empty,
    which no read got past (a 500)."""
    job = client.submit(TINY).wait(progress=True, timeout=240)
    assert "2/2" in capsys.readouterr().err and job.progress["update"] == 2
    shapes = {a["name"]: client.job(job.id).artifact(a["name"]).array.shape for a in job.artifacts}
    assert shapes["test_impacts"][0] == job.result["test"]["steps_walked"]
