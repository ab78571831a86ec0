"""With STRIDER_API_TOKEN set, everything but health, the dashboard and the docs needs the token."""

import pytest

from tests.conftest import LINEAR_MIN_TIME, start_service

TOKEN = "s3cret-token"


@pytest.fixture(scope="module")
def guarded(tmp_path_factory):
    service = start_service(tmp_path_factory.mktemp("strider-auth"), {"STRIDER_API_TOKEN": TOKEN},
                            workers=0)
    yield service
    service.stop()


@pytest.mark.parametrize("method,path", [("GET", "/v1/jobs"), ("GET", "/v1/models"),
                                         ("GET", "/v1/experiments"), ("POST", "/v1/jobs"),
                                         ("GET", "/v1/jobs/x"), ("POST", "/v1/jobs/x/cancel"),
                                         ("GET", "/v1/jobs/x/events"), ("GET", "/v1/workers"),
                                         ("GET", "/v1/jobs/x/artifacts/value")])
def test_endpoints_need_the_token(guarded, method, path):
    with guarded.client() as http:
        assert http.request(method, path, json=LINEAR_MIN_TIME).status_code == 401
    with guarded.client("wrong") as http:
        assert http.request(method, path, json=LINEAR_MIN_TIME).status_code == 401


def test_token_grants_access_and_open_endpoints_stay_open(guarded):
    with guarded.client(TOKEN) as http:
        assert http.get("/v1/models").status_code == 200
        submitted = http.post("/v1/jobs", json=LINEAR_MIN_TIME)
        assert submitted.status_code == 202
        assert http.get(f"/v1/jobs/{submitted.json()['id']}").json()["status"] == "queued"
    with guarded.client() as http:
        assert http.get("/v1/health").status_code == 200
        assert http.get("/openapi.json").status_code == 200
        assert http.get("/docs").status_code == 200
        assert http.get("/").status_code == 200 and "<html" in http.get("/").text.lower()
