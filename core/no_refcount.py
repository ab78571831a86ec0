"""The decorator of the per-sample kernels: compiled without Numba's reference counts.

Numba counts a reference for each array argument of every call that LLVM does not inline, an
atomic increment and decrement apiece: with them, a sample of a RABBIT walk spent about a fifth
of its time on these counts, and a step of the five-link biped's dynamics, with its fifty small
scratch arrays, made DDP solves take 1.6–1.8 times as long. The kernels ``no_refcount``
decorates (RABBIT's ``terms`` and ``_accelerations``, the Cholesky solves, the HZD
controller's, the walk's per-sample ones and the zero-dynamics integrand; the five-link
biped's dynamics below its ``step`` and the kinematics of its walk; the swing leg's dynamics;
the shared Gaussian elimination; the DDP passes' per-step work and finite-difference probes)
read and write arrays their callers own and keep none, so they need no counts, and Numba's
``_nrt=False`` (an underscored option of the pinned Numba) compiles them without its runtime.
Such a kernel cannot allocate, nor can the kernels it calls (Numba compiles them with
its flags): an array made inside one, or a slice assignment that might copy, fails to compile
("NRT required but not enabled", or "Only accept returning of array passed into the function
as argument").
"""

from numba import njit

no_refcount = njit(cache=True, error_model="numpy", _nrt=False)
