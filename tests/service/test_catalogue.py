"""GET /v1/models and /v1/experiments describe what can be submitted."""


def test_models_list_dimensions_and_defaults(sqlite_service):
    with sqlite_service.client() as http:
        models = {m["name"]: m for m in http.get("/v1/models").json()["models"]}
    assert {"pendulum", "linear"} <= set(models)
    assert models["pendulum"]["state_dim"] == 2 and models["pendulum"]["action_dim"] == 1
    linear_params = {p["name"]: p for p in models["linear"]["params"]}
    assert "A" in linear_params and "B" in linear_params
    assert all("default" in p for m in models.values() for p in m["params"])


def test_experiments_list_the_stilman_recipe(sqlite_service):
    with sqlite_service.client() as http:
        names = [e["name"] for e in http.get("/v1/experiments").json()["experiments"]]
    assert "stilman2005_pendulum" in names


def test_openapi_documents_the_job_union(sqlite_service):
    with sqlite_service.client() as http:
        schema = http.get("/openapi.json").json()
    assert "/v1/jobs/{job_id}/artifacts/{name}/slice" in schema["paths"]
    assert {"DPJobSpec", "ExperimentJobSpec"} <= set(schema["components"]["schemas"])
