"""The dashboard's ddp form and its trajectory and cost plots in real headless Chromium."""

import json
import math
import re

import numpy as np
import pytest
from playwright.sync_api import expect

from tests.browser.test_dashboard import open_dashboard, row
from tests.browser.test_dashboard_experiments import near_colour, plot_pixels

# 60 steps of 5 ms: the swing leg's 0.3 s movement, solved by the worker in a few seconds.
SHORT = {"steps": "60", "dt": "0.005", "max_iterations": "40"}
STATES = ["theta1", "theta2", "theta1_dot", "theta2_dot"]
SCREENSHOT = "/tmp/strider-ddp-plots.png"


def field(page, name):
    return page.get_by_test_id(f"ddp-{name}")


def open_ddp_form(page, url):
    open_dashboard(page, url)
    page.select_option("[data-testid=job-kind]", "ddp")
    expect(page.get_by_test_id("ddp-form")).to_be_visible()
    expect(page.get_by_test_id("submit-form")).to_be_hidden()


def chart(page, group):
    return page.locator(f"[data-testid=artifact-chart][data-group={group}]")


def json_field(page, name):
    return json.loads(field(page, name).input_value())


def test_ddp_form_holds_the_swing_leg_recipes_task(page, service, client):
    open_ddp_form(page, service.url)
    recipe = next(e for e in client.experiments() if e["name"] == "morimoto2003_swing_leg")
    v = {p["name"]: p["default"] for p in recipe["params"]}
    assert page.input_value("[data-testid=ddp-model]") == "swing_leg"
    assert float(field(page, "dt").input_value()) == v["dt"]
    assert int(field(page, "steps").input_value()) == round(v["duration"] / v["dt"])
    assert json_field(page, "x0") == pytest.approx(
        [math.radians(v["start_hip_deg"]), math.radians(v["start_knee_deg"]), 0, 0])
    assert json_field(page, "x_goal") == pytest.approx(
        [math.radians(v["goal_hip_deg"]), math.radians(v["goal_knee_deg"]), 0, 0])
    assert json_field(page, "P") == [v["P"]] * 4
    assert json_field(page, "R") == [v["R"]] * 2
    assert json_field(page, "P_N") == [v["P_N_angle"]] * 2 + [v["P_N_rate"]] * 2
    assert json_field(page, "G") == [v["G"]] * 2
    assert int(field(page, "max_iterations").input_value()) == v["max_iterations"]
    assert field(page, "second_order").is_checked() == bool(v["second_order"])
    assert field(page, "raise_G").is_checked() == bool(v["raise_G"])
    # G and raising it are minimax settings only
    page.select_option("[data-testid=ddp-method]", "ddp")
    assert field(page, "G").is_disabled() and field(page, "raise_G").is_disabled()
    page.select_option("[data-testid=ddp-method]", "minimax")
    assert field(page, "G").is_enabled() and field(page, "raise_G").is_enabled()


def test_ddp_job_from_the_form_plots_trajectories_and_costs(page, service, client):
    open_ddp_form(page, service.url)
    for name, value in SHORT.items():
        field(page, name).fill(value)
    with page.expect_request(lambda r: r.method == "POST" and r.url.endswith("/v1/jobs")) as posted:
        page.click("[data-testid=ddp-submit]")
    sent = posted.value.post_data_json
    assert (sent["kind"], sent["model"], sent["method"], sent["steps"]) == ("ddp", "swing_leg", "minimax", 60)
    assert sent["G"] == [20, 20] and sent["dt"] == 0.005 and sent["raise_G"] is True
    title = page.get_by_test_id("detail-title")
    expect(title).to_have_text(re.compile(r"Job \S+ · ddp · (succeeded|failed)$"), timeout=240_000)
    expect(page.get_by_test_id("job-error")).to_be_hidden()
    job = client.job(title.text_content().split()[1])
    expect(row(page, job.id).locator("td").nth(2)).to_have_text("swing_leg")

    # one chart per kind of trajectory table, the raised weights' profile, then the cost curve
    charts = page.get_by_test_id("artifact-chart")
    expect(charts).to_have_count(6)
    assert charts.evaluate_all("cs => cs.map(c => c.dataset.group)") == [
        "state", "control", "disturbance", "value_gradient", "profile", "cost"]
    # the value gradient lists the states too, but is not one (found by probing, 2026-12-25:
    # it was offered in the states' chart and drawn as states)
    options = chart(page, "state").locator("option").evaluate_all("os => os.map(o => o.value)")
    assert options == ["x"]

    states = chart(page, "state").get_by_test_id("chart-canvas")
    expect(states).to_have_attribute("data-artifact", "x")
    assert states.get_attribute("data-series") == ",".join(STATES)
    assert states.get_attribute("data-points") == "61"
    assert states.get_attribute("data-x-label") == "time [s]"
    t0, t1 = map(float, states.get_attribute("data-x-range").split(","))
    assert (t0, t1) == pytest.approx((0, 0.3))
    x = job.artifact("x").array
    lo, hi = map(float, states.get_attribute("data-y-range").split(","))
    assert lo <= x.min() and hi >= x.max() and hi - lo < 1.2 * (x.max() - x.min())

    for group, series in (("control", "hip,knee"), ("disturbance", "hip,knee")):
        canvas = chart(page, group).get_by_test_id("chart-canvas")
        expect(canvas).to_have_attribute("data-artifact", "u" if group == "control" else "w")
        assert canvas.get_attribute("data-series") == series
        assert canvas.get_attribute("data-points") == "60"
    for group, lines in (("state", 4), ("control", 2), ("disturbance", 2)):
        stats = plot_pixels(chart(page, group).get_by_test_id("chart-canvas"))
        assert stats["nonWhite"] > 300, (group, stats)
        assert sum(n > 20 for n in stats["near"]) == lines, (group, stats)
        assert stats["xTicks"] and stats["yTicks"] and stats["legend"], (group, stats)

    costs = job.artifact("costs").array
    assert len(costs) == job.result["iterations"] + 1
    cost = chart(page, "cost").get_by_test_id("chart-canvas")
    expect(cost).to_have_attribute("data-artifact", "costs")
    assert cost.get_attribute("data-points") == str(len(costs))
    assert cost.get_attribute("data-log-y") == "true"
    lo, hi = map(float, cost.get_attribute("data-y-range").split(","))
    assert lo <= costs.min() and hi >= costs.max()
    stats = plot_pixels(cost)
    assert stats["near"][0] > 50 and stats["yTicks"] and stats["legend"], stats
    expect(chart(page, "cost").get_by_test_id("chart-message")).to_contain_text(f"{len(costs)} values")
    ticks = [float(t) for t in cost.get_attribute("data-x-ticks").split(",")]
    assert len(ticks) >= 2 and all(t == int(t) for t in ticks)     # no iteration 1.5
    page.get_by_test_id("trajectory").screenshot(path=SCREENSHOT)

    gradient = chart(page, "value_gradient").get_by_test_id("chart-canvas")
    expect(gradient).to_have_attribute("data-artifact", "value_x")
    value_x = job.artifact("value_x").array
    lo, hi = map(float, gradient.get_attribute("data-y-range").split(","))
    assert lo <= value_x.min() and hi >= value_x.max()


def test_bad_ddp_spec_shows_the_api_error(page, service, client):
    open_ddp_form(page, service.url)
    error = page.get_by_test_id("ddp-error")
    before = len(client.jobs())
    cases = [(("R", "[10, -1]"), "positive definite"),           # the core's check
             (("steps", "0"), "steps: Input should be greater than or equal to 1"),  # the schema's
             (("x0", "[0.26, 0,"), "x0: not valid JSON")]         # caught before sending
    for (name, value), message in cases:
        original = field(page, name).input_value()
        field(page, name).fill(value)
        page.click("[data-testid=ddp-submit]")
        expect(error).to_be_visible()
        expect(error).to_contain_text(message)
        field(page, name).fill(original)
    # a submit the browser blocks clears the last server error, which no longer applies, and
    # so does another model (found by probing, 2026-12-25: both kept it)
    field(page, "steps").fill("1.5")
    page.click("[data-testid=ddp-submit]")
    expect(error).to_be_hidden()
    field(page, "steps").fill("300")
    field(page, "R").fill("[10, -1]")
    page.click("[data-testid=ddp-submit]")
    expect(error).to_contain_text("positive definite")
    expect(page.get_by_test_id("ddp-model-hint")).to_contain_text("Prefilled: the task of Morimoto")
    # its reference is not the recipe's, whose design costs several times less
    expect(page.get_by_test_id("ddp-model-hint")).to_contain_text("straight reference from zero torques")
    page.select_option("[data-testid=ddp-model]", "five_link")
    expect(error).to_be_hidden()
    expect(page.get_by_test_id("ddp-model-hint")).to_contain_text("q1")
    expect(page.get_by_test_id("ddp-model-hint")).not_to_contain_text("Prefilled")
    field(page, "x0").fill("[0.26, 0, 0, 0]")
    page.click("[data-testid=ddp-submit]")
    expect(error).to_contain_text("'x0' needs 10 numbers")
    assert len(client.jobs()) == before


def test_the_five_link_gets_a_task_of_its_own_that_runs(page, service, client):
    """Found by probing (2026-12-25): choosing the five-link kept the swing leg's 4-number
    vectors in the form, so its first submission was always refused."""
    from core.ddp.spec import MODELS, model_params
    from core.experiments import get_experiment
    from core.experiments.morimoto2003 import nominal

    v = get_experiment("morimoto2003").validate({})
    x_ref, _, _ = nominal(v, model_params(MODELS["five_link"], {"model": "five_link", "params": {}}))
    open_ddp_form(page, service.url)
    page.select_option("[data-testid=ddp-model]", "five_link")
    assert float(field(page, "dt").input_value()) == v["dt"]
    assert int(field(page, "steps").input_value()) == len(x_ref) - 1
    assert json_field(page, "x0") == pytest.approx(x_ref[0].tolist(), abs=5e-5)
    assert json_field(page, "x_goal") == pytest.approx(x_ref[-1].tolist(), abs=5e-5)
    assert json_field(page, "P") == [v["P"]] * 10 and json_field(page, "R") == [v["R"]] * 4
    with page.expect_response(lambda r: r.request.method == "POST" and r.url.endswith("/v1/jobs")) as posted:
        page.click("[data-testid=ddp-submit]")
    assert posted.value.status == 202, posted.value.text()
    job = client.job(posted.value.json()["id"]).wait(progress=False, timeout=240)
    assert job.data["spec"]["method"] == "minimax" and job.result["converged"] is True
    assert job.result["cost_final"] < job.result["cost_initial"] / 100
    page.select_option("[data-testid=ddp-model]", "swing_leg")        # and back again
    assert len(json_field(page, "x0")) == 4 and json_field(page, "G") == [20, 20]


def test_recipe_trajectories_are_grouped_and_timed(page, service, client):
    """morimoto2003_swing_leg stores the same arrays with prefixes; its dt is a parameter."""
    job = client.run_experiment("morimoto2003_swing_leg", duration=0.1, trials=1,
                                max_iterations=10).wait(progress=False, timeout=240)
    open_dashboard(page, service.url)
    row(page, job.id).click()
    expect(page.get_by_test_id("detail-title")).to_contain_text("succeeded")
    # a finished recipe's row no longer names a stage under way (found by probing, 2026-12-25)
    expect(row(page, job.id)).to_contain_text("all 3 stages")
    fits = page.get_by_test_id("job-list").evaluate("t => t.scrollWidth <= t.parentElement.clientWidth")
    assert fits, "the job list overflows its panel"
    names = {a["name"] for a in job.artifacts}
    offered = chart(page, "state").locator("option").evaluate_all("os => os.map(o => o.value)")
    assert set(offered) == {n for n in names if n.endswith("_x") and "value" not in n}
    assert len(offered) == 3
    gradients = chart(page, "value_gradient").locator("option").evaluate_all("os => os.map(o => o.value)")
    assert set(gradients) == {"ddp_value_x", "minimax_value_x"}
    # titled as what it is, not "state" (found by probing, 2026-12-25)
    gradient = chart(page, "value_gradient").get_by_test_id("chart-canvas")
    expect(gradient).to_have_attribute("data-y-label", "V_x = ∂V/∂x")
    expect(chart(page, "state").get_by_test_id("chart-canvas")).to_have_attribute("data-y-label", "state")
    controls = chart(page, "control").locator("option").evaluate_all("os => os.map(o => o.value)")
    assert set(controls) == {"nominal_u", "ddp_u", "minimax_u"}
    cost_options = chart(page, "cost").locator("option").evaluate_all("os => os.map(o => o.value)")
    assert set(cost_options) == {"ddp_costs", "minimax_costs"}
    states = chart(page, "state").get_by_test_id("chart-canvas")
    expect(states).to_have_attribute("data-artifact", offered[0])
    assert states.get_attribute("data-points") == "101"
    t0, t1 = map(float, states.get_attribute("data-x-range").split(","))
    assert (t0, t1) == pytest.approx((0, 0.1))
    chart(page, "state").get_by_test_id("chart-artifact").select_option("minimax_x")
    expect(states).to_have_attribute("data-artifact", "minimax_x")
    drawn = np.array(states.get_attribute("data-y-range").split(","), dtype=float)
    x = job.artifact("minimax_x").array
    assert drawn[0] <= x.min() and drawn[1] >= x.max()


def test_raised_disturbance_weights_are_plotted_per_step(page, service, client):
    """A minimax design with raise_G stores ν_i of G_i = G + ν_i I (weight_raise) along the
    steps; the detail view draws it against time in its own chart."""
    spec = {"kind": "ddp", "model": "swing_leg", "method": "minimax", "steps": 60, "dt": 0.005,
            "x0": [math.radians(15), 0, 0, 0], "x_goal": [math.radians(-20), math.radians(20), 0, 0],
            "P": [0.1] * 4, "R": [10] * 2, "P_N": [5000, 5000, 10, 10], "G": [20, 20],
            "raise_G": True, "max_iterations": 40}
    job = client.submit(spec).wait(progress=False, timeout=240)
    raised = job.artifact("weight_raise").array
    assert raised.shape == (60,) and raised.max() > 0
    open_dashboard(page, service.url)
    row(page, job.id).click()
    expect(page.get_by_test_id("detail-title")).to_contain_text("succeeded")
    profile = chart(page, "profile").get_by_test_id("chart-canvas")
    expect(profile).to_have_attribute("data-artifact", "weight_raise")
    assert profile.get_attribute("data-points") == "60"
    assert profile.get_attribute("data-x-label") == "time [s]"
    t0, t1 = map(float, profile.get_attribute("data-x-range").split(","))
    assert (t0, t1) == pytest.approx((0, 59 * 0.005))
    lo, hi = map(float, profile.get_attribute("data-y-range").split(","))
    assert lo <= raised.min() and hi >= raised.max()
    assert plot_pixels(profile)["near"][0] > 50
    expect(chart(page, "profile").get_by_test_id("chart-message")).to_contain_text(
        f"largest {float(f'{raised.max():.4g}'):g}")
    # the cost curve still comes last
    groups = page.get_by_test_id("artifact-chart").evaluate_all("cs => cs.map(c => c.dataset.group)")
    assert groups[-2:] == ["profile", "cost"]


def test_a_table_of_one_sample_is_drawn_as_dots(page, service, client):
    """Found by probing (2026-12-25): a table of one sample (a one-step design's controls, a
    test walk that fell at its first sample) put its dots on the plot's left edge, where the
    clip cut them: the charts looked empty. Then they were centred, on a time axis from
    −dt/2, a time before the design's first; now the axis starts at the sample's time and the
    dot on its edge is drawn whole."""
    spec = {"kind": "ddp", "model": "swing_leg", "method": "ddp", "dt": 0.01, "steps": 1,
            "x0": [0.26, 0, 0, 0], "x_goal": [-0.35, 0.35, 0, 0], "P": [0.1] * 4, "R": [10, 10],
            "P_N": [5000, 5000, 10, 10], "max_iterations": 5}
    job = client.submit(spec).wait(progress=False, timeout=240)
    open_dashboard(page, service.url)
    row(page, job.id).click()
    canvas = chart(page, "control").get_by_test_id("chart-canvas")
    expect(canvas).to_have_attribute("data-points", "1")
    assert canvas.get_attribute("data-x-range") == "0,0.01"
    controls = job.artifact("u").array
    assert controls.shape == (1, 2)
    for k, u in enumerate(controls[0]):                     # a 5 × 5 dot per series
        assert near_colour(canvas, 0, u, series=k) >= 20, (k, u)
