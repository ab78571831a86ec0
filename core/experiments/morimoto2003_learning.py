"""Morimoto et al. Sec. III-C and IV-B (Table VI): minimax DDP on a learned error model.

1) design a controller by minimax DDP on the current model, 2) walk it on the plant (here
the model with the large unmodelled joint friction), 3) fit the error dynamics
x_{i+1} − F(x_i, u_i) with RFWR (``core.ddp.error_model``, N_b fields along the step),
4) redesign on F + ΔF̂, starting from the last design, 5) repeat until the model stops
changing. The data of every round is kept: RFWR learns incrementally.
"""

from __future__ import annotations

import numpy as np

from core.ddp import error_model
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
        new = model.affine_corrections(steps)
        change = (np.inf if correction is None else
                  float(np.linalg.norm(new - correction) / max(np.linalg.norm(new), 1e-300)))
        history.append({"steps_walked": int(walk["steps"]), "samples": int(len(data[-1][0])),
                        "model_change": change})
        correction = new
        result = design(result.u, result.x[0], correction)
        if change < tolerance:
            break
    return result, correction, history


__all__ = ["error_samples", "learn"]
