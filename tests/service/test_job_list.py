"""GET /v1/jobs: the summary view a poll uses, and pages through the whole table."""

import base64
from concurrent.futures import ThreadPoolExecutor

import pytest
from sqlalchemy import text

from storage import jobs
from storage.db import session_for
from storage.migrate import upgrade
from storage.models import Job, utcnow
from tests.conftest import LINEAR_MIN_TIME, wait_status


def test_a_summary_list_leaves_out_results_and_artifacts(service):
    with service.client() as http:
        job_id = http.post("/v1/jobs", json=LINEAR_MIN_TIME).json()["id"]
        wait_status(http, job_id, {"succeeded", "failed"})
        full = next(j for j in http.get("/v1/jobs").json()["jobs"] if j["id"] == job_id)
        summary = next(j for j in http.get("/v1/jobs", params={"view": "summary"}).json()["jobs"]
                       if j["id"] == job_id)
    assert full["result"]["converged"] is True and full["artifacts"]
    assert set(full) - set(summary) == {"result", "artifacts"}
    assert {k: full[k] for k in summary} == summary


def test_pages_reach_every_job_in_order(service):
    with service.client() as http:
        for _ in range(3):
            http.post("/v1/jobs", json=LINEAR_MIN_TIME)
        every = [j["id"] for j in http.get("/v1/jobs", params={"limit": 1000}).json()["jobs"]]
        for key in ("before", "cursor"):
            paged, start = [], None
            while True:
                body = http.get("/v1/jobs", params={"limit": 2, "view": "summary",
                                                    **({key: start} if start else {})}).json()
                paged += [j["id"] for j in body["jobs"]]
                assert (body["next"] is None) == (len(paged) == len(every))   # none empty
                if body["next"] is None:
                    break
                start = body["jobs"][-1]["id"] if key == "before" else body["next"]
            assert paged == every and len(every) >= 3, key
        # found by probing (2026-12-25): a full last page had a `next` to an empty page
        assert http.get("/v1/jobs", params={"limit": len(every)}).json()["next"] is None
        response = http.get("/v1/jobs", params={"before": "no-such-job"})
        assert response.status_code == 422 and "before: no job 'no-such-job'" in response.text
        nul = base64.urlsafe_b64encode(b"2024-01-01T00:00:00|a\x00b").decode()  # a 500 on Postgres
        for bad in ("no-such-cursor", "!!", "bm90IGEgY3Vyc29y", nul):
            response = http.get("/v1/jobs", params={"cursor": bad})
            assert response.status_code == 422 and "cursor: not a cursor" in response.text, bad
        response = http.get("/v1/jobs", params={"cursor": body["next"] or "x", "before": every[0]})
        assert response.status_code == 422 and "not both" in response.text


def test_a_page_cursor_outlives_the_deletion_of_the_job_it_follows(service):
    """Found by probing (2026-12-25): ``before=<id>`` of a job deleted since answered 422, so
    the dashboard went back to the first page when someone deleted the last job of a page."""
    with service.client() as http:
        ids = [http.post("/v1/jobs", json=LINEAR_MIN_TIME).json()["id"] for _ in range(4)]
        for job_id in ids:
            wait_status(http, job_id, {"succeeded"})
        listed = [j["id"] for j in http.get("/v1/jobs", params={"limit": 1000}).json()["jobs"]]
        first = http.get("/v1/jobs", params={"limit": 2}).json()
        assert [j["id"] for j in first["jobs"]] == listed[:2]
        assert http.delete(f"/v1/jobs/{listed[1]}").status_code == 200
        second = http.get("/v1/jobs", params={"limit": 2, "cursor": first["next"]})
        assert second.status_code == 200, second.text
        assert [j["id"] for j in second.json()["jobs"]] == listed[2:4]
        assert http.get("/v1/jobs", params={"before": listed[1]}).status_code == 422


def test_deletes_of_one_job_sent_together_are_one_200_and_404s(service):
    """Found by probing (2026-12-25): a delete that lost the race to another said the job was
    "no longer finished" (409), which a client that retries takes for a conflict, or failed
    with a 500 while it summed the sizes of files the other delete was removing."""
    with service.client() as http:
        for _ in range(3):
            job_id = http.post("/v1/jobs", json=LINEAR_MIN_TIME).json()["id"]
            wait_status(http, job_id, {"succeeded"})
            with ThreadPoolExecutor(6) as pool:
                codes = sorted(pool.map(lambda _: http.delete(f"/v1/jobs/{job_id}").status_code,
                                        range(6)))
            assert codes == [200] + [404] * 5, codes


def test_the_sdk_reads_every_page_by_its_cursor(service):
    from strider import Client

    with service.client() as http:
        for _ in range(3):
            http.post("/v1/jobs", json=LINEAR_MIN_TIME)
        every = [j["id"] for j in http.get("/v1/jobs", params={"limit": 1000}).json()["jobs"]]
    with Client(service.url, token="") as client:
        page = client.jobs(limit=2, view="summary")
        assert [j.id for j in page] == every[:2] and page.next
        assert [j.id for j in client.jobs(limit=2, cursor=page.next)] == every[2:4]
        assert [j.id for j in client.all_jobs(page_size=2, view="summary")] == every


def test_a_filtered_list_reads_its_page_off_an_index(tmp_path):
    """Found by probing (2026-12-20): a list filtered by status or kind sorted every matching
    job (27–146 ms at 20,000 jobs, against 1.1 ms unfiltered)."""
    url = f"sqlite:///{tmp_path / 'plan.sqlite'}"
    upgrade(url)
    with session_for(url) as session:
        for column, value in (("status", "succeeded"), ("kind", "dp")):
            plan = " ".join(str(row[-1]) for row in session.execute(text(
                f"EXPLAIN QUERY PLAN SELECT id FROM jobs WHERE {column} = :v "
                "ORDER BY created_at DESC, id DESC LIMIT 100"), {"v": value}))
            assert f"ix_jobs_{column}_created_at" in plan and "TEMP B-TREE" not in plan, plan
        assert jobs.list_jobs(session, status="succeeded") == []


def test_a_finished_job_is_deleted_with_its_files_and_a_running_or_read_one_is_kept(service):
    from tests.service.test_resume import MEDIUM_SOLVE

    with service.client() as http:
        done = http.post("/v1/jobs", json=LINEAR_MIN_TIME).json()["id"]
        wait_status(http, done, {"succeeded"})
        folder = service.data_dir / "artifacts" / done
        assert any(folder.rglob("*.json"))

        # a job not finished that reads it (a recipe's source, a continue_from) keeps it
        with session_for(service.database_url) as session:    # running on no worker of ours
            reader = Job(kind="experiment", spec={"kind": "experiment", "params": {"job": done}},
                         spec_hash="h", status="running", worker="a-worker-elsewhere",
                         heartbeat_at=utcnow(), created_at=utcnow(), attempts=1, retries=0)
            session.add(reader)
            session.commit()
            reader = reader.id
        response = http.delete(f"/v1/jobs/{done}")
        assert response.status_code == 409, response.text
        assert f"read by 1 job(s) not finished: {reader} (running)" in response.json()["detail"]
        with session_for(service.database_url) as session:
            assert jobs.finish(session, reader, "a-worker-elsewhere", "failed", error="test")

        response = http.delete(f"/v1/jobs/{done}")
        assert response.status_code == 200, response.text
        assert response.json()["bytes_freed"] > 0
        assert not folder.exists()
        assert http.get(f"/v1/jobs/{done}").status_code == 404
        assert done not in {j["id"] for j in http.get("/v1/jobs").json()["jobs"]}
        assert http.delete(f"/v1/jobs/{done}").status_code == 404

        running = http.post("/v1/jobs", json=MEDIUM_SOLVE).json()["id"]
        wait_status(http, running, {"running"})
        response = http.delete(f"/v1/jobs/{running}")
        assert response.status_code == 409 and "cancel it first" in response.json()["detail"]
        http.post(f"/v1/jobs/{running}/cancel")
        wait_status(http, running, {"cancelled"})
        assert http.delete(f"/v1/jobs/{running}").status_code == 200


def test_a_job_whose_source_was_deleted_before_it_started_says_so(tmp_path):
    """Found by reading (2026-12-20): a source deleted between a job's submission and its
    start (the delete's check for readers cannot see a job not yet stored) failed the job
    with "job X has no artifact(s) ['theta', 'x0']", as if the source had never had them."""
    from storage.settings import Settings
    from workers.tasks import load_inputs, pi2_continuation

    settings = Settings(data_dir=tmp_path)
    settings.ensure_dirs()
    upgrade(settings.database_url)
    for read in (lambda: load_inputs(settings, "gone", ["theta"]),
                 lambda: pi2_continuation(settings, "gone")):
        with pytest.raises(ValueError, match=r"^job gone, which this job reads, no longer exists"):
            read()
