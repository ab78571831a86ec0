"""Zarr v3 arrays on the artifact folder: write chunked and compressed, read whole or as a 2-D slice.

Every array carries ``axes`` (one dict per grid axis: name, unit, lower, upper, divisions,
periodic) and provenance in its attributes. Arrays may have trailing non-grid axes (a policy
has one per action component); those are not described in ``axes``.
"""

from __future__ import annotations

import itertools
import math
import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import zarr
from zarr.codecs import BloscCodec, BloscShuffle

from core.grid import Grid
from core.models.base import short

CHUNK_BYTES = 1 << 20
# Every chunk is written, even one of fill values (zarr skips those by default), so a missing
# chunk file is damage, not zeros. The attribute marks arrays written so.
ALL_CHUNKS = "all_chunks_written"
COMPRESSOR = BloscCodec(cname="zstd", clevel=3, shuffle=BloscShuffle.shuffle)


def chunk_shape(shape: tuple[int, ...], itemsize: int, grid_ndim: int | None = None,
                target_bytes: int = CHUNK_BYTES) -> tuple[int, ...]:
    """Roughly cubic chunks of about ``target_bytes``, so a 2-D slice along any axis pair
    touches few chunks. Trailing non-grid axes (beyond ``grid_ndim``) are kept whole."""
    grid_ndim = len(shape) if grid_ndim is None else grid_ndim
    trailing = int(np.prod(shape[grid_ndim:], dtype=np.int64)) or 1
    budget = max(1, target_bytes // (itemsize * trailing))
    chunks = [1] * grid_ndim
    free = list(range(grid_ndim))
    # Give every still-unbounded axis an equal share of the remaining budget; an axis shorter
    # than its share takes its full length and hands the rest to the others.
    while free:
        side = max(1, int(math.floor(budget ** (1.0 / len(free)))))
        short = [i for i in free if shape[i] <= side]
        if not short:
            for i in free:
                chunks[i] = side
            break
        for i in short:
            chunks[i] = max(1, shape[i])       # an empty axis still has chunks of one
            budget = max(1, budget // max(1, shape[i]))
            free.remove(i)
    return tuple(chunks) + tuple(max(1, n) for n in shape[grid_ndim:])


def grid_axes(axes: list[dict]) -> list[dict]:
    """The axes that lie on the state grid (a policy's trailing action axis has no bounds)."""
    return [a for a in axes if "lower" in a and "upper" in a]


def tree_bytes(root: Path, relpath: str) -> int:
    """The size of the files under ``root/relpath`` (0 if it is not there); what a delete
    running beside it removes meanwhile is not counted."""
    total = 0
    for folder, _, files in os.walk(root / relpath):    # os.walk skips folders that vanish
        for name in files:
            try:
                total += os.stat(os.path.join(folder, name)).st_size
            except FileNotFoundError:
                pass
    return total


def remove_tree(root: Path, relpath: str) -> None:
    """Delete ``root/relpath`` and everything under it, if it is there."""
    shutil.rmtree(root / relpath, ignore_errors=True)


def write_array(root: Path, relpath: str, array: np.ndarray, axes: list[dict],
                attrs: dict[str, Any] | None = None, chunk_bytes: int = CHUNK_BYTES) -> dict[str, Any]:
    """Write ``array`` to ``root/relpath`` as a Zarr array; return its catalogue entry."""
    array = np.ascontiguousarray(array)
    store_path = root / relpath
    store_path.parent.mkdir(parents=True, exist_ok=True)
    z = zarr.create_array(store=str(store_path), shape=array.shape, dtype=array.dtype,
                          chunks=chunk_shape(array.shape, array.dtype.itemsize,
                                             len(grid_axes(axes)), chunk_bytes),
                          compressors=[COMPRESSOR], overwrite=True,
                          config={"write_empty_chunks": True})
    z[...] = array
    z.attrs.update({"axes": axes, **(attrs or {}), ALL_CHUNKS: True})
    return {"path": relpath, "shape": list(array.shape), "dtype": str(array.dtype),
            "axes": axes, "nbytes": int(array.nbytes), "attrs": attrs or {}}


class ArtifactMissing(FileNotFoundError):
    """The catalogue lists an array whose files are gone from the artifact folder."""


def open_array(root: Path, relpath: str) -> zarr.Array:
    try:
        return zarr.open_array(store=str(root / relpath), mode="r")
    except FileNotFoundError:
        raise ArtifactMissing(f"the data of {relpath} is missing from the artifact folder") from None
    except Exception as exc:  # noqa: BLE001 — unreadable metadata: a client's error it is not
        raise damaged(relpath, exc) from None


def damaged(relpath: str, exc: Exception) -> ArtifactMissing:
    return ArtifactMissing(f"the data of {relpath} in the artifact folder is damaged "
                           f"({type(exc).__name__}: {short(str(exc), 120)})")


def read_chunks(z: zarr.Array, relpath: str, index) -> np.ndarray:
    """``z[index]``, with a chunk that cannot be decoded reported as damage."""
    try:
        return np.asarray(z[index])
    except Exception as exc:  # noqa: BLE001 — zarr and Blosc raise RuntimeError, ValueError…
        raise damaged(relpath, exc) from None


def require_chunks(z: zarr.Array, root: Path, relpath: str,
                   index: tuple[int | slice, ...] | None = None) -> None:
    """Raise ArtifactMissing when a chunk file that a read of ``index`` (None: the whole
    array; ints and full slices) needs is gone, instead of reading it as fill values."""
    if not z.attrs.get(ALL_CHUNKS):
        return                        # written before every chunk was kept: cannot tell
    if 0 in z.shape:
        return                        # an empty array has no chunks (older ones: chunks of 0)
    per_axis = [range(-(-n // c)) if index is None or isinstance(index[k], slice)
                else [index[k] // c] for k, (n, c) in enumerate(zip(z.shape, z.chunks))]
    folder = root / relpath / "c"
    missing = [key for key in itertools.product(*per_axis)
               if not folder.joinpath(*map(str, key)).is_file()]
    if missing:
        total = int(np.prod([len(r) for r in per_axis]))
        raise ArtifactMissing(f"{len(missing)} of the {total} chunk files of {relpath} this "
                              "read needs are missing from the artifact folder")


def read_array(root: Path, relpath: str) -> np.ndarray:
    z = open_array(root, relpath)
    require_chunks(z, root, relpath)
    return read_chunks(z, relpath, ...)


@dataclass
class Slice2D:
    """A 2-D cut through an artifact.

    Attributes:
        axes: indices (i, j) of the two free grid axes; ``values[a][b]`` is at
            (axis i point a, axis j point b).
        coords: coordinates of the points along axis i and axis j.
        at: for every other grid axis, the index and the coordinate actually used.
        values: (n_i, n_j) array.
    """

    axes: tuple[int, int]
    coords: tuple[np.ndarray, np.ndarray]
    at: dict[int, tuple[int, float]]
    values: np.ndarray


def grid_of(axes: list[dict]) -> Grid:
    return Grid.create([a["lower"] for a in axes], [a["upper"] for a in axes],
                       [a["divisions"] for a in axes], [a.get("periodic", False) for a in axes])


def read_slice(root: Path, relpath: str, axes: list[dict], i: int, j: int,
               at: dict[int, float], component: int = 0) -> Slice2D:
    """Read the plane spanned by grid axes ``i`` and ``j`` without loading the whole array.

    ``at`` gives a coordinate for each other grid axis (missing ones use the axis midpoint);
    the nearest grid point is used and reported. ``component`` picks the entry of a trailing
    non-grid axis (e.g. which action of a policy).
    """
    axes = grid_axes(axes)
    grid = grid_of(axes)
    d = grid.ndim
    if not (0 <= i < d and 0 <= j < d) or i == j:
        raise ValueError(f"slice axes must be two different grid axes in 0..{d - 1}")
    z = open_array(root, relpath)
    index: list[Any] = []
    used: dict[int, tuple[int, float]] = {}
    for k in range(d):
        if k in (i, j):
            index.append(slice(None))
            continue
        x = at.get(k, (axes[k]["lower"] + axes[k]["upper"]) / 2)
        n = grid.nearest_index(k, x)
        used[k] = (n, float(grid.axis(k)[n]))
        index.append(n)
    for extra in z.shape[d:]:
        if not 0 <= component < extra:
            raise ValueError(f"component must be in 0..{extra - 1}")
        index.append(component)
    require_chunks(z, root, relpath, tuple(index))
    plane = read_chunks(z, relpath, tuple(index))
    if i > j:
        plane = plane.T
    return Slice2D((i, j), (grid.axis(i), grid.axis(j)), used, plane)
