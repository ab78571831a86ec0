"""A ddp job through the Python client: submit, wait, download the controls and costs."""

import math

import numpy as np

# Morimoto 2003 Sec. V's swing-leg movement in 60 steps of 5 ms, standard DDP.
SWING = {"kind": "ddp", "model": "swing_leg", "method": "ddp", "dt": 0.005, "steps": 60,
         "x0": [math.radians(15), 0.0, 0.0, 0.0],
         "x_goal": [math.radians(-20), math.radians(20), 0.0, 0.0],
         "P": [0.1] * 4, "R": [10.0, 10.0], "P_N": [5000.0, 5000.0, 10.0, 10.0]}


def test_ddp_job_lowers_its_cost_and_returns_the_controls(client):
    job = client.submit(SWING).wait(progress=False, timeout=240)
    assert job.data["kind"] == "ddp"
    u = job.artifact("u")
    assert u.array.shape == (60, 2)
    assert [a["name"] for a in u.axes] == ["step", "control"]
    assert u.axes[1]["labels"] == ["hip", "knee"]
    assert np.isfinite(u.array).all() and np.abs(u.array).max() > 0  # the controls start at zero
    costs = job.artifact("costs").array
    assert costs.shape == (job.result["iterations"] + 1,)
    assert costs[-1] < costs[0]
    assert costs[-1] == job.result["cost_final"] and costs[0] == job.result["cost_initial"]
    # standard DDP has no disturbance player
    assert {"x", "u", "gains", "costs"} <= {a["name"] for a in job.artifacts}
    assert "w" not in {a["name"] for a in job.artifacts}


def test_the_ddp_models_and_their_mjcf_through_the_client(client):
    import mujoco

    assert {m["name"] for m in client.ddp_models()} == {"five_link", "swing_leg"}
    text = client.mjcf("five_link", {"friction": [0.1, 0.2, 0.3, 0.4]})
    assert list(mujoco.MjModel.from_xml_string(text).dof_damping) == [0.0, 0.1, 0.2, 0.3, 0.4]
    assert mujoco.MjModel.from_xml_string(client.mjcf("rabbit", floating=True)).nq == 7
