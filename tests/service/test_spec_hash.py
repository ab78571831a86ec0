"""The spec a job stores, and so its ``spec_hash``, is the same for specs that ask for the
same run: key order, defaults left out or given, and a count written as 121 or 121.0."""

from pydantic import TypeAdapter

from api import validation
from api.schemas import JobSpec
from storage.settings import Settings

SPEC = TypeAdapter(JobSpec)


def stored(spec: dict, tmp_path) -> dict:
    return validation.check(SPEC.validate_python(spec), Settings(data_dir=tmp_path))


def test_a_recipe_count_or_flag_written_as_a_whole_float_is_stored_and_hashed_as_the_integer(tmp_path):
    plain = stored({"kind": "experiment", "name": "stilman2005_pendulum", "params": {}}, tmp_path)
    given = stored({"kind": "experiment", "name": "stilman2005_pendulum",
                    "params": {"theta_divisions": 121.0, "velocity_limit": 12}}, tmp_path)
    assert given == plain and type(given["params"]["theta_divisions"]) is int
    assert validation.spec_hash(given) == validation.spec_hash(plain)
    flag = stored({"kind": "experiment", "name": "morimoto2003_swing_leg",
                   "params": {"raise_G": 1.0, "trials": 10.0, "seed": 0.0}}, tmp_path)
    default = stored({"kind": "experiment", "name": "morimoto2003_swing_leg"}, tmp_path)
    assert validation.spec_hash(flag) == validation.spec_hash(default)
    assert type(flag["params"]["seed"]) is int


def test_dp_specs_that_differ_only_in_form_share_their_hash(tmp_path):
    from tests.conftest import LINEAR_MIN_TIME
    reordered = dict(reversed(list(LINEAR_MIN_TIME.items())))
    explicit = {**LINEAR_MIN_TIME, "substeps": 1, "basin_epsilon": 1e-4, "cache_transitions": None,
                "grid": {**LINEAR_MIN_TIME["grid"], "divisions": [41.0, 41]}}
    hashes = {validation.spec_hash(stored(s, tmp_path)) for s in (LINEAR_MIN_TIME, reordered, explicit)}
    assert len(hashes) == 1
    other = {**LINEAR_MIN_TIME, "actions": {**LINEAR_MIN_TIME["actions"], "seed": 1}}
    assert validation.spec_hash(stored(other, tmp_path)) not in hashes
