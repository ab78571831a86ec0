"""The small dense solver the five-link dynamics and the DDP policy share."""

import numpy as np

from core.linear_solve import solve


def test_solve_pivots_where_the_leading_entry_is_zero():
    rng = np.random.default_rng(3)
    for n in (2, 5, 9):
        A = rng.normal(size=(n, n))
        A[0, 0] = 0.0                    # no solution without a row exchange
        b, out = rng.normal(size=n), np.empty(n)
        solve(A.copy(), b.copy(), out)
        assert np.allclose(out, np.linalg.solve(A, b), rtol=1e-12, atol=1e-12)
