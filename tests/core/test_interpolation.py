"""Multilinear interpolation and point location against the NumPy reference."""

import numpy as np
import pytest

from core.dp import numpy_reference as ref
from core.grid import Grid
from core.interpolation import interpolate, locate


def _scratch(d):
    return np.empty(d), np.empty(d, dtype=np.int64)


def _random_grid(rng, d):
    lower = rng.uniform(-2, 0, d)
    upper = lower + rng.uniform(0.5, 3, d)
    divisions = rng.integers(2, 7, d)
    periodic = rng.random(d) < 0.4
    return Grid.create(lower, upper, divisions, periodic)


@pytest.mark.parametrize("d", [1, 2, 3, 4, 5, 6])
def test_interpolation_matches_reference_on_random_points(d):
    rng = np.random.default_rng(d)
    grid = _random_grid(rng, d)
    table = rng.standard_normal(grid.shape).astype(np.float32)
    lower, spacing, n, periodic, strides = grid.kernel_arrays()
    x = rng.uniform(np.asarray(grid.lower) - 1, np.asarray(grid.upper) + 1, (200, d))
    expected_pos, expected_inside = ref.locate(grid, x, clamp=True)
    expected = ref.interpolate(grid, table.astype(np.float64), expected_pos)
    pos = np.empty(d)
    for k in range(len(x)):
        assert locate(x[k], lower, spacing, n, periodic, 1, pos)
        np.testing.assert_allclose(pos, expected_pos[k], atol=1e-12)
        got = interpolate(table.ravel(), pos, n, periodic, strides, *_scratch(grid.ndim))
        assert got == pytest.approx(expected[k], abs=1e-5)


def test_interpolation_is_exact_on_grid_points_and_linear_between():
    grid = Grid.create([0.0, -1.0], [1.0, 1.0], [3, 5])
    pts = grid.points()
    table = (2 * pts[:, 0] - 3 * pts[:, 1] + 0.5).reshape(grid.shape)
    lower, spacing, n, periodic, strides = grid.kernel_arrays()
    pos = np.empty(2)
    for x in [(0.0, -1.0), (1.0, 1.0), (0.5, 0.0), (0.3, 0.77), (0.99, -0.42)]:
        locate(np.array(x), lower, spacing, n, periodic, 0, pos)
        assert interpolate(table.ravel(), pos, n, periodic, strides, *_scratch(grid.ndim)) == pytest.approx(
            2 * x[0] - 3 * x[1] + 0.5, abs=1e-12)


def test_periodic_axis_wraps_between_last_and_first_point():
    grid = Grid.create([-np.pi], [np.pi], [4], [True])
    table = np.array([0.0, 1.0, 2.0, 3.0])
    lower, spacing, n, periodic, strides = grid.kernel_arrays()
    pos = np.empty(1)
    # halfway between the last point (π/2) and the first (−π ≡ π)
    assert locate(np.array([0.75 * np.pi]), lower, spacing, n, periodic, 0, pos)
    assert interpolate(table, pos, n, periodic, strides, *_scratch(1)) == pytest.approx(1.5, abs=1e-12)
    assert locate(np.array([2 * np.pi]), lower, spacing, n, periodic, 0, pos)  # ≡ 0, point 2
    assert pos[0] == pytest.approx(2.0)


def test_points_outside_a_bounded_axis_are_flagged_unless_clamped():
    grid = Grid.create([0.0], [1.0], [11])
    lower, spacing, n, periodic, _ = grid.kernel_arrays()
    pos = np.empty(1)
    assert not locate(np.array([1.2]), lower, spacing, n, periodic, 0, pos)
    assert locate(np.array([1.2]), lower, spacing, n, periodic, 1, pos)
    assert pos[0] == pytest.approx(10.0)
    assert not locate(np.array([np.nan]), lower, spacing, n, periodic, 1, pos)
