"""Morimoto et al. Sec. III-C and IV-B (Table VI): minimax DDP on a learned error model.

1) design a controller by minimax DDP on the current model, 2) walk it on the plant (here
the model with the large unmodelled joint friction), 3) fit the error dynamics
x_{i+1} − F(x_i, u_i) with RFWR (``core.ddp.error_model``, N_b fields along the step),
4) redesign on F + ΔF̂, 5) repeat until the model stops changing. The data of every round
is kept: RFWR learns incrementally. The redesign tracks the walked step (x^d of eq. 9 is
the current trajectory, not the PD servo's step, which the friction has left behind).

The redesign takes ΔF̂ along the last walked step, as a drift per time index: the walks
of one periodic gait fix the error along the gait, not its slopes in x and u (on a
friction-only error the fields' fitted slopes were off by more than the true slopes'
size, 0.14 against 0.094, for any ridge), and wrong slopes would corrupt F_x and F_u.
"""

from __future__ import annotations

import numpy as np

from core.ddp import error_model, kernels
from core.ddp.derivatives import STEP_SIGNATURE, first_class
from core.models import five_link
from core.models.five_link.dynamics import step
from core.models.five_link.walker import policy_table


def error_samples(walk: dict, p: np.ndarray, dt: float, steps: int):
    """(i, x, u, x_{i+1} − F(x_i, u_i)) for each sample of ``walk`` that is followed by one
    of the same step (not a heel strike), i the index since the strike, i < ``steps``."""
    states, torques = walk["states"], walk["torques"]
    starts = np.concatenate([[0], walk["strike_samples"]])
    index = np.empty(len(states), dtype=np.int64)
    inside = np.ones(len(states), dtype=bool)
    for a, b in zip(starts, np.append(starts[1:], len(states))):
        index[a:b] = np.arange(b - a)
        inside[b - 1] = False          # its successor is the strike (or the walk's end)
    keep = np.flatnonzero(inside & (index < steps))
    predicted, zero_w = np.empty(states.shape[1]), np.zeros(5)
    error = np.empty((len(keep), states.shape[1]))
    for row, k in enumerate(keep):
        step(states[k], torques[k], zero_w, p, dt, predicted)
        error[row] = states[k + 1] - predicted
    return index[keep], states[keep], torques[keep], error


def last_step(walk: dict):
    """The states (L + 1, with the one after the closing strike) and torques (L) of the
    walk's last complete step."""
    a, b = walk["strike_samples"][-2], walk["strike_samples"][-1]
    return walk["states"][a:b + 1].copy(), walk["torques"][a:b].copy()


def tracking_controls(result, step_x, step_u, correction, p, dt) -> np.ndarray:
    """Controls that follow the walked step on the corrected model, u_i + K_i (x − x_i) with
    the last design's gains: the redesign starts from them. The open-loop walked torques
    would drift off the step (the model is unstable), and the design's own u_opt belongs
    to the uncorrected model's shorter step."""
    x, nxt, zero_w = step_x[0].copy(), np.empty(step_x.shape[1]), np.zeros(5)
    u, compiled_step = np.empty_like(step_u), first_class(step, STEP_SIGNATURE)
    for i in range(len(u)):
        u[i] = step_u[i] + result.gains[min(i, len(result.gains) - 1)] @ (x - step_x[i])
        kernels.advance(compiled_step, correction, i, x, u[i], zero_w, p, dt, nxt)
        x[:] = nxt
    return u


def _change(new: np.ndarray, old: np.ndarray | None) -> float:
    """Relative change of the learned drift over the steps both models cover."""
    if old is None:
        return float("inf")
    n = min(len(new), len(old))
    return float(np.linalg.norm(new[:n] - old[:n]) / max(np.linalg.norm(new[:n]), 1e-300))


def learn(design, p, dt, friction, walk_steps, rounds, basis, tolerance=0.05):
    """Iterate design → walk → fit → redesign. ``design(x_ref, u_init, correction)``
    returns a minimax ``DDPResult`` from x_ref[0] (called with ``None``s: the design on the
    nominal model). The redesign's nominal x^d is the last walked step, the current
    trajectory on which the error is learned, and its horizon that step's length. A
    redesign whose policy falls while the next round collects data is rejected and
    learning stops. Returns the accepted design, the correction it was designed on (None for
    the nominal model) and one record per round."""
    result = accepted = design(None, None, None)
    walks, correction, history, settled = [], None, [], False
    kept = None                           # the accepted design's correction
    for round_ in range(rounds + 1):      # the last walk only tests the last redesign
        walk = five_link.walk(p, steps=walk_steps, dt=dt, friction=friction, x0=result.x[0],
                              policy=policy_table(result.u, result.gains, result.x))
        record = {"steps_walked": int(walk["steps"])}
        history.append(record)
        if (walk["steps"] < walk_steps and result is not accepted) or walk["steps"] < 2:
            record["rejected"] = True
            break
        accepted, kept = result, correction
        if round_ == rounds or settled:
            break
        walks.append(walk)
        step_x, step_u = last_step(walk)
        steps = len(step_u)
        samples = [error_samples(w, p, dt, steps) for w in walks]
        model = error_model.fit(*(np.concatenate(parts) for parts in zip(*samples)),
                                steps=steps, basis=basis)
        new = model.drift_corrections(step_x[:steps], step_u)
        record.update(samples=int(sum(len(s[0]) for s in samples)), step_samples=steps,
                      model_change=_change(new[:, :, -1], None if correction is None
                                           else correction[:, :, -1]))
        settled = record["model_change"] < tolerance
        correction = new
        result = design(step_x, tracking_controls(result, step_x, step_u, correction, p, dt),
                        correction)
    return accepted, kept, history


__all__ = ["error_samples", "last_step", "learn", "tracking_controls"]
