"""Strider's numerical core: grids, models, integrators and solvers on plain arrays.

Importing it points Numba's on-disk kernel cache at a folder named after a digest of all of
core's sources. Numba checks only the source file of the function it caches, not those of the
functions it inlined or called, so an edit to, say, the interpolation would otherwise leave
stale compiled sweeps in the cache. Set STRIDER_KERNEL_CACHE to move the folder.

It also makes the kernels' OpenMP threads sleep, not spin, while they wait for work, unless
OMP_WAIT_POLICY says otherwise. Spinning threads hold their cores between the DDP passes' many
short parallel loops, and where another process wants one of those cores, the loop waits for a
thread that is not running: a five-link design took 27 s instead of 1.3 s next to one busy
process on two cores.
"""

import hashlib
import os
from pathlib import Path

import numba


def _kernel_cache_dir() -> str:
    root = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    base = os.environ.get("STRIDER_KERNEL_CACHE") or os.path.join(
        os.path.expanduser("~"), ".cache", "strider", "numba")
    return os.path.join(base, digest.hexdigest()[:16])


numba.config.CACHE_DIR = _kernel_cache_dir()
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")   # read when OpenMP starts, after this
