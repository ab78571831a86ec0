"""Table I of Morimoto, Zeglin & Atkeson (2003) as a packed float64 parameter vector.

Links, in chain order from the stance foot: 1 stance shank, 2 stance thigh, 3 torso,
4 swing thigh, 5 swing shank. ``COM + i`` is the distance of link i's centre of mass from
its proximal joint in that chain (ankle, knee, hip, hip, knee); the paper gives none, so the
default is the middle of each link. The impact map swaps the legs, so it is only a map of the
model onto itself when the legs are mirror images (m1 = m5, l1 = l5, I1 = I5,
c1 = l5 − c5 and the same for links 2 and 4), which the defaults are.
"""

import numpy as np

MASS, LENGTH, INERTIA, COM = 0, 5, 10, 15
GRAVITY = 20
FRICTION = 21          # μ_1..μ_4, viscous friction of joints 1..4 (paper eq. 12)
SIZE = 25

MASSES = (0.05, 0.43, 1.0, 0.43, 0.05)
LENGTHS = (0.2, 0.2, 0.01, 0.2, 0.2)
INERTIAS = (1.75e-4, 4.29e-4, 4.33e-4, 4.29e-4, 1.75e-4)


def params(masses=MASSES, lengths=LENGTHS, inertias=INERTIAS, coms=None, gravity=9.81,
           friction=(0.0, 0.0, 0.0, 0.0)) -> np.ndarray:
    """The packed parameter vector (25,); ``coms`` defaults to half of each length."""
    masses, lengths, inertias = (np.asarray(v, dtype=np.float64)
                                 for v in (masses, lengths, inertias))
    coms = 0.5 * lengths if coms is None else np.asarray(coms, dtype=np.float64)
    friction = np.asarray(friction, dtype=np.float64)
    for name, value, size in (("masses", masses, 5), ("lengths", lengths, 5),
                              ("inertias", inertias, 5), ("coms", coms, 5),
                              ("friction", friction, 4)):
        if value.shape != (size,):
            raise ValueError(f"'{name}' needs {size} values, got shape {value.shape}")
        if not np.all(np.isfinite(value)):
            raise ValueError(f"'{name}' must be finite")
    for name, value in (("masses", masses), ("lengths", lengths), ("inertias", inertias)):
        if np.any(value <= 0):
            raise ValueError(f"'{name}' must be positive")
    if np.any(coms < 0) or np.any(coms > lengths):
        raise ValueError("'coms' must lie on their links (0 <= com <= length)")
    if np.any(friction < 0):
        raise ValueError("'friction' must be >= 0")
    if not (np.isfinite(gravity) and gravity > 0):
        raise ValueError("'gravity' must be positive and finite")
    return np.concatenate([masses, lengths, inertias, coms, [gravity], friction])
