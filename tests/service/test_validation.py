"""Bad specs get a clear 4xx naming the problem, and nothing is stored or enqueued."""

import copy
import json
import tracemalloc

import pytest

from storage import jobs
from storage.db import session_for
from tests.conftest import LINEAR_MIN_TIME


def spec_with(**changes):
    spec = copy.deepcopy(LINEAR_MIN_TIME)
    for path, value in changes.items():
        node = spec
        keys = path.split("__")
        for key in keys[:-1]:
            node = node[key]
        node[keys[-1]] = value
    return spec


CASES = {
    "wrong type": (spec_with(grid__divisions=["many", 41]), "divisions"),
    "lower above upper": (spec_with(grid__lower=[3, -3], grid__upper=[-3, 3]), "lower"),
    "grid dims do not match model": (spec_with(grid__lower=[-3, -3, -3], grid__upper=[3, 3, 3],
                                               grid__divisions=[11, 11, 11]), "3"),
    "action dims do not match model": (spec_with(actions__lower=[-1, -1], actions__upper=[1, 1],
                                                 actions__divisions=[3, 3]), "action"),
    "unknown model": (spec_with(model__name="hexapod"), "hexapod"),
    "unknown kind": ({**LINEAR_MIN_TIME, "kind": "ddp"}, "ddp"),
    "unknown experiment": ({"kind": "experiment", "name": "no_such_recipe"}, "no_such_recipe"),
    "bad gamma": (spec_with(cost={"type": "discounted", "gamma": 1.5}), "gamma"),
    "target outside grid": (spec_with(cost__target={"lower": [10, 10], "upper": [11, 11]}), "target"),
    "target lower above upper": (spec_with(cost__target={"lower": [0.5, 0.5],
                                                         "upper": [-0.5, -0.5]}), "is above upper"),
    "unknown field": ({**LINEAR_MIN_TIME, "tolerence": 1e-3}, "tolerence"),
    "negative dt": (spec_with(dt=-0.1), "dt"),
    # found by probing the API (2026-12-14): each was a 500, a worker failure or a hang
    "grid size past int64": (spec_with(grid__divisions=[2**32, 2**32]), "grid too large"),
    "one huge min-time axis": (spec_with(grid__divisions=[10**9, 2]), "grid too large"),
    "an integer too big for C": (spec_with(grid__divisions=[2**40, 2**40]), "grid too large"),
    "an integer too big for a float": (spec_with(grid__divisions=[10**400, 2]), "divisions"),
    "a sweep that never ends": (spec_with(actions={"lower": [-1], "upper": [1],
                                                   "samples": 2_000_000}), "between two checks"),
    "a caching pass that never ends": (spec_with(grid__divisions=[2, 2], substeps=10_000,
                                                 actions__divisions=[300_000],
                                                 cost={"type": "discounted", "gamma": 0.9},
                                                 cache_transitions=True), "between two checks"),
    "too many samples": (spec_with(actions={"lower": [-1], "upper": [1], "samples": 2**63}),
                         "samples"),
    "seed past int64": (spec_with(actions={"lower": [-1], "upper": [1], "samples": 3,
                                           "seed": 2**64}), "seed"),
    "huge action grid": (spec_with(actions__divisions=[10**12]), "at most 10,000,000"),
    "divisions and samples": (spec_with(actions={"lower": [-1], "upper": [1], "divisions": [5],
                                                 "samples": 5}), "not both"),
    "substeps past int64": (spec_with(substeps=2**63), "substeps"),
    "bounds beyond 1e9": (spec_with(grid__lower=[-1e308, -3], grid__upper=[1e308, 3]), "lower"),
    "outside value beyond float32": (spec_with(cost={"type": "discounted", "gamma": 0.9,
                                                     "outside_value": 1e39}), "outside_value"),
    "dt that moves nothing": (spec_with(dt=1e-320), "dt"),
    "text where a number goes": (spec_with(cost={"type": "discounted", "gamma": "0.9"}), "gamma"),
    "text where a flag goes": (spec_with(grid__periodic=["yes", "no"]), "periodic"),
    "a parameter that only overflows": (spec_with(model__params={"A": [[0, 1], [0, 1e300]],
                                                                 "B": [[0], [1]]}), "within"),
    "negative cost weight": (spec_with(model__params={"A": [[0, 1], [0, 0]], "B": [[0], [1]],
                                                      "R": [[-1]]}), "semi-definite"),
}

RAW_CASES = {
    "NaN literal": (json.dumps(LINEAR_MIN_TIME).replace('"dt": 0.05', '"dt": NaN'), "dt"),
    "Infinity in grid": (json.dumps(LINEAR_MIN_TIME).replace("[3, 3]", "[3, Infinity]", 1), "upper"),
    "overflow to inf": (json.dumps(LINEAR_MIN_TIME).replace('"dt": 0.05', '"dt": 1e999'), "dt"),
    "NaN in model params": (json.dumps(LINEAR_MIN_TIME).replace("[[0, 1], [0, 0]]", "[[0, NaN], [0, 0]]"),
                            "params"),
    "not JSON": ("{kind: dp", "json"),
    "a lone surrogate in a name": (json.dumps(LINEAR_MIN_TIME).replace('"linear"', '"\\ud800"'),
                                   "unicode"),
    "a lone surrogate in a job id": ('{"kind": "experiment", "name": "martin2019_fit", '
                                     '"params": {"job": "\\ud800"}}', "unicode text"),
    "a lone surrogate in continue_from": ('{"kind": "pi2", "continue_from": "\\ud800"}',
                                          "continue_from"),
}


DEEP = 1
for _ in range(300):
    DEEP = [DEEP]
# found by probing the API (2026-12-14): each of these was a 500 or a 202 for a run that could
# not start (the biped grids were allocated by the API process itself)
RECIPE_CASES = {
    "an integer beyond any float": ({"kind": "experiment", "name": "stilman2005_pendulum",
                                     "params": {"alpha": 10**400}}, "beyond any float"),
    "params nested 300 deep": ({"kind": "experiment", "name": "stilman2005_pendulum",
                                "params": {"alpha": DEEP}}, "nested more than"),
    "a model parameter nested 300 deep": (spec_with(model__params={"A": DEEP}), "nested more than"),
    "a speed that overflows when squared": ({"kind": "experiment", "name": "martin2019_fig3_4",
                                             "params": {"speed": 1e300}}, "'speed' must lie within"),
    "a biped grid axis of 1e18 points": ({"kind": "experiment", "name": "martin2019_basins",
                                          "params": {"leg_divisions": 1e18}}, "leg_divisions"),
    "a biped phase grid of 1e12 nodes": ({"kind": "experiment", "name": "martin2019_biped_policy",
                                          "params": {"leg_divisions": 10_000, "step_divisions": 10_000}},
                                         "phase grid"),
    "a negative rollout length": ({"kind": "experiment", "name": "martin2019_basins",
                                   "params": {"rollout_duration": -1}}, "rollout_duration"),
    "gait-event samples of 1e18": ({"kind": "experiment", "name": "martin2019_gait_events",
                                    "params": {"samples": 1e18}}, "samples"),
    "a motion library of 1e12 trajectories": ({"kind": "experiment",
                                                "name": "martin2019_motion_library",
                                                "params": {"job": "j", "x_dot_divisions": 10_000,
                                                           "apex_z_divisions": 10_000,
                                                           "stance_z_divisions": 10_000}},
                                               "trajectories"),
    "a pendulum sweep limit of 0.5": ({"kind": "experiment", "name": "stilman2005_pendulum",
                                        "params": {"max_iterations": 0.5}}, "max_iterations"),
    "a pendulum sweep that never ends": ({"kind": "experiment", "name": "stilman2005_pendulum",
                                          "params": {"torque_divisions": 1e18}}, "torque_divisions"),
    "a pendulum rollout shorter than one step": ({"kind": "experiment",
                                                  "name": "stilman2005_pendulum",
                                                  "params": {"dt": 100}}, "duration_s"),
    "a negative pendulum weight": ({"kind": "experiment", "name": "stilman2005_pendulum",
                                    "params": {"alpha": -1}}, "non-negative"),
    "a zero tolerance": ({"kind": "experiment", "name": "martin2019_fig3_4",
                          "params": {"tolerance": 0}}, "tolerance"),
    "a swing-leg angle of 1e300°": ({"kind": "experiment", "name": "morimoto2003_swing_leg",
                                    "params": {"goal_hip_deg": 1e300}}, "goal_hip_deg"),
    "a swing-leg friction of 1e300": ({"kind": "experiment", "name": "morimoto2003_swing_leg",
                                       "params": {"friction_max": 1e300}}, "friction_max"),
    "a backward walking speed": ({"kind": "experiment", "name": "morimoto2003",
                                  "params": {"v_desired": -0.4}}, "v_desired"),
    # found by probing the recipes (2026-12-19): these were accepted, and the designs or the
    # walks then overflowed or ran on NaN states
    "a walking control weight of 1e308": ({"kind": "experiment", "name": "morimoto2003",
                                           "params": {"R": 1e308}}, "'R'"),
    "a walking speed of 1e10 m/s": ({"kind": "experiment", "name": "morimoto2003",
                                     "params": {"v_desired": 1e10}}, "v_desired"),
    "a walking friction of 1e300": ({"kind": "experiment", "name": "morimoto2003",
                                     "params": {"friction_hip": 1e300}}, "friction_hip"),
    "learnings that keep more than the budget": ({"kind": "experiment", "name": "anjidani2017",
                                                  "params": {"updates": 100_000, "rollouts": 1000,
                                                             "restarts": 100}}, "GiB"),
    "a fit's own leg length (it reads the solve's)": ({"kind": "experiment", "name": "martin2019_fit",
                            "params": {"job": "j", "leg_length": 0.9}}, "leg_length"),
    # found by probing (2026-12-20): each was accepted and ran
    "a negative least phase time": ({"kind": "experiment", "name": "martin2019_motion_library",
                                     "params": {"job": "j", "min_phase_time": -1}},
                                    "min_phase_time"),
    "a library of repeated starts": ({"kind": "experiment", "name": "martin2019_motion_library",
                                      "params": {"job": "j", "x_dot_low": 1.0, "x_dot_high": 1.0}},
                                     "x_dot_divisions 1"),
    "apex heights below the ground": ({"kind": "experiment", "name": "martin2019_fig3_4",
                                       "params": {"apex_low": -1}}, "above the ground"),
    "a gait-event step of 1e-9 s": ({"kind": "experiment", "name": "martin2019_gait_events",
                                     "params": {"step": 1e-9}}, "between two checks"),
    "a pi2 degree below eq. (A.1)'s": ({"kind": "pi2", "degree": 2}, "at least"),
    # the value quoted as the JSON wrote it (it read "not str '3'", "not bool True")
    "a pi2 count given as a flag": ({"kind": "pi2", "updates": True},
                                    "must be a JSON number, not true"),
    "a pi2 count given as text": ({"kind": "pi2", "rollouts": "3"},
                                  'must be a JSON number, not \\"3\\"'),
    "a pi2 walk of 1e300 samples": ({"kind": "pi2", "dt": 1e-297, "impact_dt": 1e-300,
                                     "test_impact_dt": 1e-300}, "e+"),
}


@pytest.mark.parametrize("case", sorted(RECIPE_CASES))
def test_bad_recipe_and_pi2_specs_are_refused(sqlite_service, case):
    spec, mentioned = RECIPE_CASES[case]
    before = job_count(sqlite_service)
    with sqlite_service.client() as http:
        response = http.post("/v1/jobs", content=json.dumps(spec),
                             headers={"content-type": "application/json"})
    assert response.status_code == 422, response.text[:500]
    assert mentioned.lower() in response.text.lower(), response.text[:500]
    assert len(response.content) < 2000, response.text[:500]
    assert job_count(sqlite_service) == before


# found by probing the API on Postgres (2026-12-17): its text holds no NUL, and looking one up
# was a 500 on every job route
NUL_PATHS = ("/v1/jobs/a%00b", "/v1/jobs/a%00b/events", "/v1/jobs/a%00b/artifacts",
             "/v1/jobs/a%00b/artifacts/x", "/v1/jobs/a%00b/library/nearest?state=1,1,1")
NUL_SPECS = ('{"kind": "experiment", "name": "martin2019_fit", "params": {"job": "a\\u0000b"}}',
             '{"kind": "pi2", "continue_from": "a\\u0000b"}')


def test_odd_ids_are_not_found_and_not_echoed_whole(service, failing_job):
    before = job_count(service)
    with service.client() as http:
        for path in NUL_PATHS:
            assert http.get(path).status_code == 404, path
        for path in ("/v1/jobs/" + "x" * 10_000, f"/v1/jobs/{failing_job}/artifacts/" + "x" * 10_000):
            response = http.get(path)
            assert response.status_code == 404 and len(response.content) < 500, response.text[:500]
        assert http.post("/v1/jobs/a%00b/cancel").status_code == 404
        assert http.get(f"/v1/jobs/{failing_job}/artifacts/x%00y").status_code == 404
        for body in NUL_SPECS:
            response = http.post("/v1/jobs", content=body,
                                 headers={"content-type": "application/json"})
            assert response.status_code == 422, response.text[:500]
            assert "does not exist" in response.text, response.text[:500]
    assert job_count(service) == before


LONG = "x" * 1_000_000
# found by probing the API: a 1 MB name came back whole in its 422
LONG_INPUT_CASES = {
    "model name": spec_with(model__name=LONG),
    "parameter name": spec_with(model__params={LONG: 1.0}),
    "unknown field": {**LINEAR_MIN_TIME, LONG: 1},
    "recipe name": {"kind": "experiment", "name": LONG},
    "recipe's job id": {"kind": "experiment", "name": "martin2019_fit", "params": {"job": LONG}},
    "recipe's choice": {"kind": "experiment", "name": "martin2019_fit",
                        "params": {"job": "j", "gait": LONG}},
    "pi2 scenario": {"kind": "pi2", "scenario": LONG},
    # found by probing the API on Postgres (2026-12-17): these three came back whole too
    "pi2 update rule": {"kind": "pi2", "update_rule": LONG},
    "pi2 learned gait": {"kind": "pi2", "learned_gait": LONG},
    "job kind": {"kind": LONG},
    "100 000 unknown fields": {**LINEAR_MIN_TIME, **{f"field{i}": 1 for i in range(100_000)}},
}


@pytest.mark.parametrize("case", sorted(LONG_INPUT_CASES))
def test_a_huge_name_gets_a_short_answer(sqlite_service, case):
    before = job_count(sqlite_service)
    with sqlite_service.client() as http:
        response = http.post("/v1/jobs", json=LONG_INPUT_CASES[case])
    assert response.status_code == 422, response.text[:300]
    assert len(response.content) < 2000, response.text[:300]
    assert job_count(sqlite_service) == before


def job_count(service) -> int:
    with session_for(service.database_url) as session:
        return jobs.count(session)


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_spec_is_refused_and_not_stored(sqlite_service, case):
    spec, mentioned = CASES[case]
    before = job_count(sqlite_service)
    with sqlite_service.client() as http:
        response = http.post("/v1/jobs", json=spec)
    assert response.status_code == 422, response.text
    assert mentioned.lower() in response.text.lower()
    assert job_count(sqlite_service) == before


@pytest.mark.parametrize("case", sorted(RAW_CASES))
def test_non_finite_or_malformed_json_is_refused(sqlite_service, case):
    body, mentioned = RAW_CASES[case]
    before = job_count(sqlite_service)
    with sqlite_service.client() as http:
        response = http.post("/v1/jobs", content=body, headers={"content-type": "application/json"})
    assert response.status_code == 422, response.text
    assert mentioned.lower() in response.text.lower()
    assert job_count(sqlite_service) == before


def test_memory_budget_names_need_and_budget(sqlite_service):
    spec = {"kind": "dp", "model": {"name": "linear", "params": {
                "A": [[0.0] * 6 for _ in range(6)], "B": [[1.0] for _ in range(6)]}},
            "grid": {"lower": [-1] * 6, "upper": [1] * 6, "divisions": [201] * 6},
            "actions": {"lower": [-1], "upper": [1], "divisions": [3]},
            "cost": {"type": "discounted", "gamma": 0.99}, "dt": 0.01}
    before = job_count(sqlite_service)
    with sqlite_service.client() as http:
        response = http.post("/v1/jobs", json=spec)
    assert response.status_code == 422, response.text
    detail = response.json()["detail"]
    assert "201^6" in detail and "GiB" in detail and "STRIDER_MAX_TABLE_BYTES" in detail
    assert "budget 4.0 GiB" in detail
    assert job_count(sqlite_service) == before


def test_budget_counts_what_the_core_allocates_beyond_the_value_tables():
    from api.schemas import DPJobSpec
    from api.validation import SpecError, check
    from storage.settings import Settings

    # 181² states: the two value tables (256 KiB) fit 1 MiB, the cached transitions do not.
    spec = DPJobSpec.model_validate(spec_with(grid__divisions=[181, 181]))
    assert check(spec, Settings(max_table_bytes=64 << 20))["grid"]["divisions"] == [181, 181]
    with pytest.raises(SpecError, match=r"needs 2\.\d MiB of tables \(181\^2 = 32,761 states\); "
                                         r"budget 1\.0 MiB"):
        check(spec, Settings(max_table_bytes=1 << 20))


def traced_peak(run) -> int:
    """The most bytes Python's allocators (NumPy's included) held at once during ``run()``."""
    tracemalloc.start()
    try:
        run()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize("changes", [
    {"cache_transitions": False},                                   # min-time, on the fly
    {"cache_transitions": True},                                    # min-time, cached
    {"actions": {"lower": [-1], "upper": [1], "samples": 3}},       # min-time, sampled
    {"cost": {"type": "discounted", "gamma": 0.9}, "cache_transitions": False},
    {"model": {"name": "linear", "params": {"A": [[0, 1], [0, 0]], "B": [[0, 1], [1, 0]]}},
     "actions": {"lower": [-1, -1], "upper": [1, 1], "divisions": [3, 3]}},
], ids=["min_time", "min_time_cached", "min_time_samples", "discounted", "two_actions"])
def test_budget_holds_what_a_solve_allocates_at_its_peak(changes):
    """The estimate a job is admitted by is the solve's peak, its result's arrays included:
    a min-time solve's float64 times and basin masks took it to 1.7 times the estimate
    (a 4800² grid under a 400 MiB budget peaked 657 MiB above the worker's idle memory)."""
    from core.dp.solver import solve
    from core.dp.spec import problem_from_spec, table_bytes

    spec = {**spec_with(grid__divisions=[300, 300]), "max_iterations": 3, **changes}
    solve(problem_from_spec({**spec, "grid": {**spec["grid"], "divisions": [5, 5]}}))  # compiled
    problem = problem_from_spec(spec)
    peak = traced_peak(lambda: solve(problem))
    assert peak <= 1.05 * table_bytes(problem), (peak, table_bytes(problem))


@pytest.mark.parametrize("recipe, params", [
    ("martin2019_basins", {"flight_z_divisions": 7, "alpha_deg_divisions": 11, "leg_divisions": 5,
                           "step_divisions": 8, "x_dot_low": 0.0, "x_dot_divisions": 21,
                           "z_dot_divisions": 21, "max_rounds": 2}),
    ("martin2019_gait_events", {"max_rounds": 2}),
])
def test_budget_holds_what_a_biped_solve_allocates_at_its_peak(recipe, params):
    """A biped solve's estimate holds its peak, the result's float64 times included (they
    took a phase solve to 1.24 and a gait-event solve to 1.29 times the estimate)."""
    from core.biped import solve as phase_solve
    from core.biped.gait_events import solve as event_solve
    from core.experiments import biped_common, get_experiment, martin2019_gait_events

    v = get_experiment(recipe).validate(params)
    if recipe == "martin2019_basins":
        problem, solve = biped_common.problem(v, biped_common.targets_of(v)[0]), phase_solve
    else:
        target = next(iter(martin2019_gait_events.targets(v).values()))
        problem, solve = martin2019_gait_events.problem(v, target), event_solve
    solve(problem)                                  # compiled
    peak = traced_peak(lambda: solve(problem))
    assert peak <= 1.05 * problem.table_bytes(), (peak, problem.table_bytes())


def test_huge_min_time_grid_is_refused_without_allocating(sqlite_service):
    spec = {"kind": "dp", "model": {"name": "linear", "params": {
                "A": [[0.0] * 6 for _ in range(6)], "B": [[1.0] for _ in range(6)]}},
            "grid": {"lower": [-1] * 6, "upper": [1] * 6, "divisions": [201] * 6},
            "actions": {"lower": [-1], "upper": [1], "divisions": [3]},
            "cost": {"type": "min_time", "target": {"lower": [-0.1] * 6, "upper": [0.1] * 6}},
            "dt": 0.01}
    before = job_count(sqlite_service)
    with sqlite_service.client() as http:
        response = http.post("/v1/jobs", json=spec)
    assert response.status_code == 422, response.text
    assert "201^6" in response.json()["detail"] and "STRIDER_MAX_TABLE_BYTES" in response.json()["detail"]
    assert job_count(sqlite_service) == before


def test_job_list_refuses_an_unknown_kind(sqlite_service):
    with sqlite_service.client() as http:
        response = http.get("/v1/jobs", params={"kind": "bogus"})
        assert response.status_code == 422 and "kind" in response.text
        assert http.get("/v1/jobs", params={"kind": "dp"}).status_code == 200


def test_a_body_not_sent_as_json_is_told_to_say_so(sqlite_service):
    # found by probing (2026-12-20): text/plain got "Input should be a valid dictionary"
    before = job_count(sqlite_service)
    with sqlite_service.client() as http:
        for kind in ("text/plain", "application/x-www-form-urlencoded"):   # curl -d's default
            response = http.post("/v1/jobs", content=json.dumps(LINEAR_MIN_TIME),
                                 headers={"content-type": kind})
            assert response.status_code == 415, response.text
            assert "application/json" in response.json()["detail"] and kind in response.text
    assert job_count(sqlite_service) == before
