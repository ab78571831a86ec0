"""The learned error dynamics of Morimoto et al. Sec. III-C and Appendix C (eq. 19–21).

    ΔF̂(x, u, i) = Σ_k α_k(i) β_kᵀ x̃_k / Σ_k α_k(i),   α_k(i) = exp(−½ D (i − c_k)²),
    x̃_k = (x, u, 1, i − c_k)

N_b receptive fields sit at even intervals c_k along the trajectory's time index, each with a
local linear model β_k. Receptive Field Weighted Regression fits each field by recursive
least squares on the samples it weights; with a fixed distance metric D and no forgetting
that recursion converges to the weighted ridge regression solved here in one go, which is
the form used (the fields do not adapt D: the paper places them by hand too).

For a fixed i the model is affine in (x, u): ΔF̂ = A_i x + B_i u + c_i. ``affine_corrections``
returns those maps for every step, which is how the DDP problem takes the corrected model
x_{i+1} = F(x_i, u_i) + ΔF̂(x_i, u_i, i) of eq. (11).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ErrorModel:
    """Receptive fields at ``centres`` (time indices) with metric ``metric`` (D of eq. 21);
    ``beta`` (N_b, n + m + 2, n) maps x̃_k = (x, u, 1, i − c_k) to the error of x_{i+1}."""

    centres: np.ndarray
    metric: float
    beta: np.ndarray

    def weights(self, i) -> np.ndarray:
        """The normalised α_k(i), (len(i), N_b)."""
        d = np.asarray(i, dtype=np.float64)[:, None] - self.centres[None, :]
        a = np.exp(-0.5 * self.metric * d * d)
        return a / a.sum(axis=1, keepdims=True)

    def predict(self, i, x, u) -> np.ndarray:
        """ΔF̂ for samples i (S,), x (S, n), u (S, m)."""
        i = np.asarray(i, dtype=np.float64)
        alpha = self.weights(i)
        out = np.zeros((len(i), self.beta.shape[2]))
        for k, (c, b) in enumerate(zip(self.centres, self.beta)):
            out += alpha[:, k:k + 1] * (_augmented(x, u, i - c) @ b)
        return out

    def affine_corrections(self, steps: int) -> np.ndarray:
        """(steps, n, n + m + 1): row i maps (x, u, 1) to ΔF̂(x, u, i)."""
        i = np.arange(steps, dtype=np.float64)
        alpha = self.weights(i)
        offsets = i[:, None] - self.centres[None, :]
        # the (i − c_k) column folds into the constant of each field at that i
        linear = np.einsum("ik,kan->ina", alpha, self.beta[:, :-1, :])
        linear[:, :, -1] += np.einsum("ik,ik,kn->in", alpha, offsets, self.beta[:, -1, :])
        return np.ascontiguousarray(linear)

    def drift_corrections(self, x, u) -> np.ndarray:
        """(steps, n, n + m + 1) with the model's value along the trajectory x (steps, n),
        u (steps, m) as a constant per step and no slopes: for data from a periodic gait,
        which pins down the error along the gait but not how it changes off it."""
        steps, n, m = len(u), x.shape[1], u.shape[1]
        out = np.zeros((steps, n, n + m + 1))
        out[:, :, -1] = self.predict(np.arange(steps), x[:steps], u)
        return out


def _augmented(x, u, offset) -> np.ndarray:
    return np.hstack([x, u, np.ones((len(x), 1)), np.asarray(offset)[:, None]])


def fit(i, x, u, error, steps: int, basis: int = 20, ridge: float = 1e-6) -> ErrorModel:
    """Fit N_b = ``basis`` fields at even intervals over [0, steps) to samples of the error
    ``error`` = x_{i+1} − F(x_i, u_i) observed at time indices ``i``.

    Each field solves (X̃ᵀ W X̃ + ridge·I) β = X̃ᵀ W e with W its α_k; the ridge term keeps a
    field well posed where the samples barely vary (a periodic gait visits nearly the same
    (x, u) at the same i on every step)."""
    i, x, u, error = (np.asarray(a, dtype=np.float64) for a in (i, x, u, error))
    if not (len(i) == len(x) == len(u) == len(error)) or len(i) == 0:
        raise ValueError("i, x, u and error need the same, non-zero number of samples")
    if basis < 1 or steps < 1:
        raise ValueError("basis and steps must be positive")
    spacing = steps / basis
    centres = (np.arange(basis) + 0.5) * spacing
    metric = 1.0 / spacing ** 2
    beta = np.empty((basis, x.shape[1] + u.shape[1] + 2, error.shape[1]))
    for k, c in enumerate(centres):
        a = np.exp(-0.5 * metric * (i - c) ** 2)
        X = _augmented(x, u, i - c)
        scale = np.sqrt(np.mean(X * X, axis=0)) + 1e-12   # ridge on a common scale
        Xs = X / scale
        lhs = Xs.T @ (a[:, None] * Xs) + ridge * max(a.sum(), 1.0) * np.eye(X.shape[1])
        beta[k] = np.linalg.solve(lhs, Xs.T @ (a[:, None] * error)) / scale[:, None]
    return ErrorModel(centres, metric, beta)


__all__ = ["ErrorModel", "fit"]
