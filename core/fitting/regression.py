"""Linear models of a value function over basis functions (thesis eq. 4.2–4.4)."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np


def least_squares(basis: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Weights w minimising |B w − v|, by SVD: B = U W Vᵀ, w = V W⁺ Uᵀ v (eq. 4.2–4.3)."""
    u, s, vt = np.linalg.svd(basis, full_matrices=False)
    cutoff = s.max() * max(basis.shape) * np.finfo(float).eps if s.size else 0.0
    inverse = np.where(s > cutoff, 1.0 / np.where(s > cutoff, s, 1.0), 0.0)
    return vt.T @ (inverse * (u.T @ target))


def r_squared(target: np.ndarray, fitted: np.ndarray) -> float:
    """Coefficient of determination, eq. 4.4."""
    spread = np.sum((target - target.mean()) ** 2)
    return float(1.0 - np.sum((target - fitted) ** 2) / spread) if spread > 0 else 0.0


@dataclass
class SubsetFit:
    """The best model of one size.

    Attributes:
        terms: names of the basis functions used (the constant is always included).
        weights: name -> weight, the constant under "1".
        r2: its coefficient of determination.
    """

    terms: tuple[str, ...]
    weights: dict
    r2: float


def best_subsets(columns: dict[str, np.ndarray], target: np.ndarray,
                 max_terms: int) -> list[SubsetFit]:
    """For each size 1..max_terms, the subset of ``columns`` with the highest R².

    Every combination is tried, as the thesis does (2^n − 1 fits for n candidates); a
    constant term is part of every model.
    """
    names = list(columns)
    if not 1 <= max_terms <= len(names):
        raise ValueError(f"max_terms must be between 1 and {len(names)}")
    matrix = np.column_stack([columns[n] for n in names])
    ones = np.ones((len(target), 1))
    best = []
    for size in range(1, max_terms + 1):
        top = None
        for combo in itertools.combinations(range(len(names)), size):
            basis = np.hstack([ones, matrix[:, combo]])
            w = least_squares(basis, target)
            r2 = r_squared(target, basis @ w)
            if top is None or r2 > top.r2:
                top = SubsetFit(tuple(names[i] for i in combo),
                                {"1": float(w[0]), **{names[i]: float(wi) for i, wi in zip(combo, w[1:])}},
                                r2)
        best.append(top)
    return best
