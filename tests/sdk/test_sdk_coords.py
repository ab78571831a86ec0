"""Artifact.coords gives the grid's own coordinates, bit for bit.

Found by probing (2027-01): the SDK computed them with np.linspace (and lower + span·k/n on
periodic axes), which differed from the service's grid (lower + k·spacing, the points the
solver used and the slice endpoint's `coords` and `at`) by an ulp on 1034 of 2000 random
bounded axes and 1920 of 2000 periodic ones: a pendulum's θ axis of 60 points matched none
of a slice's coords exactly at its last points."""

import math

import numpy as np
import pytest

from core.grid import Grid
from strider.job import Artifact


@pytest.mark.parametrize("periodic", [False, True])
def test_coords_equal_the_grid_points_exactly(periodic):
    rng = np.random.default_rng(0)
    for _ in range(300):
        lower, upper = float(rng.uniform(-10, 0)), float(rng.uniform(0.1, 10))
        n = int(rng.integers(2, 300))
        axis = {"name": "x", "unit": "", "lower": lower, "upper": upper, "divisions": n,
                "periodic": periodic}
        got = Artifact("value", np.zeros(n), [axis], {}).coords(0)
        np.testing.assert_array_equal(got, Grid.create([lower], [upper], [n], [periodic]).axis(0))


def test_the_pendulum_angle_axis():
    axis = {"name": "theta", "unit": "rad", "lower": -math.pi, "upper": math.pi,
            "divisions": 60, "periodic": True}
    got = Artifact("value", np.zeros(60), [axis], {}).coords("theta")
    np.testing.assert_array_equal(got, Grid.create([-math.pi], [math.pi], [60], [True]).axis(0))
    assert got[0] == -math.pi and len(got) == 60
