"""Derivatives of a discrete model x' = F(x, u, w) by central finite differences (Numba).

``step(x, u, w, p, dt, out)`` is the model's transition (``STEP_SIGNATURE``). With
v = (x, u, w) stacked and d = n + m + k, ``jacobian`` writes F_v (n, d), for models without an
analytic one (``JACOBIAN_SIGNATURE``), and ``contracted_hessian`` the Hessian of the scalar
λ·F(v) (d, d): the only second-order term the DDP backward pass needs (V_x(i+1)·F_vv in
Appendix A, eq. 15), at d² + d + 1 model steps; for a model with an analytic Jacobian,
``jacobian_hessian`` takes it from 2d evaluations of that Jacobian instead.
"""

import numpy as np
from numba import njit, prange, types
from numba.core.dispatcher import Dispatcher
from numba.core.types import CompileResultWAP

from core.no_refcount import no_refcount

VECTOR = types.float64[::1]
STEP_SIGNATURE = types.void(VECTOR, VECTOR, VECTOR, VECTOR, types.float64, VECTOR)
StepType = types.FunctionType(STEP_SIGNATURE)
# a model's analytic F_v: jacobian(x, u, w, p, dt, out (n, n + m + k))
JACOBIAN_SIGNATURE = types.void(VECTOR, VECTOR, VECTOR, VECTOR, types.float64,
                                types.float64[:, ::1])
JacobianType = types.FunctionType(JACOBIAN_SIGNATURE)


def first_class(kernel, signature):
    """``kernel`` as the compiled first-class function of ``signature`` that the typed sweeps
    take. Numba converts a dispatcher passed in their place anew on every call, in Python
    (about 0.14 ms a call); its compiled entry is looked up once here. Anything else (a
    ``cfunc``, or an object of Numba's wrapper-address protocol) is passed as it is."""
    if isinstance(kernel, Dispatcher):
        return CompileResultWAP(kernel.get_compile_result(signature))
    return kernel


JACOBIAN_STEP = 1e-6
HESSIAN_STEP = 1e-4


@no_refcount
def _evaluate(step, v, n, m, p, dt, out):
    step(v[:n], v[n:n + m], v[n + m:], p, dt, out)


@no_refcount
def _delta(base, v, j):
    return base * max(1.0, abs(v[j]))


@no_refcount
def jacobian(step, v, n, m, p, dt, jac, probe, plus, minus):
    """F_v at v = (x, u, w) into ``jac`` (n, len(v)); ``probe`` (len(v),) and ``plus``,
    ``minus`` (n,) scratch."""
    for j in range(v.shape[0]):
        probe[j] = v[j]
    for j in range(v.shape[0]):
        h = _delta(JACOBIAN_STEP, v, j)
        probe[j] = v[j] + h
        _evaluate(step, probe, n, m, p, dt, plus)
        probe[j] = v[j] - h
        _evaluate(step, probe, n, m, p, dt, minus)
        probe[j] = v[j]
        for i in range(n):
            jac[i, j] = (plus[i] - minus[i]) / (2.0 * h)


@no_refcount
def _contracted(step, probe, n, m, p, dt, lam, out):
    _evaluate(step, probe, n, m, p, dt, out)
    total = 0.0
    for i in range(n):
        total += lam[i] * out[i]
    return total


@njit(parallel=True, cache=True, error_model="numpy")
def contracted_hessian(step, v, n, m, p, dt, lam, hess, out):
    """∂²(λ·F)/∂v² at v into ``hess`` (len(v), len(v)), symmetric; ``out`` (n,) scratch.

    With f = λ·F and h_a the step along v_a, the diagonal is (f(+a) − 2f + f(−a)) / h_a². An
    off-diagonal entry is the mean of the forward and the backward difference,
    (f(+a+b) − f(+a) − f(+b) + f) / (h_a h_b) and the same with −a, −b: their O(h) errors
    cancel, leaving O(h²) as the four corners f(±a±b) would, at two model steps per entry
    instead of four, since the axis values f(±a) are the diagonal's. The 2d axis values run in
    parallel, then the d(d − 1)/2 pairs, each on its own probe."""
    d = v.shape[0]
    centre = _contracted(step, v.copy(), n, m, p, dt, lam, out)
    axis = np.empty((d, 2))                 # f(v + h_a e_a), f(v − h_a e_a)
    for e in prange(2 * d):
        a, sign = e // 2, 1.0 if e % 2 == 0 else -1.0
        probe, values = v.copy(), np.empty(n)
        probe[a] = v[a] + sign * _delta(HESSIAN_STEP, v, a)
        axis[a, e % 2] = _contracted(step, probe, n, m, p, dt, lam, values)
    for a in range(d):
        ha = _delta(HESSIAN_STEP, v, a)
        hess[a, a] = (axis[a, 0] - 2.0 * centre + axis[a, 1]) / (ha * ha)
    for entry in prange(d * (d - 1) // 2):
        a = 1                               # the strict lower triangle, row by row
        while (a + 1) * a // 2 <= entry:
            a += 1
        b = entry - a * (a - 1) // 2
        probe, values = v.copy(), np.empty(n)
        ha, hb = _delta(HESSIAN_STEP, v, a), _delta(HESSIAN_STEP, v, b)
        probe[a], probe[b] = v[a] + ha, v[b] + hb
        up = _contracted(step, probe, n, m, p, dt, lam, values)
        probe[a], probe[b] = v[a] - ha, v[b] - hb
        down = _contracted(step, probe, n, m, p, dt, lam, values)
        forward = up - axis[a, 0] - axis[b, 0] + centre
        backward = down - axis[a, 1] - axis[b, 1] + centre
        hess[a, b] = hess[b, a] = (forward + backward) / (2.0 * ha * hb)


@njit(parallel=True, cache=True, error_model="numpy")
def jacobian_hessian(analytic_jacobian, v, n, m, p, dt, lam, hess):
    """∂²(λ·F)/∂v² at v into ``hess`` (len(v), len(v)) for a model with an analytic F_v:
    column a is the central difference of the gradient λᵀF_v along v_a, 2 len(v) Jacobians
    in parallel over a, and the two triangles are then averaged. Its error is the first
    differences' (O(h²) with rounding ε/h), not the second differences' ε/h²."""
    d = v.shape[0]
    for a in prange(d):
        probe, jac = v.copy(), np.empty((n, d))
        h = _delta(JACOBIAN_STEP, v, a)
        for sign in (1.0, -1.0):
            probe[a] = v[a] + sign * h
            analytic_jacobian(probe[:n], probe[n:n + m], probe[n + m:], p, dt, jac)
            for b in range(d):
                g = 0.0
                for i in range(n):
                    g += lam[i] * jac[i, b]
                hess[b, a] = g if sign > 0 else (hess[b, a] - g) / (2.0 * h)
    for a in range(d):
        for b in range(a):
            hess[a, b] = hess[b, a] = 0.5 * (hess[a, b] + hess[b, a])


__all__ = ["JACOBIAN_SIGNATURE", "JacobianType", "STEP_SIGNATURE", "StepType",
           "contracted_hessian", "first_class", "jacobian", "jacobian_hessian"]
