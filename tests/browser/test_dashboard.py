"""The dashboard in real headless Chromium: job list, submission form, heatmap, token prompt."""

import re
from pathlib import Path

import pytest
from playwright.sync_api import expect

from strider import Client
from strider.local import LocalService

REPO = Path(__file__).resolve().parents[2]

SCREENSHOT = "/tmp/strider-dashboard.png"


def row(page, job_id):
    return page.locator(f"[data-testid=job-row][data-job-id='{job_id}']")


def open_dashboard(page, url):
    page.goto(url + "/")
    expect(page.locator("[data-testid=model-select] option")).not_to_have_count(0)


def test_job_list_follows_a_job_to_succeeded(page, service, client, spec):
    open_dashboard(page, service.url)
    # about ten seconds of sweeps (the tolerance is out of reach, and at dt = 1 ms the residual
    # takes some 12 000 sweeps to reach the float32 tables' floor: max_iterations ends it), so
    # the one-second poll sees the progress move even when a busy CI machine slows each poll
    spec.update(grid={"lower": [-3, -3], "upper": [3, 3], "divisions": [201, 201]}, dt=0.001,
                tolerance=1e-12, max_iterations=6000)
    job = client.submit(spec)
    job_row = row(page, job.id)
    expect(job_row).to_have_count(1)
    # every distinct (status, progress text) the row shows, until it finishes
    seen = page.evaluate("""id => new Promise(resolve => {
        const seen = [];
        const look = () => {
          const r = document.querySelector(`[data-testid=job-row][data-job-id='${id}']`);
          const now = r && [r.dataset.status, r.cells[4].textContent.trim()];
          const last = seen[seen.length - 1];
          if (now && (!last || last[0] !== now[0] || last[1] !== now[1])) seen.push(now);
          if (now && ["succeeded", "failed", "cancelled"].includes(now[0])) resolve(seen);
          else setTimeout(look, 50);
        };
        look();
    })""", job.id)
    statuses = [status for status, _ in seen]
    assert statuses[-1] == "succeeded", seen
    running = {text for status, text in seen if status == "running" and text.startswith("it ")}
    assert len(running) >= 2, seen  # the progress moved while it ran
    expect(job_row.get_by_test_id("job-status")).to_have_text("succeeded")
    assert job_row.get_by_test_id("job-progress").evaluate("p => p.value / p.max") == 1
    expect(job_row).to_contain_text("it 6000")


def test_form_submits_a_job(page, service, client):
    open_dashboard(page, service.url)
    page.select_option("[data-testid=model-select]", "linear")
    page.fill("[name=grid-divisions-0]", "31")
    page.fill("[name=grid-divisions-1]", "21")
    page.select_option("[data-testid=cost-type]", "discounted")
    page.fill("[name=gamma]", "0.95")
    before = {j.id for j in client.jobs()}
    page.click("[data-testid=submit-button]")
    detail = page.get_by_test_id("job-detail")
    expect(detail).to_be_visible()
    expect(page.get_by_test_id("detail-title")).to_have_text(re.compile(r"Job \S+ · dp · succeeded"), timeout=60000)
    created = [j for j in client.jobs() if j.id not in before]
    assert len(created) == 1
    stored = created[0].data["spec"]
    assert stored["grid"]["divisions"] == [31, 21]
    assert stored["cost"]["type"] == "discounted" and stored["cost"]["gamma"] == pytest.approx(0.95)
    assert stored["model"]["params"]["A"] == [[0, 1], [0, 0]]
    expect(row(page, created[0].id)).to_have_count(1)


def test_form_submits_sampled_actions(page, service, client):
    open_dashboard(page, service.url)
    page.select_option("[data-testid=model-select]", "linear")
    page.select_option("[data-testid=action-mode]", "sampled")
    expect(page.get_by_test_id("action-sampling")).to_be_visible()
    assert page.is_disabled("[name=action-divisions-0]")
    page.fill("[name=action-samples]", "5")
    page.fill("[name=action-seed]", "7")
    page.fill("[name=grid-divisions-0]", "21")
    page.click("[data-testid=submit-button]")
    expect(page.get_by_test_id("detail-title")).to_have_text(re.compile(r"succeeded$"), timeout=60000)
    job_id = page.get_by_test_id("detail-title").text_content().split()[1]
    actions = client.job(job_id).data["spec"]["actions"]
    assert (actions["samples"], actions["seed"]) == (5, 7)
    assert actions.get("divisions") is None


def test_bad_input_shows_the_server_error(page, service, client):
    open_dashboard(page, service.url)
    page.select_option("[data-testid=model-select]", "linear")
    page.fill("[name=grid-lower-0]", "5")  # above upper (3)
    before = len(client.jobs())
    page.click("[data-testid=submit-button]")
    error = page.get_by_test_id("form-error")
    expect(error).to_be_visible()
    expect(error).to_contain_text("lower (5.0) must be below upper (3.0)")
    assert len(client.jobs()) == before
    page.fill("[name=grid-lower-0]", "-3")
    page.click("[data-testid=submit-button]")
    expect(error).to_be_hidden()


def test_the_form_ignores_hidden_sections_and_says_what_is_wrong(page, service, client):
    """Found by probing (2026-12-25): an invalid input in a hidden section blocked the form
    without a word; 1e400 went as null, B = [1] dropped the action table, a text/plain 500
    read "HTTP 500" and a pendulum angle's ±π was rounded to ±3.141593."""
    open_dashboard(page, service.url)
    page.select_option("[data-testid=model-select]", "linear")
    page.select_option("[data-testid=action-mode]", "sampled")
    page.fill("[name=action-samples]", "0")
    page.select_option("[data-testid=action-mode]", "grid")
    page.fill("[name=grid-divisions-0]", "21")
    page.fill("[name=grid-divisions-1]", "21")
    before = {j.id for j in client.jobs()}
    page.click("[data-testid=submit-button]")
    expect(page.get_by_test_id("detail-title")).to_have_text(re.compile(r"succeeded$"), timeout=60000)
    created = [j for j in client.jobs() if j.id not in before]
    assert len(created) == 1 and created[0].data["spec"]["actions"]["divisions"] == [3]
    error = page.get_by_test_id("form-error")
    for name, text, message in (("param-B", "[1]", "parameter B: a matrix is a list of rows"),
                                ("param-A", "[[1e400, 0], [0, 0]]", "parameter A: [[1e400, 0], [0, 0]] is not a finite number")):
        page.fill(f"[name={name}]", text)
        page.dispatch_event(f"[name={name}]", "change")
        page.click("[data-testid=submit-button]")
        expect(error).to_contain_text(message)
        expect(page.locator("[name^=action-lower-]")).to_have_count(1)
        page.fill(f"[name={name}]", "[[0], [1]]" if name == "param-B" else "[[0, 1], [0, 0]]")
    page.fill("[name=dt]", "")
    page.click("[data-testid=submit-button]")
    assert page.eval_on_selector("[name=dt]", "i => i.validity.valueMissing")   # the browser asks
    # the service's 422 marks the fields it names and focuses the first; a later submit clears them
    page.fill("[name=dt]", "0")
    page.select_option("[data-testid=cost-type]", "discounted")
    page.fill("[name=gamma]", "1.5")
    page.click("[data-testid=submit-button]")
    expect(error).to_contain_text("dt")
    expect(page.locator("[name=dt]")).to_have_attribute("aria-invalid", "true")
    expect(page.locator("[name=gamma]")).to_have_attribute("aria-invalid", "true")
    expect(page.locator("[name=gamma]")).to_be_focused()      # the first of them in the form
    page.fill("[name=dt]", "0.05")
    page.fill("[name=gamma]", "0.9")
    page.select_option("[data-testid=cost-type]", "min_time")
    page.route("**/v1/jobs", lambda route: route.fulfill(status=500, content_type="text/plain",
                                                       body="Internal Server Error")
               if route.request.method == "POST" else route.continue_())
    page.click("[data-testid=submit-button]")
    expect(error).to_have_text("Internal Server Error")
    expect(page.locator("[aria-invalid]")).to_have_count(0)
    page.unroute("**/v1/jobs")
    assert len([j for j in client.jobs() if j.id not in before]) == 1
    page.select_option("[data-testid=model-select]", "pendulum")
    assert float(page.input_value("[name=grid-upper-0]")) == 3.141592653589793


def test_form_follows_the_chosen_model(page, service, client):
    open_dashboard(page, service.url)
    pendulum = next(m for m in client.models() if m["name"] == "pendulum")
    page.select_option("[data-testid=model-select]", "pendulum")
    expect(page.get_by_test_id("grid-table")).to_contain_text(
        f"{pendulum['state_names'][0]} [{pendulum['state_units'][0]}]")
    assert page.is_checked("[name=grid-periodic-0]") == pendulum["periodic"][0]
    params = page.locator("[data-testid=model-params] input")
    expect(params).to_have_count(len(pendulum["params"]))
    first = pendulum["params"][0]
    assert params.first.input_value() == str(first["default"])
    # the model's suggested boxes become the grid and action defaults
    assert float(page.input_value("[name=grid-upper-1]")) == pendulum["state_bounds"]["upper"][1]
    assert float(page.input_value("[name=action-lower-0]")) == pendulum["action_bounds"]["lower"][0]
    # found by probing (2026-12-20): editing a parameter rebuilt the tables, so a typed
    # divisions count and target bound went back to their defaults unseen
    page.fill("[name=grid-divisions-0]", "21")
    page.fill("[name=target-lower-0]", "-0.5")
    page.fill(f"[name=param-{first['name']}]", "0.9")
    page.dispatch_event(f"[name=param-{first['name']}]", "change")
    assert page.input_value("[name=grid-divisions-0]") == "21"
    assert page.input_value("[name=target-lower-0]") == "-0.5"
    page.select_option("[data-testid=model-select]", "linear")
    page.fill("[name=param-A]", "[[0,1,0],[0,0,1],[0,0,0]]")
    page.dispatch_event("[name=param-A]", "change")
    expect(page.locator("[name^=grid-lower-]")).to_have_count(3)
    expect(page.get_by_test_id("grid-table")).to_contain_text("x2")


def canvas_stats(page):
    """Distinct colours in the plot area, and whether the margins hold dark (text) pixels."""
    return page.get_by_test_id("heatmap-canvas").evaluate("""c => {
        const ctx = c.getContext("2d");
        const plot = ctx.getImageData(80, 40, c.width - 180, c.height - 110).data;
        const colours = new Set();
        for (let k = 0; k < plot.length; k += 4 * 7) colours.add(`${plot[k]},${plot[k+1]},${plot[k+2]}`);
        const dark = (x, y, w, h) => {
          const d = ctx.getImageData(x, y, w, h).data;
          for (let k = 0; k < d.length; k += 4) if (d[k] < 100 && d[k+1] < 100 && d[k+2] < 100) return true;
          return false;
        };
        return {colours: colours.size, xTicks: dark(70, c.height - 50, c.width - 160, 45),
                yTicks: dark(0, 24, 66, c.height - 80), bar: dark(c.width - 60, 24, 60, c.height - 80)};
    }""")


def test_heatmap_of_a_finished_job(page, service, client, spec):
    job = client.submit(spec).wait(progress=False, timeout=120)
    open_dashboard(page, service.url)
    row(page, job.id).click()
    expect(page.get_by_test_id("detail-title")).to_contain_text("succeeded")
    canvas = page.get_by_test_id("heatmap-canvas")
    expect(canvas).to_have_attribute("data-artifact", "value")
    expect(canvas).to_have_attribute("data-x-label", "x0")
    expect(canvas).to_have_attribute("data-y-label", "x1")
    stats = canvas_stats(page)
    assert stats["colours"] > 10, stats  # a value function, not a flat fill
    assert stats["xTicks"] and stats["yTicks"] and stats["bar"], stats
    summary = page.get_by_test_id("result-summary")
    expect(summary).to_contain_text("iterations")
    expect(summary).to_contain_text(str(job.result["iterations"]))
    links = page.get_by_test_id("artifact-link")
    expect(links).to_have_count(len(job.data["artifacts"]))
    href = page.locator("[data-testid=artifact-link]", has_text="value").get_attribute("href")
    assert href == f"/v1/jobs/{job.id}/artifacts/value?format=npy"
    assert page.request.get(service.url + href).body()[:6] == b"\x93NUMPY"
    page.screenshot(path=SCREENSHOT, full_page=True)

    page.select_option("[data-testid=heatmap-artifact]", "basin")
    expect(canvas).to_have_attribute("data-artifact", "basin")
    assert canvas.get_attribute("data-max") == "1"
    page.select_option("[data-testid=heatmap-artifact]", "time")
    expect(canvas).to_have_attribute("data-title", "time [s]")
    # a policy's trailing action axis is a component, not a third grid axis to slide along
    page.select_option("[data-testid=heatmap-artifact]", "policy")
    expect(canvas).to_have_attribute("data-title", "policy: u0")
    expect(page.locator("[data-testid=heatmap-at] input")).to_have_count(0)
    assert canvas_stats(page)["colours"] >= 3  # the three actions -1, 0, 1
    expect(page.get_by_test_id("heatmap-message")).to_have_text("")

    # found by probing (2026-12-20): a slow slice that arrived after a newer choice was drawn
    # under the newer one's title
    page.evaluate("""() => {
        const plain = window.fetch;
        window.fetch = (url, options) => String(url).includes("/artifacts/time/slice")
          ? new Promise((resolve) => setTimeout(() => resolve(plain(url, options)), 1500))
          : plain(url, options);
    }""")
    page.select_option("[data-testid=heatmap-artifact]", "time")
    page.select_option("[data-testid=heatmap-artifact]", "policy")
    expect(canvas).to_have_attribute("data-title", "policy: u0")
    page.wait_for_timeout(2500)                       # the late time slice has come and gone
    expect(canvas).to_have_attribute("data-artifact", "policy")
    expect(canvas).to_have_attribute("data-title", "policy: u0")


def test_heatmap_swaps_axes_and_slices_a_3d_table(page, service, client, spec):
    spec.update(model={"name": "linear", "params": {"A": [[0, 1, 0], [0, 0, 0], [0, 0, -1]], "B": [[0], [1], [0]]}},
                grid={"lower": [-2, -2, -1], "upper": [2, 2, 1], "divisions": [11, 11, 5]},
                cost={"type": "min_time", "target": {"lower": [-0.5] * 3, "upper": [0.5] * 3}})
    job = client.submit(spec).wait(progress=False, timeout=120)
    open_dashboard(page, service.url)
    row(page, job.id).click()
    canvas = page.get_by_test_id("heatmap-canvas")
    expect(canvas).to_have_attribute("data-artifact", "value")
    sliders = page.locator("[data-testid=heatmap-at] input")
    expect(sliders).to_have_count(1)
    expect(page.get_by_test_id("heatmap-at")).to_contain_text("x2 = 0")
    page.select_option("[data-testid=heatmap-axis-y]", "2")
    expect(canvas).to_have_attribute("data-y-label", "x2")
    expect(page.get_by_test_id("heatmap-at")).to_contain_text("x1 = 0")


def answer_the_token_prompt(page, token_service):
    """Open the dashboard, see it ask for a token, give it; returns the prompt's locator."""
    page.goto(token_service.url + "/")
    prompt = page.get_by_test_id("token-form")
    expect(prompt).to_be_visible()
    page.fill("[data-testid=token-input]", token_service.token)
    page.click("[data-testid=token-save]")
    expect(prompt).to_be_hidden()
    return prompt


def test_token_prompt(page, token_service, spec):
    prompt = answer_the_token_prompt(page, token_service)
    expect(page.locator("[data-testid=model-select] option")).not_to_have_count(0)
    assert page.evaluate("localStorage.getItem('strider.token')") == token_service.token
    job = Client(token_service.url, token=token_service.token).submit(spec)
    expect(row(page, job.id)).to_have_attribute("data-status", "succeeded", timeout=60000)
    page.reload()  # the stored token is used without asking again
    expect(page.locator("[data-testid=model-select] option")).not_to_have_count(0)
    expect(prompt).to_be_hidden()
    row(page, job.id).click()
    expect(page.get_by_test_id("heatmap-canvas")).to_have_attribute("data-artifact", "value")
    # a plain link cannot send the bearer header; the page fetches the bytes itself
    with page.expect_download() as download:
        page.locator("[data-testid=artifact-link]", has_text="value").click()
    assert download.value.suggested_filename == f"{job.id}-value.npy"
    with open(download.value.path(), "rb") as f:
        assert f.read(6) == b"\x93NUMPY"


def test_a_401_that_arrives_after_the_token_is_saved_retries_without_asking(page, token_service):
    held = []

    def hold_first(route):
        if held:
            route.continue_()
        else:
            held.append((route, route.fetch()))  # the tokenless request's 401, not yet delivered

    page.route("**/v1/models", hold_first)
    prompt = answer_the_token_prompt(page, token_service)
    assert len(held) == 1
    route, response = held[0]
    assert response.status == 401
    route.fulfill(response=response)
    expect(page.locator("[data-testid=model-select] option")).not_to_have_count(0)
    expect(prompt).to_be_hidden()


def test_rejected_token_asks_again(page, token_service):
    page.add_init_script("localStorage.setItem('strider.token', 'wrong')")
    page.goto(token_service.url + "/")
    expect(page.get_by_test_id("token-message")).to_contain_text("rejected")
    # an empty or blank token is not taken (found by probing, 2026-12-25: saving one failed
    # every waiting request, and the forms stayed empty after the right token)
    for blank in ("", "   "):
        page.fill("[data-testid=token-input]", blank)
        page.click("[data-testid=token-save]")
        expect(page.get_by_test_id("token-form")).to_be_visible()
        assert page.evaluate("localStorage.getItem('strider.token')") == "wrong"
    page.fill("[data-testid=token-input]", token_service.token)
    page.click("[data-testid=token-save]")
    expect(page.get_by_test_id("token-form")).to_be_hidden()
    expect(page.locator("[data-testid=model-select] option")).not_to_have_count(0)


def test_cancel_button_stops_a_running_job(page, service, client, spec):
    spec.update(grid={"lower": [-3, -3], "upper": [3, 3], "divisions": [401, 401]},
                dt=0.0005, tolerance=1e-12, max_iterations=100000)
    job = client.submit(spec)
    open_dashboard(page, service.url)
    row(page, job.id).click()
    cancel = page.get_by_test_id("cancel-button")
    expect(cancel).to_be_visible()
    expect(page.get_by_test_id("detail-progress")).to_contain_text("iteration", timeout=30000)
    cancel.click()
    expect(row(page, job.id)).to_have_attribute("data-status", "cancelled", timeout=30000)
    expect(cancel).to_be_hidden()
    assert job.status() == "cancelled"


def test_lost_connection_is_shown(page):
    with LocalService(cwd=REPO) as own:
        open_dashboard(page, own.url)
        banner = page.get_by_test_id("connection")
        expect(banner).to_be_hidden()
    expect(banner).to_be_visible(timeout=10000)


def test_failed_job_shows_its_error(page, service, failing_job):
    open_dashboard(page, service.url)
    expect(row(page, failing_job)).to_have_attribute("data-status", "failed", timeout=60000)
    row(page, failing_job).click()
    expect(page.get_by_test_id("job-error")).to_contain_text("infinite or NaN")
    expect(page.get_by_test_id("heatmap")).to_be_hidden()


def test_status_filter(page, service, client, spec, failing_job):
    ok = client.submit(spec).wait(progress=False, timeout=120)
    open_dashboard(page, service.url)
    expect(row(page, ok.id)).to_have_count(1)
    expect(row(page, failing_job)).to_have_attribute("data-status", "failed", timeout=60000)
    page.select_option("[data-testid=status-filter]", "failed")
    expect(row(page, ok.id)).to_have_count(0)
    expect(row(page, failing_job)).to_have_count(1)
    statuses = page.locator("[data-testid=job-row]").evaluate_all("rows => rows.map(r => r.dataset.status)")
    assert set(statuses) == {"failed"}
    page.select_option("[data-testid=status-filter]", "")
    expect(row(page, ok.id)).to_have_count(1)


def test_a_selected_job_the_filter_hides_keeps_updating(page, service, client, spec):
    # found by probing (2026-12-20): the detail froze at "running", Cancel still offered
    spec.update(grid={"lower": [-3, -3], "upper": [3, 3], "divisions": [201, 201]}, dt=0.001,
                tolerance=1e-12, max_iterations=3000)
    job = client.submit(spec)
    open_dashboard(page, service.url)
    row(page, job.id).click()
    expect(page.get_by_test_id("detail-title")).to_contain_text(job.id)
    page.select_option("[data-testid=status-filter]", "failed")
    expect(row(page, job.id)).to_have_count(0)
    job.wait(progress=False, timeout=120)
    expect(page.get_by_test_id("detail-title")).to_contain_text("succeeded", timeout=10000)
    expect(page.get_by_test_id("cancel-button")).to_be_hidden()


def test_a_reload_keeps_the_selected_job(page, service, client, spec):
    # found by probing (2026-12-20): a reload hid the detail panel
    job = client.submit(spec).wait(progress=False, timeout=120)
    open_dashboard(page, service.url)
    row(page, job.id).click()
    expect(page.get_by_test_id("detail-title")).to_contain_text(job.id)
    assert page.url.endswith(f"#job={job.id}")
    page.reload()
    expect(page.get_by_test_id("detail-title")).to_contain_text(f"{job.id} · dp · succeeded")
    expect(row(page, job.id)).to_have_class(re.compile("selected"))
    # an address changed in place shows its job (found by probing, 2026-12-25: the detail kept
    # the old one)
    other = client.submit(spec).wait(progress=False, timeout=120)
    page.evaluate(f"location.hash = '#job={other.id}'")
    expect(page.get_by_test_id("detail-title")).to_contain_text(f"{other.id} · dp · succeeded")
    expect(row(page, other.id)).to_have_class(re.compile("selected"))
    # an address naming no job says so (found by probing, 2026-12-25: the panel kept the job
    # shown before, with a Delete button that did nothing)
    for address in ("no-such-job", "00000000-0000-0000-0000-000000000000"):
        page.evaluate(f"location.hash = '#job={address}'")
        expect(page.get_by_test_id("detail-title")).to_have_text(f"No job {address}")
        expect(page.get_by_test_id("job-error")).to_contain_text("no such job")
        expect(page.get_by_test_id("delete-button")).to_be_hidden()
        expect(page.get_by_test_id("result-summary")).to_be_empty()
    page.reload()
    expect(page.get_by_test_id("detail-title")).to_have_text(f"No job {address}")
    # a stray "%" (found by probing, 2026-12-25: decoding threw, and the list and the forms
    # never loaded)
    page.goto(service.url + "/#job=%E0%A4%A")
    expect(page.get_by_test_id("detail-title")).to_have_text("No job %E0%A4%A")
    expect(page.locator("[data-testid=model-select] option")).not_to_have_count(0)
    expect(row(page, other.id)).to_be_visible()


def test_the_worker_note_says_why_a_queued_job_waits(page, tmp_path, spec):
    from tests.conftest import start_service

    bare = start_service(tmp_path / "no-workers", workers=0)
    try:
        open_dashboard(page, bare.url)
        note = page.get_by_test_id("worker-note")
        expect(note).to_have_text(re.compile("^No worker is running: queued jobs wait"))
        expect(note).to_have_class(re.compile("warning"))
        job = Client(bare.url, token="").submit(spec)
        expect(row(page, job.id)).to_have_attribute("data-status", "queued")
        bare.start_worker()
        expect(row(page, job.id)).to_have_attribute("data-status", "succeeded", timeout=120_000)
        expect(note).to_have_text("Workers: 1 ready (0 running a job, 1 idle).")
        expect(note).not_to_have_class(re.compile("warning"))
    finally:
        bare.stop()


def test_the_rows_stay_the_same_elements_between_polls(page, service, client, spec):
    """Found by probing (2026-12-20): the list rebuilt every row each second, so a click
    whose press and release straddled a poll was lost (1-5 of 20)."""
    spec.update(grid={"lower": [-3, -3], "upper": [3, 3], "divisions": [201, 201]}, dt=0.001,
                tolerance=1e-12, max_iterations=4000)
    job = client.submit(spec)                      # running: its progress text changes each poll
    open_dashboard(page, service.url)
    expect(row(page, job.id)).to_have_attribute("data-status", "running", timeout=60_000)
    page.evaluate("id => { window.kept = document.querySelector(`[data-job-id='${id}']`); }", job.id)
    shown = "b => b.parentElement.lastChild.textContent"     # "it 812 · res 1.2e-6 · eta 3s"
    first = row(page, job.id).get_by_test_id("job-progress").evaluate(shown)
    # the polls refill the row as the sweeps go on (its bar may stand still: it only moves
    # forward, and a growing eta holds it; a run in CI saw 0.106 before and after 2.5 s)
    page.wait_for_function("""([id, first]) => document.querySelector(
        `[data-job-id='${id}'] [data-testid=job-progress]`).parentElement.lastChild.textContent !== first""",
                           arg=[job.id, first], timeout=60_000)
    page.wait_for_timeout(2500)                    # and more polls
    assert page.evaluate("id => window.kept === document.querySelector(`[data-job-id='${id}']`)", job.id)
    job.cancel()


def test_a_finished_job_is_deleted_from_the_detail_panel(page, service, client, spec):
    job = client.submit(spec).wait(progress=False, timeout=120)
    open_dashboard(page, service.url)
    row(page, job.id).click()
    delete = page.get_by_test_id("delete-button")
    expect(delete).to_be_visible()
    asked = []
    page.once("dialog", lambda d: (asked.append(d.message), d.dismiss()))   # "Cancel": kept
    delete.click()
    expect(row(page, job.id)).to_have_count(1)
    assert asked and job.id in asked[0]
    page.once("dialog", lambda d: d.accept())
    delete.click()
    expect(row(page, job.id)).to_have_count(0)
    expect(page.get_by_test_id("job-detail")).to_be_hidden()
    assert "#job=" not in page.url
    assert job.id not in {j["id"] for j in client.get_json("/v1/jobs", view="summary")["jobs"]}
    assert page.request.get(f"{service.url}/v1/jobs/{job.id}").status == 404


def test_older_jobs_are_reached_page_by_page(page, tmp_path, spec):
    """The list showed the newest 100 jobs and no way past them."""
    from tests.conftest import start_service

    bare = start_service(tmp_path / "many-jobs", workers=0)
    try:
        with Client(bare.url, token="") as client:
            ids = [client.submit(spec).id for _ in range(105)]       # newest last
        open_dashboard(page, bare.url)
        rows = page.get_by_test_id("job-row")
        older, newer = page.get_by_test_id("older-jobs"), page.get_by_test_id("newer-jobs")
        note = page.get_by_test_id("job-list-note")
        expect(rows).to_have_count(100)
        expect(note).to_have_text("Jobs 1–100, newest first.")
        expect(newer).to_be_hidden()
        assert rows.first.get_attribute("data-job-id") == ids[-1]
        older.click()
        expect(rows).to_have_count(5)
        expect(note).to_have_text("Jobs 101–105, newest first.")
        # the window follows the shorter page up (found by probing, 2026-12-25: it showed the forms)
        expect(rows.first).to_be_in_viewport()
        assert [r.get_attribute("data-job-id") for r in rows.all()] == ids[4::-1]
        expect(older).to_be_hidden()
        page.wait_for_timeout(1500)                   # the older page is polled as it is
        expect(rows).to_have_count(5)
        # the job this page follows is deleted: the page stays (it went back to the first)
        with Client(bare.url, token="") as client:
            client.job(ids[5]).cancel().delete()
        page.wait_for_timeout(1500)
        expect(note).to_have_text("Jobs 101–105, newest first.")
        assert [r.get_attribute("data-job-id") for r in rows.all()] == ids[4::-1]
        rows.first.click()
        expect(page.get_by_test_id("job-detail")).to_contain_text(ids[4])
        newer.click()
        expect(rows).to_have_count(100)
        expect(newer).to_be_hidden()
        assert rows.first.get_attribute("data-job-id") == ids[-1]
        # a filter that matches nothing says so (found by probing, 2026-12-25: a bare header)
        page.select_option("[data-testid=status-filter]", "running")
        expect(rows).to_have_count(0)
        expect(note).to_have_text("No running jobs.")
        expect(older).to_be_hidden()
    finally:
        bare.stop()


def test_durations_read_as_minutes_and_hours(page, service):
    """Found by probing (2026-12-25): a long job's progress said "ETA 6073.0 s"."""
    open_dashboard(page, service.url)
    shown = page.evaluate("import('./js/jobs.js').then((m) => [0.25, 42, 725, 6073].map(m.duration))")
    assert shown == ["0.3 s", "42.0 s", "12 min 5 s", "1 h 41 min"]


def test_a_job_from_another_day_shows_its_date(page, service):
    """Found by probing (2026-12-25): "created" gave the time of day alone, so a job of
    yesterday at 10:00 read like one of today."""
    open_dashboard(page, service.url)
    today, yesterday = page.evaluate("""import('./js/jobs.js').then((m) => {
        const now = new Date(2026, 11, 25, 12, 0, 0);
        return [m.createdText(new Date(2026, 11, 25, 10, 0, 0), now),
                m.createdText(new Date(2026, 11, 24, 10, 0, 0), now)];
    })""")
    assert today == page.evaluate("new Date(2026, 11, 25, 10, 0, 0).toLocaleTimeString()")
    assert yesterday.endswith(today) and yesterday != today
    assert page.evaluate("new Date(2026, 11, 24).toLocaleDateString()") in yesterday


def test_a_job_row_opens_from_the_keyboard(page, service, client, spec):
    """Found by probing (2026-12-25): no row took the focus, so a keyboard user reached a
    job's results only by typing its address."""
    job = client.submit(spec).wait(progress=False, timeout=120)
    open_dashboard(page, service.url)
    target = row(page, job.id)
    expect(target).to_have_count(1)
    for _ in range(40):                   # Tab through the page until the row has the focus
        page.keyboard.press("Tab")
        if target.evaluate("r => r === document.activeElement"):
            break
    else:
        pytest.fail("Tab never reached the job's row")
    page.keyboard.press("Enter")
    expect(page.get_by_test_id("detail-title")).to_contain_text(job.id)


def test_the_policy_of_a_one_dimensional_dp_job_is_drawn(page, service, client):
    """Found by probing (2026-12-25): a 1-D job drew its value, but its policy (21 × 1, an
    action column) had no chart. Also: a slider's 0 read -1.1e-16."""
    job = client.submit({
        "kind": "dp", "model": {"name": "linear", "params": {"A": [[-1]], "B": [[1]]}},
        "grid": {"lower": [-2], "upper": [2], "divisions": [21]},
        "actions": {"lower": [-1], "upper": [1], "divisions": [5]},
        "cost": {"type": "discounted", "gamma": 0.9}, "dt": 0.05, "tolerance": 1e-6,
        "max_iterations": 10000}).wait(progress=False, timeout=120)
    open_dashboard(page, service.url)
    row(page, job.id).click()
    canvas = page.locator("[data-testid=artifact-chart][data-group='action along x0'] "
                          "[data-testid=chart-canvas]")
    expect(canvas).to_have_attribute("data-artifact", "policy")
    assert canvas.get_attribute("data-series") == "policy u0"
    policy = job.artifact("policy").array[:, 0]
    y0, y1 = map(float, canvas.get_attribute("data-y-range").split(","))
    assert y0 <= policy.min() < policy.max() <= y1
    points = page.evaluate("""import('./js/heatmap.js').then((m) =>
        m.axisPoints({lower: -0.9, upper: 0.9, divisions: 21}))""")
    assert points[10] == 0 and points[9] == pytest.approx(-0.09)


def test_small_results_read_in_powers_of_ten(page, service):
    """Found by probing (2026-12-25): a residual of 9.727e-6 read 0.000009727."""
    open_dashboard(page, service.url)
    shown = page.evaluate("import('./js/heatmap.js').then((m) => "
                          "[9.727e-6, -8.912e-5, 0.0125, 12.5, 1655000.5].map(m.fourDigits))")
    assert shown == ["9.727e-6", "-8.912e-5", "0.0125", "12.5", "1.655e+6"]


def test_a_constant_slice_takes_the_middle_colour(page, service):
    """Found by probing (2026-12-25): a basin of 1 everywhere was drawn in the lowest colour,
    with one tick at the colour bar's bottom, and read as 0."""
    open_dashboard(page, service.url)
    drawn = page.evaluate("""import('./js/heatmap.js').then((m) => {
        const c = document.createElement("canvas");
        c.width = 400; c.height = 300;
        m.drawHeatmap(c, {values: [[1, 1], [1, 1]], coords: {x: [0, 1], y: [0, 1]}, min: 1, max: 1},
                      {name: "x", unit: ""}, {name: "y", unit: ""});
        const px = c.getContext("2d").getImageData(150, 150, 1, 1).data;
        return {pixel: Array.from(px.slice(0, 3)), middle: m.colour(0.5), lowest: m.colour(0),
                range: m.colourRange(1, 1), zero: m.colourRange(0, 0), spread: m.colourRange(2, 5),
                min: c.dataset.min, max: c.dataset.max};
    })""")
    assert drawn["pixel"] == drawn["middle"] != drawn["lowest"]
    assert drawn["range"] == [0.5, 1.5] and drawn["zero"] == [-0.5, 0.5]
    assert drawn["spread"] == [2, 5]
    assert (drawn["min"], drawn["max"]) == ("1", "1")      # the data's own range is reported


def test_a_submitted_job_is_confirmed_under_the_button(page, service, client):
    """Found by probing (2026-12-25): at 1280×800 the list and the detail panel are out of view
    from a form's button, so a click on "Submit job" or "Run experiment" seemed to do nothing."""
    page.set_viewport_size({"width": 1280, "height": 800})
    open_dashboard(page, service.url)
    page.select_option("[data-testid=model-select]", "linear")
    page.fill("[name=grid-divisions-0]", "11")
    page.fill("[name=grid-divisions-1]", "11")
    page.click("[data-testid=submit-button]")
    note = page.get_by_test_id("submit-form").get_by_test_id("submitted-note")
    expect(note).to_be_visible()
    expect(note).to_be_in_viewport()
    job_id = page.evaluate("decodeURIComponent(location.hash.slice(5))")
    expect(note).to_contain_text(f"Submitted job {job_id[:8]}")
    expect(page.get_by_test_id("job-detail")).not_to_be_in_viewport()
    note.get_by_test_id("submitted-show").click()
    expect(page.get_by_test_id("detail-title")).to_be_in_viewport()
    # a new try that the service refuses shows its error, not the earlier job's note
    page.fill("[name=dt]", "-1")
    page.click("[data-testid=submit-button]")
    expect(page.get_by_test_id("form-error")).to_be_visible()
    expect(note).to_be_hidden()


def test_the_job_list_fits_its_panel_at_1280(page, tmp_path, spec):
    """Found by probing (2026-12-25): at 1280×800 a recipe's name (morimoto2003_swing_leg) pushed
    the "created" column past the list's panel; the name now breaks after an underscore."""
    from tests.conftest import start_service

    bare = start_service(tmp_path / "long-names", workers=0)
    try:
        with Client(bare.url, token="") as client:
            client.submit(spec)
            job = client.submit({"kind": "experiment", "name": "morimoto2003_swing_leg", "params": {}})
        page.set_viewport_size({"width": 1280, "height": 800})
        open_dashboard(page, bare.url)
        expect(row(page, job.id)).to_contain_text("morimoto2003_swing_leg")
        panel = page.locator("section.jobs")
        assert panel.evaluate("p => p.scrollWidth <= p.clientWidth"), "the job list overflows its panel"
    finally:
        bare.stop()


def test_the_state_grid_fits_the_form_at_1280(page, service):
    """Found by probing (2026-12-25): at 1280×800 the pendulum's state grid ran past the "New job"
    panel, its "periodic" column cut off and reached only by scrolling the panel sideways."""
    page.set_viewport_size({"width": 1280, "height": 800})
    open_dashboard(page, service.url)
    page.select_option("[data-testid=model-select]", "pendulum")
    panel = page.locator("section.submit").first
    assert panel.evaluate("p => p.scrollWidth <= p.clientWidth"), "the form overflows its panel"
    periodic = page.locator("[name=grid-periodic-1]").bounding_box()
    box = panel.bounding_box()
    assert periodic["x"] + periodic["width"] <= box["x"] + box["width"]
