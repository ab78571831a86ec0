"""The RFWR error model of Morimoto et al. eq. (19)–(21) and the Sec. III-C learning data."""

import numpy as np
import pytest

from core.ddp import error_model
from core.experiments.morimoto2003_learning import error_samples
from core.models import five_link


def _affine_samples(rng, count, steps=100):
    i = rng.integers(0, steps, size=count)
    x, u = rng.normal(size=(count, 3)), rng.normal(size=(count, 2))
    return i, x, u


def test_fields_recover_an_error_affine_in_state_control_and_time():
    """Each field's local model (x, u, 1, i − c_k) can hold this error exactly, so the blend
    of eq. (19) must reproduce it anywhere, and the per-step affine maps must agree."""
    rng = np.random.default_rng(0)
    E, F, g, h = (rng.normal(size=s) for s in ((3, 3), (3, 2), 3, 3))

    def truth(i, x, u):
        return x @ E.T + u @ F.T + g + np.outer(i, h)

    i, x, u = _affine_samples(rng, 4000)
    model = error_model.fit(i, x, u, truth(i, x, u), steps=100, basis=10, ridge=1e-10)
    ti, tx, tu = _affine_samples(rng, 200)
    assert np.allclose(model.predict(ti, tx, tu), truth(ti, tx, tu), atol=1e-6)
    maps = model.affine_corrections(100)
    via_maps = np.einsum("sna,sa->sn", maps[ti], np.hstack([tx, tu, np.ones((200, 1))]))
    assert np.allclose(via_maps, model.predict(ti, tx, tu), atol=1e-10)
    path_x, path_u = rng.normal(size=(100, 3)), rng.normal(size=(100, 2))
    drift = model.drift_corrections(path_x, path_u)
    assert np.all(drift[:, :, :-1] == 0)
    assert np.allclose(drift[:, :, -1], truth(np.arange(100), path_x, path_u), atol=1e-6)


def test_a_field_far_from_the_data_stays_bounded_by_the_ridge():
    rng = np.random.default_rng(1)
    i, x, u = _affine_samples(rng, 500, steps=10)         # samples only in the first tenth
    model = error_model.fit(i, x, u, rng.normal(size=(500, 3)), steps=100, basis=10)
    assert np.all(np.isfinite(model.beta))
    assert np.abs(model.beta[-1]).max() < 1e-3


def test_bad_samples_are_refused():
    with pytest.raises(ValueError, match="same"):
        error_model.fit(np.arange(3), np.zeros((3, 2)), np.zeros((2, 1)), np.zeros((3, 2)), 10)
    with pytest.raises(ValueError, match="positive"):
        error_model.fit(np.arange(3), np.zeros((3, 2)), np.zeros((3, 1)), np.zeros((3, 2)), 10,
                        basis=0)


def test_the_error_of_unmodelled_friction_is_learned_from_a_walk():
    """Walk the PD servo with joint friction the model lacks; the fitted fields must explain
    the one-step errors of steps they did not see (R² > 0.9 on every velocity)."""
    p, dt = five_link.params(), 0.002
    friction = (0.15, 0.03, 0.03, 0.15)
    walks = [five_link.walk(p, steps=s, dt=dt, friction=friction) for s in (12, 16)]
    steps = int(np.diff(walks[0]["strike_samples"])[-1])
    train = error_samples(walks[0], p, dt, steps)
    model = error_model.fit(*train, steps=steps, basis=20)
    # the longer walk repeats the shorter one, then walks four more steps
    test = [a[len(train[0]):] for a in error_samples(walks[1], p, dt, steps)]
    predicted = model.predict(test[0], test[1], test[2])
    residual = ((predicted - test[3])[:, 5:] ** 2).sum(axis=0)
    total = ((test[3][:, 5:] - test[3][:, 5:].mean(axis=0)) ** 2).sum(axis=0)
    assert len(test[0]) > 3 * steps and np.all(1 - residual / total > 0.9)
