"""The dashboard's experiment form and rollout plots in real headless Chromium."""

import re

import pytest
from playwright.sync_api import expect

from tests.browser.test_dashboard import canvas_stats, row

# A biped policy solve on a coarse grid with a short rollout: tens of seconds on a busy machine.
COARSE = {"flight_z_divisions": 7, "alpha_deg_divisions": 11, "leg_divisions": 5, "step_divisions": 8,
          "x_dot_low": 0.0, "x_dot_divisions": 21, "z_dot_divisions": 21, "max_rounds": 10,
          "tolerance": 1e-4, "rollout_duration": 1.0}

SCREENSHOT = "/tmp/strider-dashboard-experiment.png"
ROLLOUT_SCREENSHOT = "/tmp/strider-rollout.png"


def open_dashboard(page, url):
    page.goto(url + "/")
    # The service's first GET /v1/experiments imports every recipe (Numba kernels, loaded or
    # compiled): on a busy machine that can take longer than the default wait.
    expect(page.locator("[data-testid=experiment-select] option")).not_to_have_count(0, timeout=90_000)
    expect(page.get_by_test_id("experiment-error")).to_be_hidden()


def param(page, name):
    return page.locator(f"[data-testid=experiment-form] [name='exp-{name}']")


def plot_pixels(canvas):
    """Non-white pixels in the plot box, how many are near each series colour, and whether the
    tick (left, bottom) and legend (right) margins hold dark text pixels."""
    return canvas.evaluate("""c => {
        const ctx = c.getContext("2d");
        const [left, top, w, h] = c.dataset.plotBox.split(",").map(Number);
        const right = c.width - left - w, bottom = c.height - top - h;
        const d = ctx.getImageData(left + 2, top + 2, w - 4, h - 4).data;
        const colours = c.dataset.colours.split(",").map(hex =>
          [1, 3, 5].map(k => parseInt(hex.slice(k, k + 2), 16)));
        const near = colours.map(() => 0);
        let nonWhite = 0;
        for (let k = 0; k < d.length; k += 4) {
          if (d[k] < 250 || d[k + 1] < 250 || d[k + 2] < 250) nonWhite++;
          colours.forEach((rgb, i) => {
            if (Math.abs(d[k] - rgb[0]) + Math.abs(d[k + 1] - rgb[1]) + Math.abs(d[k + 2] - rgb[2]) < 60) near[i]++;
          });
        }
        const dark = (x, y, ww, hh) => {
          const p = ctx.getImageData(x, y, ww, hh).data;
          for (let k = 0; k < p.length; k += 4) if (p[k] < 100 && p[k + 1] < 100 && p[k + 2] < 100) return true;
          return false;
        };
        return {nonWhite, near, total: d.length / 4,
                xTicks: dark(left + 10, c.height - bottom + 6, w - 20, 14),
                yTicks: dark(20, top, left - 26, h), legend: dark(c.width - right + 40, top, right - 40, 60)};
    }""")


def near_colour(canvas, x, y, series=0, half=2):
    """Pixels of a series' colour (the first's, unless told) within ``half`` px of the data
    point (x, y)."""
    return canvas.evaluate("""(c, [x, y, series, half]) => {
        const [left, top, w, h] = c.dataset.plotBox.split(",").map(Number);
        const [x0, x1] = c.dataset.xRange.split(",").map(Number);
        const [y0, y1] = c.dataset.yRange.split(",").map(Number);
        const px = left + (x - x0) / (x1 - x0) * w, py = top + h - (y - y0) / (y1 - y0) * h;
        const hex = c.dataset.colours.split(",")[series];
        const rgb = [1, 3, 5].map(k => parseInt(hex.slice(k, k + 2), 16));
        const d = c.getContext("2d").getImageData(px - half, py - half, 2 * half + 1, 2 * half + 1).data;
        let n = 0;
        for (let k = 0; k < d.length; k += 4) {
          if (Math.abs(d[k] - rgb[0]) + Math.abs(d[k + 1] - rgb[1]) + Math.abs(d[k + 2] - rgb[2]) < 60) n++;
        }
        return n;
    }""", [x, y, series, half])


def test_experiment_form_runs_a_biped_policy_and_plots_its_rollout(page, service, client):
    open_dashboard(page, service.url)
    names = page.locator("[data-testid=experiment-select] option").all_text_contents()
    assert "martin2019_biped_policy" in names
    assert set(names) == {e["name"] for e in client.experiments()}
    page.select_option("[data-testid=experiment-select]", "martin2019_biped_policy")
    experiment = next(e for e in client.experiments() if e["name"] == "martin2019_biped_policy")
    expect(page.get_by_test_id("experiment-description")).to_have_text(experiment["description"])
    expect(page.locator("[data-testid=experiment-params] [name^=exp-]")).to_have_count(len(experiment["params"]))
    # defaults prefilled, units shown, choices as a select
    assert float(param(page, "leg_high").input_value()) == next(
        p["default"] for p in experiment["params"] if p["name"] == "leg_high")
    expect(page.locator("[data-testid=experiment-params] [data-param=leg_high]")).to_contain_text("leg_high [m]")
    assert param(page, "start_phase").evaluate("e => e.tagName") == "SELECT"
    assert param(page, "start_phase").locator("option").all_text_contents() == ["flight", "single"]

    for name, value in COARSE.items():
        param(page, name).fill(str(value))
    before = {j.id for j in client.jobs()}
    with page.expect_request(lambda r: r.method == "POST" and r.url.endswith("/v1/jobs")) as posted:
        page.click("[data-testid=experiment-submit]")
    # only the parameters changed from their defaults are sent
    sent = posted.value.post_data_json
    assert (sent["kind"], sent["name"]) == ("experiment", "martin2019_biped_policy"), sent
    defaults = {p["name"]: p["default"] for p in experiment["params"]}
    changed = {k: v for k, v in COARSE.items() if v != defaults[k]}
    assert "z_dot_divisions" not in changed  # 21 is already the default
    assert sent["params"] == changed, sent["params"]
    expect(page.get_by_test_id("experiment-error")).to_be_hidden()
    title = page.get_by_test_id("detail-title")
    expect(title).to_have_text(re.compile(r"Job \S+ · experiment · (succeeded|failed)$"), timeout=240_000)
    expect(page.get_by_test_id("job-error")).to_be_hidden()
    expect(title).to_contain_text("succeeded")

    created = [j for j in client.jobs() if j.id not in before]
    assert len(created) == 1
    job = client.job(created[0].id)
    spec = job.data["spec"]
    assert spec["name"] == "martin2019_biped_policy"
    assert spec["params"] == {**defaults, **COARSE}  # the service filled in the rest
    expect(page.locator(f"[data-testid=job-row][data-job-id='{job.id}']")).to_have_count(1)

    rollout = next(a for a in job.data["artifacts"] if a["name"] == "rollout")
    panel = page.get_by_test_id("rollout")
    expect(panel).to_be_visible()
    # the events table's axis is "field", not "column": only the rollout itself is offered
    offered = page.locator("[data-testid=rollout-artifact] option").evaluate_all("os => os.map(o => o.value)")
    assert offered == ["rollout"]
    states = page.get_by_test_id("rollout-states-canvas")
    forces = page.get_by_test_id("rollout-forces-canvas")
    expect(states).to_have_attribute("data-artifact", "rollout")
    expect(forces).to_have_attribute("data-artifact", "rollout")
    assert states.get_attribute("data-series") == "z,x_dot,z_dot"
    assert forces.get_attribute("data-series") == "force_0,force_1"
    assert int(states.get_attribute("data-points")) == rollout["shape"][0] > 1
    t0, t1 = map(float, states.get_attribute("data-x-range").split(","))
    assert t0 == pytest.approx(0) and 0 < t1 <= COARSE["rollout_duration"] + 1e-6

    for canvas, lines in ((states, 3), (forces, 1)):
        stats = plot_pixels(canvas)
        assert stats["nonWhite"] > 200, stats
        # every state line is drawn; at least one leg carries a force during the rollout
        assert sum(n > 20 for n in stats["near"]) >= lines, stats
        assert stats["xTicks"] and stats["yTicks"] and stats["legend"], stats
    page.screenshot(path=SCREENSHOT, full_page=True)
    panel.screenshot(path=ROLLOUT_SCREENSHOT)

    # the α = 90° slice of Fig. 3.6/3.7 is one of the heatmap's artifacts
    page.select_option("[data-testid=heatmap-artifact]", "policy_time_alpha90")
    heat = page.get_by_test_id("heatmap-canvas")
    expect(heat).to_have_attribute("data-artifact", "policy_time_alpha90")
    expect(heat).to_have_attribute("data-x-label", "leg [m]")
    assert canvas_stats(page)["colours"] > 5

    # the double-support stiffness has a component per leg, in one unit for both: the picker
    # is named after the axis and the title keeps the unit (found by probing, 2026-12-20)
    page.select_option("[data-testid=heatmap-artifact]", "policy_stiffness_double")
    # (not "leg", the single-support grid's leg-length axis: found by probing, 2026-12-20)
    expect(page.get_by_test_id("heatmap-component-name")).to_have_text("stance_leg")
    expect(page.get_by_test_id("heatmap-component-label")).to_be_visible()
    expect(heat).to_have_attribute("data-title", "policy_stiffness_double: trailing [m g / l0]")
    page.select_option("[data-testid=heatmap-component]", "1")
    expect(heat).to_have_attribute("data-title", "policy_stiffness_double: leading [m g / l0]")
    # single support has one stance leg: its table's unused slot is not offered
    page.select_option("[data-testid=heatmap-artifact]", "policy_stiffness_single")
    expect(heat).to_have_attribute("data-title", "policy_stiffness_single: stance [m g / l0]")
    expect(page.get_by_test_id("heatmap-component-label")).to_be_hidden()
    offered = page.locator("[data-testid=heatmap-component] option").evaluate_all("os => os.map(o => o.value)")
    assert offered == ["0"]


def test_bad_experiment_param_shows_the_server_error(page, service, client):
    open_dashboard(page, service.url)
    page.select_option("[data-testid=experiment-select]", "martin2019_basins")
    expect(param(page, "leg_high")).to_have_count(1)
    param(page, "leg_high").fill("1.05")
    before = len(client.jobs())
    page.click("[data-testid=experiment-submit]")
    error = page.get_by_test_id("experiment-error")
    expect(error).to_be_visible()
    expect(error).to_contain_text("rest length")
    assert len(client.jobs()) == before
    # choosing another experiment starts over without the old message
    page.select_option("[data-testid=experiment-select]", "martin2019_biped_policy")
    expect(error).to_be_hidden()


def test_a_job_id_parameter_is_plain_text(page, service, client):
    """Found by probing (2026-12-19): martin2019_fit's ``job`` took JSON, so a typed id was
    "not valid JSON" unless quoted."""
    open_dashboard(page, service.url)
    page.select_option("[data-testid=experiment-select]", "martin2019_fit")
    expect(param(page, "job")).to_have_value("")
    param(page, "job").fill(" no-such-job ")
    before = len(client.jobs())
    page.click("[data-testid=experiment-submit]")
    error = page.get_by_test_id("experiment-error")
    expect(error).to_contain_text("no-such-job does not exist")
    assert len(client.jobs()) == before


def test_switching_recipes_and_back_keeps_what_was_typed(page, service, client):
    """Found by probing (2026-12-25): every switch rebuilt the form from the defaults."""
    open_dashboard(page, service.url)
    page.select_option("[data-testid=experiment-select]", "martin2019_fit")
    param(page, "job").fill("my-solve")
    param(page, "max_terms").fill("3")
    page.select_option("[data-testid=experiment-select]", "morimoto2003_swing_leg")
    expect(param(page, "trials")).to_have_value("10")
    page.select_option("[data-testid=experiment-select]", "martin2019_fit")
    expect(param(page, "job")).to_have_value("my-solve")
    expect(param(page, "max_terms")).to_have_value("3")
    expect(page.locator("[data-testid=experiment-params] [data-param]")).to_have_count(
        len(next(e for e in client.experiments() if e["name"] == "martin2019_fit")["params"]))


def test_a_list_of_choices_is_a_multiple_select(page, service, client):
    """anjidani2017's ``scenarios``: every gait selected by default, the user's subset sent."""
    open_dashboard(page, service.url)
    page.select_option("[data-testid=experiment-select]", "anjidani2017")
    scenarios = param(page, "scenarios")
    expect(scenarios).to_have_attribute("multiple", "")
    assert scenarios.evaluate("s => [...s.selectedOptions].map(o => o.value)") == \
        [f"G{i}" for i in range(1, 11)]
    scenarios.select_option(["G9"])
    for name, value in (("updates", "2"), ("rollouts", "2"), ("test_steps", "1"),
                        ("average_seeds", "0")):
        param(page, name).fill(value)
    before = {j.id for j in client.jobs()}
    with page.expect_response(lambda r: r.request.method == "POST" and r.url.endswith("/v1/jobs")) as posted:
        page.click("[data-testid=experiment-submit]")
    assert posted.value.status == 202, posted.value.text()
    new = [j for j in client.jobs() if j.id not in before]
    assert len(new) == 1
    assert new[0].data["spec"]["params"]["scenarios"] == ["G9"]
    job = new[0].wait(progress=False, timeout=240)
    assert list(job.result["gaits"]) == ["G9"]
    # the summary shows the gaits' figures, two levels down (found by probing, 2026-12-19)
    page.locator(f"[data-testid=job-row][data-job-id='{job.id}']").click()
    summary = page.get_by_test_id("result-summary")
    for key in ("gaits.G9.steps_walked", "gaits.G9.delta_zero_sq", "gaits.G9.outcome"):
        expect(summary).to_contain_text(key)
    # a null (no value: this gait continues from none) reads as a dash, not "null"
    assert job.result["gaits"]["G9"]["continued_from"] is None
    row = summary.locator("tr", has_text="gaits.G9.continued_from")
    expect(row.locator("td").nth(1)).to_have_text("—")
    expect(row.locator("td").nth(1)).to_have_attribute("title", "no value")
    # a sentence is shown whole (found by probing, 2026-12-25: cut to 12 characters)
    outcome = job.result["gaits"]["G9"]["outcome"]
    assert " " in outcome and len(outcome) > 20
    row = summary.locator("tr", has_text="gaits.G9.outcome")
    expect(row.locator("td").nth(1)).to_have_text(outcome)
    expect(page.get_by_test_id("detail-progress")).to_have_text("succeeded")
    # its test walk's phase portraits, as a pi2 job's
    phase = page.locator("[data-testid=artifact-chart][data-group=phase-q1] [data-testid=chart-canvas]")
    expect(phase).to_have_attribute("data-artifact", "G9_test_states")


def test_a_flag_parameter_is_a_checkbox(page, service, client):
    """Found by probing (2026-12-25): morimoto2003's on/off switches were number inputs
    holding 1, which took any number until the service refused it."""
    open_dashboard(page, service.url)
    page.select_option("[data-testid=experiment-select]", "morimoto2003")
    for name in ("raise_G", "second_order", "friction_sweep", "swing_leg"):
        expect(param(page, name)).to_have_attribute("type", "checkbox")
        expect(param(page, name)).to_be_checked()
    expect(param(page, "max_iterations")).to_have_attribute("type", "number")
    param(page, "swing_leg").uncheck()
    param(page, "friction_sweep").uncheck()
    with page.expect_response(lambda r: r.request.method == "POST" and r.url.endswith("/v1/jobs")) as posted:
        page.click("[data-testid=experiment-submit]")
    assert posted.value.status == 202, posted.value.text()
    client.job(posted.value.json()["id"]).cancel()
    assert posted.value.request.post_data_json["params"] == {"swing_leg": 0, "friction_sweep": 0}


def test_a_staged_recipe_shows_its_stage_and_the_cancel_button_stops_it(page, service, client):
    """morimoto2003 runs as named stages: the row and the detail name the one under way, and
    Cancel stops the recipe inside its design (1000 iterations each would take many minutes)."""
    job = client.submit({"kind": "experiment", "name": "morimoto2003",
                         "params": {"max_iterations": 1000}})
    open_dashboard(page, service.url)
    page.locator(f"[data-testid=job-row][data-job-id='{job.id}']").click()
    detail = page.get_by_test_id("detail-progress")
    expect(detail).to_contain_text(re.compile(r"stage [23] of 13: the (ddp|minimax) design"),
                                   timeout=180_000)
    bar = page.get_by_test_id("detail-progress-bar")
    assert 1 / 13 <= bar.evaluate("b => b.value / b.max") <= 2 / 13
    page.get_by_test_id("cancel-button").click()
    row = page.locator(f"[data-testid=job-row][data-job-id='{job.id}']")
    expect(row).to_have_attribute("data-status", "cancelled", timeout=60_000)
    assert job.status() == "cancelled"


def test_a_recipe_of_several_learnings_shows_which_one_runs(page, service, client):
    """anjidani2017 learns one gait per (scenario, seed): the row names the run and its gait,
    and the bar counts the runs done."""
    job = client.submit({"kind": "experiment", "name": "anjidani2017",
                         "params": {"scenarios": ["G1"], "restarts": 3, "updates": 400,
                                    "average_seeds": 0, "learned_gait": "final"}})
    open_dashboard(page, service.url)
    row = page.locator(f"[data-testid=job-row][data-job-id='{job.id}']")
    expect(row).to_contain_text(re.compile(r"run 2 of 3 \(G1\) · update \d+"), timeout=180_000)
    assert 1 / 3 <= row.get_by_test_id("job-progress").evaluate("b => b.value / b.max") <= 2 / 3
    row.click()
    expect(page.get_by_test_id("detail-progress")).to_contain_text(re.compile(r"run [23] of 3 \(G1\)"))
    page.get_by_test_id("cancel-button").click()
    expect(row).to_have_attribute("data-status", "cancelled", timeout=60_000)


def test_curves_over_a_grid_axis_are_drawn_together(page, service, client):
    """Found by probing (2026-12-20): Fig. 3.4's landing angles, 1-D arrays over the apex
    height, had no chart at all."""
    job = client.run_experiment("martin2019_fig3_4", apex_divisions=11, angle_divisions=400)
    job.wait(progress=False, timeout=300)
    page.goto(service.url + "/")
    row(page, job.id).click()
    chart = page.locator("[data-testid=artifact-chart][data-group='landing_angle along apex_height']")
    canvas = chart.get_by_test_id("chart-canvas")
    expect(canvas).to_have_attribute("data-artifact", "deadbeat_angle_deg,dp_angle_deg",
                                     timeout=30_000)
    expect(chart.get_by_test_id("chart-message")).to_have_text("2 array(s) · 11 points")
    pixels = plot_pixels(canvas)
    assert all(n > 20 for n in pixels["near"][:2]), pixels       # both curves are drawn
    assert pixels["xTicks"] and pixels["yTicks"] and pixels["legend"], pixels


def test_a_motion_library_is_not_drawn_as_one_rollout(page, service, client):
    """Found by probing (2026-12-20): its trajectories, stored end to end, were drawn as one
    line retracing from each end to the next start, with an empty leg-force chart."""
    source = client.run_experiment("martin2019_biped_policy", **{**COARSE, "max_rounds": 3,
                                                                  "rollout_duration": 0.2})
    source.wait(progress=False, timeout=300)
    library = client.run_experiment("martin2019_motion_library", job=source.id, gait="policy",
                                    apex_z_divisions=2, stance_z_divisions=2, x_dot_divisions=3,
                                    duration=0.5)
    library.wait(progress=False, timeout=300)
    page.goto(service.url + "/")
    row(page, source.id).click()
    expect(page.get_by_test_id("rollout")).to_be_visible()      # a real rollout is drawn
    row(page, library.id).click()
    expect(page.get_by_test_id("detail-title")).to_contain_text(f"{library.id} · experiment · succeeded")
    expect(page.get_by_test_id("artifact-link").filter(has_text="library_rows")).to_have_count(1)
    expect(page.get_by_test_id("rollout")).to_be_hidden()


    # the library has a view of its own: the trajectory nearest a start, found by the k-d tree
    panel = page.get_by_test_id("library")
    expect(panel).to_be_visible()
    message = page.get_by_test_id("library-message")
    canvas = page.get_by_test_id("library-canvas")
    expect(message).to_contain_text("flight apex")          # the middle of the apex grid, at once
    first = int(canvas.get_attribute("data-index"))
    page.fill("[data-testid=library-z]", "0.9")
    page.fill("[data-testid=library-x-dot]", "4")
    page.select_option("[data-testid=library-phase]", "single")
    page.click("[data-testid=library-find]")
    expect(message).to_contain_text("single-support apex")
    expected = client.get_json(f"/v1/jobs/{library.id}/library/nearest", state="0.9,4,0",
                               phase="single")
    expect(canvas).to_have_attribute("data-index", str(expected["index"]))
    assert expected["index"] != first
    expect(message).to_contain_text(f"trajectory {expected['index']}: ")
    expect(message).to_contain_text(f"{len(expected['rows'])} rows")
    assert canvas.get_attribute("data-series") == "z,x_dot,z_dot"
    t0, t1 = map(float, canvas.get_attribute("data-x-range").split(","))
    times = [r[0] for r in expected["rows"]]
    assert t0 == pytest.approx(min(times)) and t1 == pytest.approx(max(times))
    assert plot_pixels(canvas)["nonWhite"] > 500
    page.fill("[data-testid=library-z]", "1e200")            # found by probing: a 500
    page.click("[data-testid=library-find]")
    expect(message).to_contain_text("too far from every start")
    expect(canvas).not_to_have_attribute("data-index", re.compile("."))   # the old one is gone
    page.fill("[data-testid=library-z]", "0.9")
    page.click("[data-testid=library-find]")
    expect(canvas).to_have_attribute("data-index", str(expected["index"]))
    page.fill("[data-testid=library-z]", "")                 # a bad start is said, not sent
    page.click("[data-testid=library-find]")
    expect(message).to_have_text("give z, x_dot and z_dot as numbers")
    # and the last trajectory goes (found by probing, 2026-12-25: it stayed drawn)
    expect(canvas).not_to_have_attribute("data-index", re.compile("."))
    panel.screenshot(path="/tmp/strider-library.png")


def test_the_pendulum_rollouts_are_drawn_as_bundles(page, service, client):
    """Found by probing (2026-12-20): stilman2005_pendulum's rollouts (trajectory × time ×
    state) and their energy had no chart."""
    job = client.run_experiment("stilman2005_pendulum", theta_divisions=61, velocity_divisions=61,
                                torque_divisions=11, rollouts_theta=4, rollouts_velocity=3,
                                duration_s=6.0)
    job.wait(progress=False, timeout=300)
    page.goto(service.url + "/")
    row(page, job.id).click()
    energy = page.locator("[data-testid=artifact-chart][data-group='bundle-rollout_energy']")
    canvas = energy.get_by_test_id("chart-canvas")
    expect(canvas).to_have_attribute("data-artifact", "rollout_energy", timeout=30_000)
    expect(energy.get_by_test_id("chart-message")).to_have_text("12 trajectories · 301 points each")
    assert canvas.get_attribute("data-x-label") == "time [s]"
    assert canvas.get_attribute("data-y-label") == "rollout_energy [J]"
    assert len(canvas.get_attribute("data-series").split(",")) == 12
    t0, t1 = map(float, canvas.get_attribute("data-x-range").split(","))
    assert (t0, t1) == (0.0, pytest.approx(6.0))
    pixels = plot_pixels(canvas)
    # many lines, not one (they meet at E_des, where the last drawn cover the others)
    assert sum(n > 20 for n in pixels["near"][:8]) >= 4, pixels
    assert pixels["legend"], pixels
    # its one legend entry shows every colour the lines cycle through, not the first line's
    drawn = set(canvas.get_attribute("data-colours").split(","))
    swatch = canvas.get_attribute("data-legend-colours").split("|")
    assert len(drawn) > 1 and set(swatch) == drawn, (drawn, swatch)

    portrait = page.locator("[data-testid=artifact-chart][data-group='bundle-rollout_states-theta']")
    canvas = portrait.get_by_test_id("chart-canvas")
    expect(canvas).to_have_attribute("data-artifact", "rollout_states")
    expect(portrait.get_by_test_id("chart-message")).to_contain_text("12 trajectories · theta wrapped")
    assert canvas.get_attribute("data-x-label") == "theta [rad]"
    assert canvas.get_attribute("data-y-label") == "theta_dot [rad/s]"
    x0, x1 = map(float, canvas.get_attribute("data-x-range").split(","))
    span = (x1 - x0) / 1.1                                             # the plot pads 5 % a side
    assert span <= 2 * 3.1416 and -3.1416 <= x0 + 0.05 * span          # θ on the grid's one turn
    # theta_dot has theta's portrait, not a chart of its own
    expect(page.locator("[data-testid=artifact-chart][data-group^='bundle-rollout_states']")).to_have_count(1)
    assert plot_pixels(canvas)["nonWhite"] > 500
    page.get_by_test_id("trajectory").screenshot(path="/tmp/strider-bundles.png")
    # a single action's quantity and unit make the title (found by probing: just "policy")
    page.select_option("[data-testid=heatmap-artifact]", "policy")
    expect(page.get_by_test_id("heatmap-canvas")).to_have_attribute("data-title", "policy: hip_torque [N*m]")
