"""A plain NumPy/SciPy version of one node's improvement backup: the tests' oracle for
``core.biped.kernels.improve`` and the benchmark's baseline.

It shares no simulation or interpolation code with the kernels: its own RK4, bisection
event location and ``scipy.interpolate.RegularGridInterpolator`` lookups. Only the random
draws come from the same hash, so both evaluate the same candidates.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import RegularGridInterpolator

from core.biped import kernels
from core.biped.problem import BipedProblem
from core.models.smm import costs
from core.models.smm.dynamics import DAMPING, EVENT_TOLERANCE_S, GRAVITY, LEG, MASS
from core.models.smm.encoding import decode, encode


def _accel(s, feet, k, p):
    a = np.array([0.0, -p[GRAVITY]])
    for foot, stiff in zip(feet, k):
        dx = s[0] - foot
        length = np.hypot(dx, s[1])
        rate = (dx * s[2] + s[1] * s[3]) / length
        force = stiff * (p[LEG] - length) + p[DAMPING] * (p[LEG] - length) * rate
        a += force / (p[MASS] * length) * np.array([dx, s[1]])
    return np.concatenate([s[2:], a])


def _rk4(s, feet, k, p, h):
    k1 = _accel(s, feet, k, p)
    k2 = _accel(s + 0.5 * h * k1, feet, k, p)
    k3 = _accel(s + 0.5 * h * k2, feet, k, p)
    k4 = _accel(s + h * k3, feet, k, p)
    return s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def _takeoff(s, foot, p):
    return (s[0] - foot) ** 2 + s[1] ** 2 - p[LEG] ** 2


def simulate(s, feet, k, p, dt, substeps, w):
    """(state, feet, stiffnesses, discounted cost) after ``dt``; state None when fallen."""
    feet, k = list(feet), list(k)
    t, cost, h_nominal = 0.0, 0.0, dt / substeps
    while t < dt * (1 - 1e-12):
        h = min(h_nominal, dt - t)
        nxt = _rk4(s, feet, k, p, h)
        fired = [i for i, f in enumerate(feet) if _takeoff(nxt, f, p) >= 0]
        first = None
        if fired:
            times = {}
            for i in fired:
                lo, hi = 0.0, h
                while hi - lo > EVENT_TOLERANCE_S:
                    mid = 0.5 * (lo + hi)
                    lo, hi = (lo, mid) if _takeoff(_rk4(s, feet, k, p, mid), feet[i], p) >= 0 else (mid, hi)
                times[i] = hi
            first = min(times, key=times.get)
            h = times[first]
            nxt = _rk4(s, feet, k, p, h)
        if int(w[costs.KIND]) != costs.TIME:
            rate = _rate(s, feet, k, p, w)
            cost += np.exp(-w[costs.MU_T] * t) * rate * h
        if first is not None:
            del feet[first], k[first]
        s, t = nxt, t + h
        if s[1] <= 0:
            return None, feet, k, cost
    if int(w[costs.KIND]) == costs.TIME:
        cost = 1 - np.exp(-w[costs.MU_T] * t)
    return s, feet, k, cost


def _rate(s, feet, k, p, w):
    push = 0.0
    for foot, stiff in zip(feet, k):
        dx = s[0] - foot
        length = np.hypot(dx, s[1])
        rate = (dx * s[2] + s[1] * s[3]) / length
        force = stiff * (p[LEG] - length) + p[DAMPING] * (p[LEG] - length) * rate
        push += force if int(w[costs.KIND]) == costs.FORCE else max(force * rate, 0.0)
    scale = w[costs.MU_F] if int(w[costs.KIND]) == costs.FORCE else w[costs.MU_POWER]
    return (scale * push) ** 2 + (w[costs.MU_XDOT] * (w[costs.XDOT_DESIRED] - s[2])) ** 2


class Reference:
    """Backups of single nodes of ``problem`` against the flat value table ``value``."""

    def __init__(self, problem: BipedProblem, value: np.ndarray, policy: np.ndarray):
        self.problem, self.value, self.policy = problem, value, policy
        self.target = problem.target_mask()
        o = problem.offsets
        self.lookups = [RegularGridInterpolator([g.axis(i) for i in range(g.ndim)],
                                                value[o[q]:o[q + 1]].reshape(g.shape).astype(np.float64))
                        for q, g in enumerate(problem.grids)]

    def _node(self, g):
        q = int(np.searchsorted(self.problem.offsets, g, side="right") - 1)
        grid = self.problem.grids[q]
        index = np.unravel_index(g - self.problem.offsets[q], grid.shape)
        return q, index, np.array([grid.axis(i)[k] for i, k in enumerate(index)])

    def _candidate(self, g, q_node, index, s, feet, cost, decay):
        """Backed-up value of arriving at (s, feet) after paying ``cost``; None off the grid."""
        if s is None:
            return None
        q = len(feet)
        e, f = np.empty(q + 3), np.full(2, np.nan)
        f[:q] = feet
        encode(q, s, f, e)
        grid = self.problem.grids[q]
        if np.any(e < np.array(grid.lower) - 1e-12) or np.any(e > np.array(grid.upper) + 1e-12):
            return None
        e = np.clip(e, grid.lower, grid.upper)
        interp = float(self.lookups[q](e)[0])
        w = 0.0
        if q == q_node:
            gaps = np.abs((e - np.array(grid.lower)) / grid.spacing - np.array(index))
            w = float(np.prod(1 - gaps)) if np.all(gaps < 1) else 0.0
        return (cost + decay * (interp - w * self.value[g])) / (1 - decay * w)

    def improve(self, g: int, iteration: int) -> float:
        """The value node ``g`` gets from one improvement sweep (``samples`` draws)."""
        pr = self.problem
        if self.target[g]:
            return 0.0
        q, index, e = self._node(g)
        s, feet = np.empty(4), np.empty(2)
        decode(q, e, pr.params, s, feet)
        best, scale, p, w = float(self.value[g]), pr.stiffness_scale(), pr.params, pr.cost
        policy = self.policy[g].astype(np.float64)
        for k in range(1 if q == 0 else pr.samples):
            draws = [kernels.biased_draw(kernels.uniform(pr.seed, iteration, g, 2 * k + j),
                                          *pr.stiffness) for j in range(2)]
            end, fe, _, cost = simulate(s, feet[:q], [d * scale for d in draws[:q]], p, pr.dt,
                                        pr.substeps, w)
            cand = self._candidate(g, q, index, end, fe, cost, np.exp(-w[costs.MU_T] * pr.dt))
            if cand is not None and cand < best:
                best, policy = cand, np.array(draws)
        if q < 2:
            t = kernels.uniform(pr.seed, iteration, g, 1 << 20) * pr.dt
            steps = max(1, int(np.ceil(pr.substeps * t / pr.dt)))
            end, fe, _, cost = simulate(s, feet[:q], [x * scale for x in policy[:q]], p, t, steps, w)
            if end is not None and len(fe) < 2 and end[1] < p[LEG]:
                fe = fe + [end[0] + np.sqrt(p[LEG] ** 2 - end[1] ** 2)]
                cand = self._candidate(g, q, index, end, fe, cost, np.exp(-w[costs.MU_T] * t))
                if cand is not None and cand < best - pr.switch_threshold:
                    best = cand
        return best
