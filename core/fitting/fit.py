"""Fit linear models to a sampled value function, as thesis Sec. 4.1 does for each phase."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.fitting.basis import evaluate
from core.fitting.ogk import inliers
from core.fitting.regression import SubsetFit, best_subsets

MAX_SAMPLES = 50_000


@dataclass
class ValueFit:
    """Outcome of a fit.

    Attributes:
        table: the best model of each size, like a row of Tables 4.2–4.7.
        samples: points drawn from the value function.
        kept: points left after removing outliers.
    """

    table: list[SubsetFit]
    samples: int
    kept: int


def fit_value_function(state: dict[str, np.ndarray], value: np.ndarray, basis: list[str],
                       max_terms: int, samples: int = MAX_SAMPLES, seed: int = 0,
                       quantile: float = 0.975) -> ValueFit:
    """Sample ≤ ``samples`` finite points, drop OGK outliers of (state, value), search subsets.

    ``state`` maps variable names (z, xd, zd, l, ld, x_foot, l0 …) to (n,) arrays aligned
    with ``value``; scalars such as l0 may be plain numbers.
    """
    if not 1 <= samples <= MAX_SAMPLES:
        raise ValueError(f"samples must be between 1 and {MAX_SAMPLES:,}")
    value = np.asarray(value, dtype=np.float64).ravel()
    arrays = {k: np.broadcast_to(np.asarray(v, dtype=np.float64), value.shape)
              for k, v in state.items()}
    finite = np.isfinite(value) & np.all([np.isfinite(a) for a in arrays.values()], axis=0)
    index = np.flatnonzero(finite)
    rng = np.random.default_rng(seed)
    if len(index) > samples:
        index = np.sort(rng.choice(index, samples, replace=False))
    if len(index) < max_terms + 2:
        raise ValueError(f"only {len(index)} finite points to fit")
    drawn = {k: a[index] for k, a in arrays.items()}
    target = value[index]
    varying = [a for a in drawn.values() if np.ptp(a) > 0]
    keep = inliers(np.column_stack(varying + [target]), quantile)
    columns = evaluate(basis, {k: a[keep] for k, a in drawn.items()})
    return ValueFit(best_subsets(columns, target[keep], max_terms), len(index), int(keep.sum()))
