"""GET /v1/models and /v1/experiments describe what can be submitted."""


def test_models_list_dimensions_and_defaults(sqlite_service):
    with sqlite_service.client() as http:
        models = {m["name"]: m for m in http.get("/v1/models").json()["models"]}
    assert {"pendulum", "linear"} <= set(models)
    assert models["pendulum"]["state_dim"] == 2 and models["pendulum"]["action_dim"] == 1
    linear_params = {p["name"]: p for p in models["linear"]["params"]}
    assert "A" in linear_params and "B" in linear_params
    assert all("default" in p for m in models.values() for p in m["params"])


def test_the_ddp_models_and_their_mjcf_are_listed_and_served(sqlite_service):
    import mujoco
    import numpy as np

    with sqlite_service.client() as http:
        body = http.get("/v1/models").json()
        ddp = {m["name"]: m for m in body["ddp_models"]}
        assert ddp["five_link"]["state_units"] == ["rad"] * 5 + ["rad/s"] * 5
        assert ddp["swing_leg"]["controls"] == ["hip", "knee"]
        assert ddp["swing_leg"]["params"]["thigh_mass"] == 0.43
        exported = {m["name"] for m in body["mjcf_models"]}
        assert exported == {"five_link", "swing_leg", "rabbit"}
        for name, joints in (("five_link", 5), ("swing_leg", 2), ("rabbit", 5)):
            response = http.get(f"/v1/models/{name}/mjcf")
            assert response.status_code == 200 and "xml" in response.headers["content-type"]
            model = mujoco.MjModel.from_xml_string(response.text)
            assert model.nq == joints and model.ngeom == joints   # geoms to look at
        # the parameters and RABBIT's options reach the file
        heavy = http.get("/v1/models/swing_leg/mjcf", params={"params": '{"thigh_mass": 0.9}'})
        assert mujoco.MjModel.from_xml_string(heavy.text).body_mass[1] == 0.9
        floating = http.get("/v1/models/rabbit/mjcf",
                            params={"floating": "true", "damping": "false"}).text
        model = mujoco.MjModel.from_xml_string(floating)
        assert model.nq == 7 and np.all(model.dof_damping == 0)
        for path, params, status, reason in (
                ("hexapod", {}, 404, "no MJCF for model 'hexapod'"),
                ("swing_leg", {"params": "{"}, 422, "params: not JSON"),
                ("swing_leg", {"params": '{"wings": 2}'}, 422, "no parameter 'wings'"),
                ("swing_leg", {"floating": "true"}, 422, "takes no option(s) ['floating']"),
                ("rabbit", {"params": '{"masses": [1, 2]}'}, 422, "'masses' needs 3"),
                ("rabbit", {"params": "[1]"}, 422, "must be an object"),
                # found by probing (2026-12-20): the 422 quoted sys.set_int_max_str_digits
                ("rabbit", {"params": '{"a": 1' + "0" * 5000 + "}"}, 422, "too long to read")):
            response = http.get(f"/v1/models/{path}/mjcf", params=params)
            assert response.status_code == status and reason in response.text, response.text


def test_experiments_list_the_stilman_recipe(sqlite_service):
    with sqlite_service.client() as http:
        names = [e["name"] for e in http.get("/v1/experiments").json()["experiments"]]
    assert "stilman2005_pendulum" in names


def test_openapi_documents_the_job_union(sqlite_service):
    with sqlite_service.client() as http:
        schema = http.get("/openapi.json").json()
    assert "/v1/jobs/{job_id}/artifacts/{name}/slice" in schema["paths"]
    assert {"DPJobSpec", "ExperimentJobSpec"} <= set(schema["components"]["schemas"])
