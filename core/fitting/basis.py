"""The basis functions of thesis Table 4.1, over named state variables.

``COM_BASIS`` uses the centre of mass only (z, ẋ, ż); ``LEG_BASIS`` adds one
stance foot (its horizontal position x_foot relative to the mass, the leg
length l and its rate l̇). Each entry maps a name to a function of a dict of
arrays; ``evaluate`` builds the columns a fit takes.
"""

from __future__ import annotations

import numpy as np

COM_BASIS = {
    "z": lambda s: s["z"],
    "xd": lambda s: s["xd"],
    "zd": lambda s: s["zd"],
    "z^2": lambda s: s["z"] ** 2,
    "xd^2": lambda s: s["xd"] ** 2,
    "zd^2": lambda s: s["zd"] ** 2,
    "z*xd": lambda s: s["z"] * s["xd"],
    "z*zd": lambda s: s["z"] * s["zd"],
    "xd*zd": lambda s: s["xd"] * s["zd"],
    "speed": lambda s: np.hypot(s["xd"], s["zd"]),
    "velocity_angle": lambda s: np.arctan2(s["zd"], s["xd"]),
    "landing_angle": lambda s: np.arcsin(np.clip(s["z"] / s["l0"], -1.0, 1.0)),
}

LEG_BASIS = {
    "l": lambda s: s["l"],
    "ld": lambda s: s["ld"],
    "xd*l": lambda s: s["xd"] * s["l"],
    "zd*l": lambda s: s["zd"] * s["l"],
    "z*x_foot": lambda s: s["z"] * s["x_foot"],
    "xd*x_foot": lambda s: s["xd"] * s["x_foot"],
    "zd*x_foot": lambda s: s["zd"] * s["x_foot"],
    "leg_angle": lambda s: np.arctan2(s["z"], s["x_foot"]),
    "l*acos(1-z/l)": lambda s: s["l"] * np.arccos(np.clip(1.0 - s["z"] / s["l"], -1.0, 1.0)),
    "l^2": lambda s: s["l"] ** 2,
}


def evaluate(names: list[str], state: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Columns of the named basis functions on ``state`` (arrays of equal length)."""
    table = {**COM_BASIS, **LEG_BASIS}
    unknown = [n for n in names if n not in table]
    if unknown:
        raise ValueError(f"unknown basis function(s) {unknown}; known: {sorted(table)}")
    return {n: np.asarray(table[n](state), dtype=np.float64) for n in names}
