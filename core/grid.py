"""Regular state grids of up to six dimensions.

A non-periodic axis with ``n`` divisions holds ``n`` points from ``lower`` to
``upper`` inclusive. A periodic axis (an angle) identifies ``upper`` with
``lower``: it holds ``n`` points ``lower + i * (upper - lower) / n`` and wraps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

MAX_DIMENSIONS = 6
# A box edge within this fraction of a spacing of a grid point holds that point: an edge meant to
# sit on one (0.05 on a 0.05 grid from −2) misses it by a rounding of the point's coordinate.
EDGE = 1e-9


@dataclass(frozen=True)
class Grid:
    """A box of evenly spaced points.

    Attributes:
        lower: (d,) lowest coordinate of each axis.
        upper: (d,) highest coordinate (non-periodic) or period end (periodic).
        divisions: (d,) number of points on each axis.
        periodic: (d,) whether the axis wraps around.
    """

    lower: tuple[float, ...]
    upper: tuple[float, ...]
    divisions: tuple[int, ...]
    periodic: tuple[bool, ...]

    def __post_init__(self) -> None:
        d = len(self.lower)
        if not 1 <= d <= MAX_DIMENSIONS:
            raise ValueError(f"a grid has 1 to {MAX_DIMENSIONS} dimensions, got {d}")
        if not (len(self.upper) == len(self.divisions) == len(self.periodic) == d):
            raise ValueError("lower, upper, divisions and periodic must have the same length")
        for i in range(d):
            lo, hi, n = self.lower[i], self.upper[i], self.divisions[i]
            if not (np.isfinite(lo) and np.isfinite(hi) and np.isfinite(hi - lo)):
                raise ValueError(f"axis {i}: bounds and their span must be finite")
            if not lo < hi:
                raise ValueError(f"axis {i}: lower ({lo}) must be below upper ({hi})")
            if int(n) != n or n < 2:
                raise ValueError(f"axis {i}: divisions must be an integer >= 2, got {n}")

    @classmethod
    def create(cls, lower, upper, divisions, periodic=None) -> "Grid":
        d = len(lower)
        periodic = tuple(bool(p) for p in periodic) if periodic is not None else (False,) * d
        return cls(tuple(float(x) for x in lower), tuple(float(x) for x in upper),
                   tuple(int(n) for n in divisions), periodic)

    @property
    def ndim(self) -> int:
        return len(self.lower)

    @property
    def shape(self) -> tuple[int, ...]:
        return self.divisions

    @property
    def size(self) -> int:
        return math.prod(int(n) for n in self.divisions)   # a Python int: it cannot overflow

    @property
    def spacing(self) -> np.ndarray:
        """(d,) distance between neighbouring points."""
        lo, hi = np.asarray(self.lower), np.asarray(self.upper)
        n = np.asarray(self.divisions, dtype=np.float64)
        cells = np.where(self.periodic, n, n - 1.0)
        return (hi - lo) / cells

    def axis(self, i: int) -> np.ndarray:
        """Coordinates of the points on axis ``i``."""
        return self.lower[i] + self.spacing[i] * np.arange(self.divisions[i])

    def within(self, i: int, lo: float, hi: float) -> np.ndarray:
        """(divisions[i],) bool: the points of axis ``i`` in [lo, hi] (to ``EDGE``); on a
        periodic axis, in [lo, hi] shifted by any number of periods."""
        tol = EDGE * self.spacing[i]
        ax = self.axis(i)
        if not self.periodic[i]:
            return (ax >= lo - tol) & (ax <= hi + tol)
        period = self.upper[i] - self.lower[i]
        ahead = np.mod(ax - lo, period)        # how far past lo, once round the circle
        return (ahead <= hi - lo + tol) | (ahead >= period - tol)

    def has_point_in(self, i: int, lo: float, hi: float) -> bool:
        """Whether a point of axis ``i`` lies in [lo, hi] (to ``EDGE``; shifted by any number
        of periods on a periodic axis), without building the axis (a huge grid's axis may not
        fit in memory)."""
        start, spacing, n = self.lower[i], self.spacing[i], self.divisions[i]
        tol = EDGE * spacing
        if self.periodic[i]:                   # the box moved by whole periods to start there
            shift = math.floor((lo - start) / (n * spacing)) * n * spacing
            lo, hi = lo - shift, hi - shift
        first = math.ceil((lo - start) / spacing) if lo > start else 0
        # on a periodic axis, k = n is point 0 one period on
        last = n if self.periodic[i] else n - 1
        return any(0 <= k <= last and lo - tol <= start + spacing * k <= hi + tol
                   for k in (first - 1, first, first + 1))

    def points(self) -> np.ndarray:
        """(size, d) coordinates of every point, in C (row-major) order."""
        mesh = np.meshgrid(*[self.axis(i) for i in range(self.ndim)], indexing="ij")
        return np.stack([m.ravel() for m in mesh], axis=1)

    def strides(self) -> np.ndarray:
        """(d,) flat-index stride of each axis for a C-ordered table."""
        s = np.ones(self.ndim, dtype=np.int64)
        for i in range(self.ndim - 2, -1, -1):
            s[i] = s[i + 1] * self.divisions[i + 1]
        return s

    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The flat arrays the Numba kernels take: lower, spacing, divisions, periodic, strides."""
        return (np.asarray(self.lower, dtype=np.float64), self.spacing.astype(np.float64),
                np.asarray(self.divisions, dtype=np.int64),
                np.asarray(self.periodic, dtype=np.int64), self.strides())

    def nearest_index(self, i: int, x: float) -> int:
        """Index of the point on axis ``i`` nearest to coordinate ``x`` (wrapping if periodic)."""
        if self.periodic[i]:          # wrap first: a far-away x would overflow the index
            period = self.spacing[i] * self.divisions[i]
            return int(np.round(math.fmod(x - self.lower[i], period) / self.spacing[i])) % self.divisions[i]
        x = min(max(x, self.lower[i]), self.upper[i])
        return int(np.clip(np.round((x - self.lower[i]) / self.spacing[i]), 0, self.divisions[i] - 1))

    def describe(self, names=None, units=None) -> list[dict]:
        """Axis metadata stored beside every artifact laid out on this grid."""
        names = names or [f"x{i}" for i in range(self.ndim)]
        units = units or [""] * self.ndim
        return [{"name": names[i], "unit": units[i], "lower": self.lower[i], "upper": self.upper[i],
                 "divisions": self.divisions[i], "periodic": self.periodic[i]} for i in range(self.ndim)]
