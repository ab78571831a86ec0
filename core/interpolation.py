"""N-dimensional multilinear interpolation on a ``Grid`` (Numba kernels).

A point is first *located*: turned into fractional grid coordinates ``pos``
(pos[i] = k means "at point k of axis i"), wrapping periodic axes. The value
is then the weighted sum over the 2^d corners of the containing cell.
"""

import numpy as np
from numba import njit


@njit(cache=True, inline="always", error_model="numpy")
def locate(x, lower, spacing, n, periodic, clamp, pos):
    """Write the fractional grid coordinates of ``x`` into ``pos``.

    Returns False when ``x`` lies outside a non-periodic axis and ``clamp`` is
    0 (with ``clamp`` 1 such coordinates are moved onto the boundary instead),
    and always when a coordinate is not finite.
    """
    inside = True
    for i in range(x.shape[0]):
        k = (x[i] - lower[i]) / spacing[i]
        if not np.isfinite(k):  # a simulation that diverged never lands on the grid
            inside = False
            k = 0.0
        elif periodic[i]:
            k = k - n[i] * np.floor(k / n[i])
            if k >= n[i]:  # rounding of a value just below a multiple of n
                k = 0.0
        elif k < 0.0 or k > n[i] - 1:
            if not clamp:
                inside = False
            k = min(max(k, 0.0), n[i] - 1.0)
        pos[i] = k
    return inside


@njit(cache=True, inline="always", error_model="numpy")
def interpolate(table, pos, n, periodic, strides, frac, offsets):
    """Multilinear interpolation of the flat C-ordered ``table`` at grid coordinates ``pos``.

    ``frac`` (float, d) and ``offsets`` (int, d) are scratch: the cell is found
    once per axis, then each of the 2^d corners only multiplies and adds.
    """
    d = pos.shape[0]
    index = 0
    for i in range(d):
        base = int(np.floor(pos[i]))
        if not periodic[i] and base >= n[i] - 1:
            base = n[i] - 2
        frac[i] = pos[i] - base
        index += base * strides[i]
        # the upper neighbour, wrapping from the last point to the first on a periodic axis
        offsets[i] = strides[i] if base + 1 < n[i] else -base * strides[i]
    value = 0.0
    for corner in range(1 << d):
        weight = 1.0
        k = index
        for i in range(d):
            if (corner >> i) & 1:
                weight *= frac[i]
                k += offsets[i]
            else:
                weight *= 1.0 - frac[i]
        if weight != 0.0:
            value += weight * table[k]
    return value


@njit(cache=True, inline="always", error_model="numpy")
def state_at(flat_index, lower, spacing, n, x):
    """Write the coordinates of grid point ``flat_index`` (C order) into ``x``."""
    rest = flat_index
    for i in range(n.shape[0] - 1, -1, -1):
        k = rest % n[i]
        rest //= n[i]
        x[i] = lower[i] + spacing[i] * k
