"""Morimoto et al. Sec. III-C and IV-B (Table VI): minimax DDP on a learned error model.

1) design a controller by minimax DDP on the current model, 2) walk it on the plant (here
the model with the large unmodelled joint friction), 3) fit the error dynamics
x_{i+1} − F(x_i, u_i) with RFWR (``core.ddp.error_model``, N_b fields along the step),
4) redesign on F + ΔF̂, starting from the last design, 5) repeat until the model stops
changing. The data of every round is kept: RFWR learns incrementally.

The redesign takes ΔF̂ along the mean walked step, as a drift per time index: the walks
of one periodic gait fix the error along the gait, not its slopes in x and u (on a
friction-only error the fields' fitted slopes were off by more than the true slopes'
size, 0.14 against 0.094, for any ridge), and wrong slopes would corrupt F_x and F_u.
"""

from __future__ import annotations

import numpy as np

from core.ddp import error_model, kernels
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


def closed_loop_controls(result, correction, p, dt) -> np.ndarray:
    """The controls the last design's local policy gives on the corrected model: the
    redesign starts from them, where the open-loop u_opt would leave the step far from
    periodic on the new model."""
    x, nxt, zero_w = result.x[0].copy(), np.empty(result.x.shape[1]), np.zeros(5)
    u = np.empty_like(result.u)
    for i in range(len(u)):
        u[i] = result.u[i] + result.gains[i] @ (x - result.x[i])
        kernels.advance(step, correction, i, x, u[i], zero_w, p, dt, nxt)
        x[:] = nxt
    return u


def _mean_step(data, steps, result):
    """The mean observed (x_i, u_i) at each time index; the design's where none was seen."""
    i, x, u, _ = (np.concatenate(parts) for parts in zip(*data))
    count = np.bincount(i, minlength=steps)[:steps, None]
    mean_x = np.where(count > 0, _sums(i, x, steps) / np.maximum(count, 1), result.x[:steps])
    mean_u = np.where(count > 0, _sums(i, u, steps) / np.maximum(count, 1), result.u)
    return mean_x, mean_u


def _sums(i, values, steps):
    out = np.zeros((steps, values.shape[1]))
    np.add.at(out, i, values)
    return out


def learn(design, p, dt, friction, walk_steps, rounds, basis, tolerance=0.05):
    """Iterate design → walk → fit → redesign; ``design(u_init, x0, correction)`` returns a
    minimax ``DDPResult``. Returns the final design, its correction and one record per round
    (the steps walked, the samples, and the relative change of the correction)."""
    result = design(None, None, None)
    steps = len(result.u)
    data, correction, history = [], None, []
    for _ in range(rounds):
        walk = five_link.walk(p, steps=walk_steps, dt=dt, friction=friction, x0=result.x[0],
                              policy=policy_table(result.u, result.gains, result.x))
        data.append(error_samples(walk, p, dt, steps))
        model = error_model.fit(*(np.concatenate(parts) for parts in zip(*data)), steps=steps,
                                basis=basis)
        mean_x, mean_u = _mean_step(data, steps, result)
        new = model.drift_corrections(mean_x, mean_u)
        change = (np.inf if correction is None else
                  float(np.linalg.norm(new - correction) / max(np.linalg.norm(new), 1e-300)))
        history.append({"steps_walked": int(walk["steps"]), "samples": int(len(data[-1][0])),
                        "model_change": change})
        correction = new
        result = design(closed_loop_controls(result, correction, p, dt), result.x[0], correction)
        if change < tolerance:
            break
    return result, correction, history


__all__ = ["closed_loop_controls", "error_samples", "learn"]
