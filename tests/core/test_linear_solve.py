"""The small dense solver the five-link dynamics and the DDP policy share."""

import numpy as np

from core.linear_solve import solve_rows


def test_solve_rows_solves_every_right_hand_side_with_pivoting():
    rng = np.random.default_rng(3)
    for n, r in ((2, 1), (3, 4), (9, 11)):
        A = rng.normal(size=(n, n))
        A[0, 0] = 0.0                    # no solution without a row exchange
        B = rng.normal(size=(r, n))
        got = B.copy()
        solve_rows(A.copy(), got)
        assert np.allclose(got, np.linalg.solve(A, B.T).T, rtol=1e-12, atol=1e-12)
