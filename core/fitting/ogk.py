"""Orthogonalized Gnanadesikan–Kettenring robust covariance (Maronna & Zamar 2002).

Used to drop the points of a value-function sample that lie far from its bulk (the
thesis removes the high-cost states outside the reachable set this way, Sec. 4.1).
"""

from __future__ import annotations

import numpy as np
from scipy.stats import chi2


def _scale(x: np.ndarray) -> np.ndarray:
    """Robust scale of each column: the normalised median absolute deviation."""
    mad = np.median(np.abs(x - np.median(x, axis=0)), axis=0) * 1.4826
    return np.where(mad > 0, mad, np.std(x, axis=0) + 1e-300)


def _location(x: np.ndarray) -> np.ndarray:
    return np.median(x, axis=0)


def ogk(x: np.ndarray, iterations: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Robust (location, covariance) of the rows of ``x`` (n, p)."""
    x = np.asarray(x, dtype=np.float64)
    n, p = x.shape
    transform = np.eye(p)
    z = x
    for _ in range(iterations):
        s = _scale(z)
        y = z / s
        u = np.eye(p)
        for j in range(p):  # Gnanadesikan–Kettenring pairwise covariances
            for k in range(j + 1, p):
                a = _scale((y[:, j] + y[:, k])[:, None])[0] ** 2
                b = _scale((y[:, j] - y[:, k])[:, None])[0] ** 2
                u[j, k] = u[k, j] = (a - b) / 4
        _, vectors = np.linalg.eigh(u)
        step = np.diag(1 / s) @ vectors
        transform = transform @ step
        z = z @ step
    location_z = _location(z)
    spread = _scale(z) ** 2
    inverse = np.linalg.inv(transform)
    location = location_z @ inverse
    covariance = inverse.T @ np.diag(spread) @ inverse
    return location, covariance


def inliers(x: np.ndarray, quantile: float = 0.975) -> np.ndarray:
    """(n,) bool: rows whose robust Mahalanobis distance is within the χ² quantile."""
    x = np.asarray(x, dtype=np.float64)
    location, covariance = ogk(x)
    d = x - location
    distance = np.einsum("ij,jk,ik->i", d, np.linalg.pinv(covariance), d)
    return distance <= chi2.ppf(quantile, x.shape[1])
