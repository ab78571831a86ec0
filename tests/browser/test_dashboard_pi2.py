"""The dashboard's pi2 form, its learning curve, phase portraits and test-walk plots in real
headless Chromium."""

import math
import re

import pytest
from playwright.sync_api import expect

from core.pi2.learning import LEARNED_GAITS, UPDATE_RULES
from core.pi2.scenarios import MODEL_ERRORS, SCENARIOS
from tests.browser.test_dashboard import open_dashboard, row
from tests.browser.test_dashboard_ddp import chart
from tests.browser.test_dashboard_experiments import near_colour, plot_pixels

SCREENSHOT = "/tmp/strider-pi2-plots.png"
JOINTS = ["q1", "q2", "q3", "q4", "q5"]


def field(page, name):
    return page.get_by_test_id(f"pi2-{name}")


def open_pi2_form(page, url):
    open_dashboard(page, url)
    page.select_option("[data-testid=job-kind]", "pi2")
    expect(page.get_by_test_id("pi2-form")).to_be_visible()
    expect(page.get_by_test_id("submit-form")).to_be_hidden()
    expect(page.get_by_test_id("ddp-form")).to_be_hidden()


def options(page, testid):
    return page.locator(f"[data-testid={testid}] option").evaluate_all("os => os.map(o => o.value)")


def test_pi2_form_offers_the_cores_scenarios(page, service):
    open_pi2_form(page, service.url)
    assert options(page, "pi2-scenario") == list(SCENARIOS)
    assert options(page, "pi2-model_error") == ["", *MODEL_ERRORS]
    assert options(page, "pi2-update_rule") == list(UPDATE_RULES)
    assert options(page, "pi2-learned_gait") == list(LEARNED_GAITS)
    assert int(field(page, "updates").input_value()) == 20      # a quick try, not the paper's 1500
    expect(field(page, "hint")).to_contain_text("gait G1")
    page.select_option("[data-testid=pi2-scenario]", "slope_18")
    page.select_option("[data-testid=pi2-model_error]", "ME3")
    expect(field(page, "hint")).to_contain_text("uphill 18°")
    expect(field(page, "hint")).to_contain_text("gait G10")


def test_pi2_job_from_the_form_plots_learning_curve_and_phase_portraits(page, service, client):
    open_pi2_form(page, service.url)
    page.select_option("[data-testid=pi2-scenario]", "slope_18")
    field(page, "updates").fill("6")
    field(page, "rollouts").fill("3")
    field(page, "steps").fill("60")
    field(page, "test_steps").fill("2")
    page.select_option("[data-testid=pi2-update_rule]", "simplified")
    page.select_option("[data-testid=pi2-learned_gait]", "best")
    with page.expect_request(lambda r: r.method == "POST" and r.url.endswith("/v1/jobs")) as posted:
        page.click("[data-testid=pi2-submit]")
    sent = posted.value.post_data_json
    assert sent == {"kind": "pi2", "scenario": "slope_18", "updates": 6, "rollouts": 3, "steps": 60,
                    "seed": 0, "test_steps": 2, "update_rule": "simplified", "learned_gait": "best"}
    title = page.get_by_test_id("detail-title")
    expect(title).to_have_text(re.compile(r"Job \S+ · pi2 · (succeeded|failed)$"), timeout=240_000)
    expect(page.get_by_test_id("job-error")).to_be_hidden()
    job = client.job(title.text_content().split()[1])
    assert job.result["update_rule"] == "simplified" and job.result["learned_gait"] == "best"
    expect(row(page, job.id).locator("td").nth(2)).to_have_text("slope_18")
    expect(row(page, job.id).locator("td").nth(4)).to_contain_text("update 6")

    # the test phase's statistics in the summary
    summary = page.get_by_test_id("result-summary")
    for key in ("test.steps_walked", "test.outcome", "test.speed_last_step", "cost_final"):
        expect(summary).to_contain_text(key)
    # four digits shown, not as a rounded number that reads as exact; the full one on hover
    # (found by probing, 2026-12-25: 1655466.38 read "1655000")
    value = summary.locator("tr", has=page.locator("td", has_text=re.compile("^cost_final$"))).locator("td").nth(1)
    assert float(value.get_attribute("title")) == pytest.approx(job.result["cost_final"], rel=1e-12)
    shown = value.text_content()
    assert float(shown) == pytest.approx(job.result["cost_final"], rel=1e-3)
    assert len(re.sub(r"e.*|[-.]", "", shown).lstrip("0")) <= 4, shown

    charts = page.get_by_test_id("artifact-chart")
    groups = ["state", "torque", "force", *(f"phase-{j}" for j in JOINTS), "cost"]
    expect(charts).to_have_count(len(groups))
    assert charts.evaluate_all("cs => cs.map(c => c.dataset.group)") == groups

    curve = job.artifact("learning_curve").array
    cost = chart(page, "cost").get_by_test_id("chart-canvas")
    expect(cost).to_have_attribute("data-artifact", "learning_curve")
    offered = chart(page, "cost").locator("option").evaluate_all("os => os.map(o => o.value)")
    assert offered == ["learning_curve", "rho"]
    assert cost.get_attribute("data-points") == str(len(curve)) == "7"
    assert cost.get_attribute("data-log-y") == "true"
    assert cost.get_attribute("data-x-label") == "update"
    lo, hi = map(float, cost.get_attribute("data-y-range").split(","))
    assert lo <= curve.min() and hi >= curve.max()
    assert plot_pixels(cost)["nonWhite"] > 30
    assert cost.get_attribute("data-x-range") == "0,6"          # the curve starts at Θ₀
    # ρ[k] drew update k + 1's noise: it is drawn at updates 1–6 (found by probing, 2026-12-25)
    chart(page, "cost").get_by_test_id("chart-artifact").select_option("rho")
    expect(cost).to_have_attribute("data-artifact", "rho")
    assert cost.get_attribute("data-x-range") == "1,6"

    states = job.artifact("test_states").array
    for k, joint in enumerate(JOINTS):
        canvas = chart(page, f"phase-{joint}").get_by_test_id("chart-canvas")
        expect(canvas).to_have_attribute("data-artifact", "test_states")
        assert canvas.get_attribute("data-series") == joint
        assert (canvas.get_attribute("data-x-label"), canvas.get_attribute("data-y-label")) \
            == (f"{joint} [rad]", f"{joint}_dot [rad/s]")
        assert canvas.get_attribute("data-points") == str(len(states))
        x0, x1 = map(float, canvas.get_attribute("data-x-range").split(","))
        y0, y1 = map(float, canvas.get_attribute("data-y-range").split(","))
        assert x0 <= states[:, k].min() and x1 >= states[:, k].max()          # q on x
        assert y0 <= states[:, 5 + k].min() and y1 >= states[:, 5 + k].max()  # q̇ on y
        stats = plot_pixels(canvas)
        assert stats["near"][0] > 10 and stats["xTicks"] and stats["yTicks"], (joint, stats)

    torques = chart(page, "torque").get_by_test_id("chart-canvas")
    expect(torques).to_have_attribute("data-artifact", "test_torques")
    assert torques.get_attribute("data-series") == "q1,q2,q3,q4"
    assert torques.get_attribute("data-x-label") == "time [s]"
    assert torques.get_attribute("data-y-label") == "torque [N*m]"   # it read "joint"
    assert torques.get_attribute("data-points") == str(job.artifact("test_torques").array.shape[0])
    # the chart's note says how the test walk ended (found by probing, 2026-12-19)
    walked = job.result["test"]["steps_walked"]
    strikes = f"{walked} strike{'' if walked == 1 else 's'}"
    note = f"test walk: {strikes}" if job.result["test"]["outcome"] == "ran" else \
        f"test walk ended after {strikes}: {job.result['test']['outcome']}"
    expect(chart(page, "state")).to_contain_text(note)
    expect(chart(page, "cost").locator("strong")).to_have_text("cost and rho per update")
    page.get_by_test_id("trajectory").screenshot(path=SCREENSHOT)

    # "continue learning" fills the form with the job's full id (the list shows 8 characters)
    page.select_option("[data-testid=job-kind]", "dp")
    page.get_by_test_id("continue-button").click()
    expect(page.get_by_test_id("pi2-form")).to_be_visible()
    expect(field(page, "continue_from")).to_have_value(job.id)
    expect(field(page, "scenario")).to_have_value("slope_18")
    with page.expect_request(lambda r: r.method == "POST" and r.url.endswith("/v1/jobs")) as posted:
        page.click("[data-testid=pi2-submit]")
    assert posted.value.post_data_json["continue_from"] == job.id
    expect(title).not_to_contain_text(job.id, timeout=30_000)
    expect(title).to_have_text(re.compile(r"Job \S+ · pi2 · succeeded$"), timeout=240_000)
    follow = client.job(title.text_content().split()[1])
    assert follow.result["continued_from"] == job.id


def test_log_ticks_label_every_decade_shown_and_close_values_apart(page, service):
    """Found by probing (2026-12-19): a learning curve from 2.5e6 to 5.3e7 had ticks at 2e7 and
    4e7 only, and ρ's ticks 0.00498, 0.00499, 0.005 all read 5.0e-3."""
    open_dashboard(page, service.url)
    labels = page.evaluate("""async () => {
        const { yTicks } = await import("/js/line_plot.js");
        const { formatTicks } = await import("/js/heatmap.js");
        return { log: yTicks(Math.log10(2.49e6), Math.log10(5.3e7), true).map(t => t[1]),
                 wide: yTicks(2, 9, true).map(t => t[1]),
                 close: formatTicks([0.00498, 0.00499, 0.005]),
                 styles: (await import("/js/trajectory_plot.js")).columnStyles(
                   ["q1", "q2", "q1_dot", "q2_dot", "a", "b", "c", "d", "e", "f", "g"]) };
    }""")
    # a rate takes its angle's colour, dashed; past the palette's eight, dotted
    colours = [s["colour"] for s in labels["styles"]]
    assert colours[2] == colours[0] != colours[1] == colours[3]
    assert len(set(colours[:2] + colours[4:10])) == 8 and colours[10] == colours[0]
    assert [s["dash"] for s in labels["styles"]][:4] == [[], [], [6, 4], [6, 4]]
    assert labels["styles"][10]["dash"] == [2, 3]
    assert labels["log"] == ["5.0e+6", "1.0e+7", "2.0e+7", "5.0e+7"]
    assert labels["wide"] == ["100", "1000"] + [f"1.0e+{k}" for k in range(4, 10)]
    assert len(set(labels["close"])) == 3, labels


@pytest.mark.parametrize("name, value, message", [
    ("updates", "0", "updates: Input should be greater than or equal to 1"),   # the schema's
    ("continue_from", "no-such-job", "continue_from: job no-such-job does not exist"),
])
def test_bad_pi2_spec_shows_the_api_error(page, service, client, name, value, message):
    open_pi2_form(page, service.url)
    before = len(client.jobs())
    field(page, name).fill(value)
    page.click("[data-testid=pi2-submit]")
    expect(field(page, "error")).to_be_visible()
    expect(field(page, "error")).to_contain_text(message)
    assert len(client.jobs()) == before


# a short learning whose test walk (seed 0) ends at its first strike: ten states, the last
# one just after the strike
QUICK = {"kind": "pi2", "scenario": "slope_18", "updates": 6, "rollouts": 3, "steps": 60,
         "test_steps": 2, "update_rule": "simplified", "learned_gait": "best"}


def open_job(page, url, job):
    open_dashboard(page, url)
    row(page, job.id).click()
    expect(page.get_by_test_id("detail-title")).to_contain_text(job.id)


def test_phase_portraits_break_at_the_test_walks_strikes(page, service, client):
    """A phase portrait drew a straight line across each strike, from the state before it to
    the one after, which no motion joins (Δ jumps; Fig. 8 of Anjidani et al. shows gaps)."""
    from core.models.rabbit.walk import IMPACT_COLUMNS

    job = client.submit(QUICK).wait(progress=False, timeout=240)
    states = job.artifact("test_states").array
    strikes = job.artifact("test_impacts").array[:, IMPACT_COLUMNS.index("sample")].astype(int)
    assert len(strikes) >= 1 and strikes.max() + 1 < len(states)      # a strike inside the walk
    open_job(page, service.url, job)
    for k, joint in enumerate(JOINTS):
        one = chart(page, f"phase-{joint}")
        canvas = one.get_by_test_id("chart-canvas")
        expect(canvas).to_have_attribute("data-artifact", "test_states")
        expect(one.get_by_test_id("chart-message")).to_have_text(
            f"{len(states)} samples · {len(strikes)} strike{'' if len(strikes) == 1 else 's'}")
        assert canvas.get_attribute("data-pieces") == str(len(strikes) + 1)
        for j in strikes:
            before, after = states[j], states[j + 1]
            # the ends are drawn (dots), the middle of the jump is not
            assert near_colour(canvas, before[k], before[5 + k]) > 0, (joint, j)
            assert near_colour(canvas, after[k], after[5 + k]) > 0, (joint, j)
            middle = (before + after) / 2
            assert near_colour(canvas, middle[k], middle[5 + k]) == 0, (joint, j)


@pytest.mark.parametrize("lo, hi, labels", [
    (6, 17, ["6", "8", "10", "12", "14", "16"]),                     # 1, 2, 5: 10 only
    (1.2e5, 3.5e5, ["1.5e+5", "2.0e+5", "2.5e+5", "3.0e+5", "3.5e+5"]),   # 2e5 only
    (2, 9, ["2", "4", "6", "8"]),                                     # 2 and 5
    (9, 30, ["10", "15", "20", "25", "30"]),                          # 10 and 20
    (4, 30, ["5", "10", "20"]),                                       # enough as they are
])
def test_log_ticks_under_a_decade_are_round_values_three_or_more(page, service, lo, hi, labels):
    """A log axis under about a decade (a learning curve that has settled)
    had two ticks or one, as 1, 2 and 5 of each decade fall in it that sparsely."""
    open_dashboard(page, service.url)
    ticks = page.evaluate("""async ([lo, hi]) => {
        const { yTicks } = await import("/js/line_plot.js");
        return yTicks(Math.log10(lo), Math.log10(hi), true);
    }""", [lo, hi])
    assert [text for _, text in ticks] == labels
    for at, text in ticks:          # each where its value is, on the log scale
        assert at == pytest.approx(math.log10(float(text)), abs=1e-9), text


def summary_text(page, key):
    summary = page.get_by_test_id("result-summary")
    return summary.locator("tr", has=page.locator("td", has_text=re.compile(f"^{re.escape(key)}$"))) \
        .locator("td").nth(1).text_content()


def test_chart_captions_read_four_digits_as_the_summary_does(page, service, client):
    """A cost chart's caption read 58890000 → 51260000, rounded to four digits but printed
    whole, so that it read as exact; the summary beside it reads 5.889e+7."""
    job = client.submit(QUICK).wait(progress=False, timeout=240)
    curve = job.artifact("learning_curve").array
    assert curve[0] >= 1e4 and curve[-1] >= 1e4                    # where the two differ
    open_job(page, service.url, job)
    first, last = summary_text(page, "cost_initial"), summary_text(page, "cost_final")
    assert float(first) == pytest.approx(curve[0], rel=1e-3) and "e+" in first
    assert float(last) == pytest.approx(curve[-1], rel=1e-3)
    expect(chart(page, "cost").get_by_test_id("chart-message")).to_have_text(
        f"{len(curve)} values · {first} → {last}")


def test_a_refused_delete_is_said_until_the_next_try_or_another_job(page, service, client, spec):
    """"Not deleted: … is read by …" stayed through a retry of the delete after its reader had
    gone, and an answer that came after the user had opened another job was put on that job's
    panel: a refusal as "Not deleted", a delete as a hidden panel."""
    from strider import JobFailed

    source = client.submit(QUICK).wait(progress=False, timeout=240)
    other = client.submit(spec).wait(progress=False, timeout=120)
    reader = client.submit({**QUICK, "updates": 20_000, "continue_from": source.id})
    try:
        page.on("dialog", lambda d: d.accept())
        held = []           # DELETE requests kept from the service until released
        page.route(f"**/v1/jobs/{source.id}", lambda route: held.append(route)
                   if route.request.method == "DELETE" else route.continue_())

        def delete():
            page.get_by_test_id("delete-button").click()
            while not held:
                page.wait_for_timeout(50)

        def answer():
            with page.expect_response(lambda r: r.request.method == "DELETE"):
                held.pop().continue_()
            page.wait_for_timeout(500)          # the page reads it

        def show(job):
            row(page, job.id).click()
            expect(page.get_by_test_id("detail-title")).to_contain_text(job.id)

        error = page.get_by_test_id("job-error")
        open_job(page, service.url, source)
        delete()
        answer()
        expect(error).to_contain_text(f"Not deleted: job {source.id} is read by 1 job(s) not "
                                      f"finished: {reader.id}")
        delete()                                # tried again: the last answer is gone
        expect(error).to_be_hidden()
        show(other)                             # another job before the answer (refused again)
        answer()
        expect(error).to_be_hidden()

        reader.cancel()
        with pytest.raises(JobFailed, match="cancelled"):
            reader.wait(progress=False, timeout=120)
        show(source)
        expect(error).to_be_hidden()
        delete()
        show(other)                             # and before this answer (deleted)
        answer()
        expect(row(page, source.id)).to_have_count(0)
        expect(page.get_by_test_id("job-detail")).to_be_visible()
        expect(page.get_by_test_id("detail-title")).to_contain_text(other.id)
        assert page.request.get(f"{service.url}/v1/jobs/{source.id}").status == 404
    finally:
        reader.cancel()
