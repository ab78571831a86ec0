"""A DDP or minimax-DDP problem (Morimoto, Zeglin and Atkeson 2003, Sec. II and Appendix A)."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Callable

import numpy as np


def _symmetric(name: str, a: np.ndarray, size: int, definite: bool) -> None:
    if a.shape != (size, size):
        raise ValueError(f"'{name}' must be a {size}×{size} matrix (got shape {a.shape})")
    if not np.all(np.isfinite(a)) or not np.allclose(a, a.T):
        raise ValueError(f"'{name}' must be finite and symmetric")
    least = np.linalg.eigvalsh(a).min() if size else 1.0
    if definite and not least > 0:
        raise ValueError(f"'{name}' must be positive definite (smallest eigenvalue {least:.3g})")
    if not least >= -1e-12:
        raise ValueError(f"'{name}' must be positive semi-definite (smallest eigenvalue "
                         f"{least:.3g})")


@dataclass(frozen=True)
class DDPProblem:
    """Minimise Σ r(x_i, u_i, w_i) + Φ(x_N) over u and, with disturbances, maximise over w.

    Attributes:
        step: the model's Numba transition ``step(x, u, w, p, dt, out)``.
        jacobian: optional, the model's analytic F_v, ``jacobian(x, u, w, p, dt, out)`` into
            (n, n + m + k), from which the linearisation and, in second order, the Hessian of
            V_x·F (its central differences) are taken; without it both difference ``step``.
        params: its packed parameters.
        dt: time step (s); the horizon is N = len(u_init) steps.
        x0: (n,) initial state.
        u_init: (N, m) initial controls.
        x_ref: (N + 1, n) the nominal trajectory x^d (its last row the terminal target).
        P, R, P_N: state, control and terminal weights (eq. 9, 13, 14).
        G: (k, k) disturbance weight of eq. (10); a (0, 0) matrix for standard DDP.
        feature, S, feature_ref: an optional model feature φ(x) (``feature(x, p, out)``, e.g.
            the centre-of-mass velocity of eq. 9) and its weight and target; S 0×0 for none.
        boundary: optional ``boundary(x0, xN) -> (cost, g_N, H_N, g_0, H_0)`` replacing the
            terminal cost Φ(x_N) = (x_N − x^d_N)ᵀ P_N (x_N − x^d_N): the periodic penalty
            Φ_p(x0, x_N) of Appendix B (eq. 16–18), with its gradients and Hessians in x_N and
            x0 (cross terms are left out).
        optimise_x0: optimise the initial state too (Appendix B: x0 is free), by a Newton step
            on V(x0) + Φ_p taken inside each line search.
        second_order: keep the dynamics' second derivatives in Q (eq. 15); False is iLQR.
        max_iterations, tolerance: stop when the relative change of the cost is below it.
        regularisation: initial μ added to Q_uu (and subtracted from Q_ww once the saddle
            test has passed without it).
        raise_G: minimax only: where a step's game has no saddle for G (Q_ww not negative
            definite) or only a barely concave one, raise that step's G until Q_ww ≤ −λ_min(G) I
            instead of failing the pass (``kernels``); the design is then the minimax solution
            for the raised weights it reports.
        correction: (N, n, n + m + 1) a learned affine error model added to every step,
            x_{i+1} = F(x_i, u_i, w_i) + C_i (x_i, u_i, 1) (eq. 11, ``error_model``); empty
            for none.
    """

    step: Callable
    params: np.ndarray
    dt: float
    x0: np.ndarray
    u_init: np.ndarray
    x_ref: np.ndarray
    P: np.ndarray
    R: np.ndarray
    P_N: np.ndarray
    G: np.ndarray
    feature: Callable | None = None
    S: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    feature_ref: np.ndarray = field(default_factory=lambda: np.zeros(0))
    boundary: Callable | None = None
    optimise_x0: bool = False
    second_order: bool = True
    max_iterations: int = 100
    tolerance: float = 1e-7
    regularisation: float = 1e-6
    raise_G: bool = False
    correction: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 0)))
    jacobian: Callable | None = None

    def __post_init__(self) -> None:
        # the kernels are compiled for float64 arrays: integer weights (JSON "G": [5, 20])
        # would otherwise fail deep inside Numba's typing
        for name in ("params", "x0", "u_init", "x_ref", "P", "R", "P_N", "G", "S", "feature_ref",
                     "correction"):
            object.__setattr__(self, name, np.ascontiguousarray(getattr(self, name),
                                                                dtype=np.float64))
        object.__setattr__(self, "dt", float(self.dt))
        object.__setattr__(self, "second_order", bool(self.second_order))
        validate(self)

    @property
    def minimax(self) -> bool:
        return self.G.shape[0] > 0

    @property
    def raise_floor(self) -> float:
        """What ``raise_G`` leaves Q_ww at, at most: −(G's smallest eigenvalue); 0 for off."""
        return float(np.linalg.eigvalsh(self.G)[0]) if self.raise_G and self.minimax else 0.0

    @property
    def steps(self) -> int:
        return self.u_init.shape[0]

    @cached_property
    def compiled(self):
        """(step, feature) as the compiled first-class functions the sweeps take (no feature:
        ``kernels.no_feature``), looked up once per problem (``derivatives.first_class``)."""
        from core.ddp.derivatives import STEP_SIGNATURE, first_class
        from core.ddp.kernels import FEATURE_SIGNATURE, no_feature
        feature = self.feature if self.feature is not None else no_feature
        return first_class(self.step, STEP_SIGNATURE), first_class(feature, FEATURE_SIGNATURE)

    @cached_property
    def linearization(self):
        """(step, analytic Jacobian, whether there is one) as ``kernels.linearize`` takes them,
        and ``kernels.backward`` the last two (no Jacobian: ``kernels.no_jacobian``)."""
        from core.ddp.derivatives import JACOBIAN_SIGNATURE, first_class
        from core.ddp.kernels import no_jacobian
        analytic = self.jacobian if self.jacobian is not None else no_jacobian
        return self.compiled[0], first_class(analytic, JACOBIAN_SIGNATURE), \
            self.jacobian is not None

    def boundary_terms(self, x0: np.ndarray, xN: np.ndarray):
        """(cost, g_N, H_N, g_0, H_0) of the terminal or periodic penalty."""
        if self.boundary is not None:
            return self.boundary(x0, xN)
        e = xN - self.x_ref[-1]
        n = xN.shape[0]
        return float(e @ self.P_N @ e), 2.0 * self.P_N @ e, 2.0 * self.P_N, np.zeros(n), \
            np.zeros((n, n))


def validate(pb: DDPProblem) -> None:
    """Raise ValueError for shapes that do not fit or weights that are not (semi-)definite."""
    n, (steps, m), k = pb.x0.shape[0], pb.u_init.shape, pb.G.shape[0]
    if pb.x0.ndim != 1 or pb.u_init.ndim != 2 or steps < 1:
        raise ValueError("x0 must be a vector and u_init an (N, m) array with N >= 1")
    if pb.x_ref.shape != (steps + 1, n):
        raise ValueError(f"x_ref must have shape (N + 1, n) = ({steps + 1}, {n}) "
                         f"(got {pb.x_ref.shape})")
    for name, a in (("x0", pb.x0), ("u_init", pb.u_init), ("x_ref", pb.x_ref)):
        if not np.all(np.isfinite(a)):
            raise ValueError(f"'{name}' must be finite")
    _symmetric("P", pb.P, n, False)
    _symmetric("P_N", pb.P_N, n, False)
    _symmetric("R", pb.R, m, True)
    _symmetric("G", pb.G, k, k > 0)
    _symmetric("S", pb.S, pb.S.shape[0], False)
    if pb.feature_ref.shape != (pb.S.shape[0],) or (pb.S.shape[0] and pb.feature is None):
        raise ValueError("a feature cost needs the feature kernel, S (f×f) and feature_ref (f,)")
    c = pb.correction
    if c.ndim != 3 or (c.shape[0] and (c.shape != (steps, n, n + m + 1)
                                       or not np.all(np.isfinite(c)))):
        raise ValueError(f"'correction' must be finite with shape (N, n, n + m + 1) = "
                         f"({steps}, {n}, {n + m + 1}) (got {c.shape})")
    if pb.raise_G and not pb.minimax:
        raise ValueError("'raise_G' needs a disturbance weight G (minimax DDP)")
    if not (pb.dt > 0 and pb.max_iterations >= 1 and pb.regularisation >= 0):
        raise ValueError("dt and max_iterations must be positive, regularisation >= 0")
    if not 0 < pb.tolerance < 1:
        raise ValueError(f"'tolerance' bounds the relative change of the cost between iterations, "
                         f"so it must lie in (0, 1) (got {pb.tolerance:g})")


__all__ = ["DDPProblem", "validate"]
