"""Parametric value-function fits on synthetic data with a known answer."""

import numpy as np
import pytest

from core.fitting.basis import COM_BASIS, LEG_BASIS, evaluate
from core.fitting.fit import fit_value_function
from core.fitting.ogk import inliers, ogk
from core.fitting.regression import best_subsets, least_squares, r_squared


def _flight_states(n, rng):
    return {"z": rng.uniform(0.8, 1.2, n), "xd": rng.uniform(1, 4, n),
            "zd": rng.uniform(-2, 2, n), "l0": 1.0}


def test_svd_least_squares_matches_numpy_and_survives_a_singular_basis():
    rng = np.random.default_rng(0)
    b = rng.standard_normal((200, 4))
    v = b @ np.array([1.0, -2.0, 0.5, 3.0]) + 0.01 * rng.standard_normal(200)
    np.testing.assert_allclose(least_squares(b, v), np.linalg.lstsq(b, v, rcond=None)[0], atol=1e-10)
    singular = np.hstack([b, b[:, :1]])  # a repeated column
    w = least_squares(singular, v)
    np.testing.assert_allclose(singular @ w, b @ np.linalg.lstsq(b, v, rcond=None)[0], atol=1e-8)
    assert r_squared(v, b @ least_squares(b, v)) > 0.999


def test_exhaustive_search_recovers_the_generating_terms():
    rng = np.random.default_rng(1)
    s = _flight_states(3000, rng)
    v = 0.3 + 2.0 * s["z"] - 0.5 * s["xd"] ** 2 + 0.01 * rng.standard_normal(3000)
    columns = evaluate(list(COM_BASIS), s)
    table = best_subsets(columns, v, 3)
    assert set(table[1].terms) == {"z", "xd^2"}
    assert table[1].weights["z"] == pytest.approx(2.0, abs=0.02)
    assert table[1].weights["xd^2"] == pytest.approx(-0.5, abs=0.005)
    assert table[1].weights["1"] == pytest.approx(0.3, abs=0.05)
    assert table[0].r2 < table[1].r2 <= table[2].r2 and table[1].r2 > 0.99


def test_ogk_is_robust_to_outliers_and_flags_them():
    rng = np.random.default_rng(2)
    cov = np.array([[1.0, 0.8], [0.8, 2.0]])
    x = rng.multivariate_normal([1.0, -1.0], cov, 4000)
    bad = rng.choice(4000, 400, replace=False)
    x[bad] += np.array([15.0, -20.0])
    location, covariance = ogk(x)
    np.testing.assert_allclose(location, [1.0, -1.0], atol=0.15)
    np.testing.assert_allclose(covariance, cov, rtol=0.25, atol=0.15)
    keep = inliers(x)
    assert not keep[bad].any()
    assert keep.sum() > 0.9 * (4000 - 400)


def test_fit_value_function_samples_filters_and_fits():
    rng = np.random.default_rng(3)
    n = 80_000
    s = {**_flight_states(n, rng), "l": rng.uniform(0.8, 1.0, n), "ld": rng.uniform(-1, 1, n),
         "x_foot": rng.uniform(-0.5, 0.5, n)}
    v = 1.0 - 0.2 * s["l"] ** 2 + 0.7 * s["xd"] * s["x_foot"] + 0.005 * rng.standard_normal(n)
    v[rng.choice(n, 8000, replace=False)] = 50.0  # high costs outside a reachable set
    v[:10] = np.nan
    fit = fit_value_function(s, v, ["z", "xd", "l^2", "xd*x_foot", "ld"], max_terms=2, seed=4)
    assert fit.samples == 50_000 and fit.kept < 0.95 * fit.samples
    best = fit.table[1]
    assert set(best.terms) == {"l^2", "xd*x_foot"} and best.r2 > 0.99
    assert best.weights["xd*x_foot"] == pytest.approx(0.7, abs=0.01)


def test_bad_fit_requests_are_refused():
    s = _flight_states(100, np.random.default_rng(5))
    with pytest.raises(ValueError, match="unknown basis"):
        evaluate(["z", "teleport"], s)
    with pytest.raises(ValueError, match="max_terms"):
        best_subsets(evaluate(["z"], s), s["z"], 2)
    with pytest.raises(ValueError, match="samples"):
        fit_value_function(s, s["z"], ["z"], 1, samples=60_000)
    assert len(COM_BASIS) == 12 and len(LEG_BASIS) == 10  # Table 4.1
