"""Artifacts of a job: the whole array (npy or JSON) and 2-D slices read chunk-wise."""

from __future__ import annotations

import io
import math
import re
from typing import Literal

import numpy as np
from fastapi import APIRouter, Depends, HTTPException, Query, Request
from fastapi.responses import Response, StreamingResponse
from pydantic_core import to_json
from sqlalchemy.orm import Session

from api.deps import get_session, get_settings, load_job
from api.schemas import ArtifactInfo, SliceOut
from api.views import job_out
from core.models.base import short
from storage import artifacts as store
from storage.models import Artifact
from storage.settings import Settings

router = APIRouter(prefix="/v1/jobs/{job_id}/artifacts", tags=["artifacts"])

MAX_JSON_ELEMENTS = 1_000_000


def why_none(status: str) -> str:
    """Why a job of ``status`` lists no artifacts, for a 404's message ("" if it succeeded)."""
    if status in ("queued", "running"):
        return f" (it is {status}: a job's artifacts appear when it succeeds)"
    if status in ("failed", "cancelled"):
        return f" (it {'failed' if status == 'failed' else 'was cancelled'}: such a job keeps none)"
    return ""


def _artifact(session: Session, job_id: str, name: str) -> Artifact:
    job = load_job(session, job_id)
    artifact = next((a for a in job.artifacts if a.name == name), None)
    if artifact is None:
        raise HTTPException(404, f"job {short(job_id, 100)} has no artifact {short(name, 100)}"
                                 f"{why_none(job.status)}")
    return artifact


def _nullable(array: np.ndarray) -> list:
    """Nested lists with non-finite entries as null (JSON has no NaN or inf)."""
    values = array.astype(np.float64) if array.dtype.kind == "f" else array
    out = values.astype(object)
    if array.dtype.kind == "f":
        out[~np.isfinite(values)] = None
    return out.tolist()


@router.get("", response_model=list[ArtifactInfo])
def list_artifacts(job_id: str, session: Session = Depends(get_session)):
    """The arrays a job produced, with shapes and axis metadata (also part of the job)."""
    return job_out(load_job(session, job_id)).artifacts


@router.get("/{name}", responses={200: {"content": {"application/octet-stream": {},
                                                   "application/json": {}}}})
def download(job_id: str, name: str, format: Literal["npy", "json"] = "npy",
             settings: Settings = Depends(get_settings), session: Session = Depends(get_session)):
    """The whole array: ``npy`` gives ``np.save`` bytes, ``json`` nested lists (small arrays only)."""
    artifact = _artifact(session, job_id, name)
    if format == "json" and math.prod(artifact.shape) > MAX_JSON_ELEMENTS:
        raise HTTPException(413, f"'{name}' has {math.prod(artifact.shape):,} elements; JSON is limited "
                                 f"to {MAX_JSON_ELEMENTS:,}: use format=npy or the slice endpoint")
    array = store.read_array(settings.artifact_dir, artifact.path)
    if format == "json":
        return {"name": name, "shape": artifact.shape, "dtype": artifact.dtype, "axes": artifact.axes,
                "attrs": artifact.attrs, "data": _nullable(array)}
    buffer = io.BytesIO()
    np.save(buffer, array, allow_pickle=False)
    return Response(buffer.getbuffer(), media_type="application/octet-stream",
                    headers={"Content-Disposition": f'attachment; filename="{job_id}-{name}.npy"'})


def _axis_index(token: str, axes: list[dict], param: str = "axes") -> int:
    """The grid axis ``token`` names (an index or a name); ``param`` is the query parameter
    it came from, named in the error."""
    token = token.strip()
    names = [a["name"] for a in axes]
    if token in names:
        return names.index(token)
    if not re.fullmatch(r"-?[0-9]+", token):     # int() would take "+1" and "١" too
        raise HTTPException(422, f"{param}: {short(token, 100)} is neither an axis index nor a "
                                 f"name in {names}")
    i = int(token)
    if not 0 <= i < len(axes):
        raise HTTPException(422, f"{param}: index {i} out of range 0..{len(axes) - 1}")
    return i


# a plain decimal number: float() would also take '1_0', 'inf' and non-ASCII digits
NUMBER = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?")


def _fixed_coordinates(at: str, grid_axes: list[dict], others: list[int]) -> dict[int, float]:
    """Parse ``at``: positional coordinates for every other axis, or axis:value pairs."""
    if not others:
        raise HTTPException(422, "at: this array has no axes besides the two sliced")
    tokens = [t.strip() for t in at.split(",")]
    pairs = [t.rpartition(":") if ":" in t else (None, "", t) for t in tokens]
    named = [key for key, _, _ in pairs]
    if "" in named or (any(named) and not all(named)):
        raise HTTPException(422, "at: give either every coordinate in axis order or axis:value pairs")
    if not all(NUMBER.fullmatch(v.strip()) for _, _, v in pairs):
        raise HTTPException(422, f"at: {at[:200]!r} holds something that is not a number")
    values = [float(v) for _, _, v in pairs]
    if not all(math.isfinite(v) for v in values):
        raise HTTPException(422, "at: coordinates must be finite")
    if not any(named):
        if len(values) != len(others):
            raise HTTPException(422, f"at: give {len(others)} coordinate(s), for axes "
                                     f"{[grid_axes[k]['name'] for k in others]}")
        return _on_axes(dict(zip(others, values)), grid_axes)
    indices = [_axis_index(key, grid_axes, "at") for key in named]
    if len(set(indices)) < len(indices):
        raise HTTPException(422, "at: each axis may be fixed once")
    fixed = dict(zip(indices, values))
    if not set(fixed) <= set(others):
        raise HTTPException(422, f"at: only the axes not sliced can be fixed: "
                                 f"{[grid_axes[k]['name'] for k in others]}")
    return _on_axes(fixed, grid_axes)


def _on_axes(fixed: dict[int, float], grid_axes: list[dict]) -> dict[int, float]:
    """A coordinate more than half a cell beyond a bounded axis has no nearest grid point
    that stands for it (periodic axes wrap)."""
    for k, x in fixed.items():
        a = grid_axes[k]
        if a.get("periodic", False):
            continue
        half = (a["upper"] - a["lower"]) / max(a["divisions"] - 1, 1) / 2
        if not a["lower"] - half <= x <= a["upper"] + half:
            raise HTTPException(422, f"at: {a['name']} = {x:g} lies outside its axis "
                                     f"[{a['lower']:g}, {a['upper']:g}]")
    return fixed


def given_once(request: Request, names: tuple[str, ...]) -> None:
    """A parameter repeated would silently keep its last value (at=x2:0.1&at=x3:0.2)."""
    for name in names:
        if len(request.query_params.getlist(name)) > 1:
            hint = " (at: the axis:value pairs in one at=, comma-separated)" if name == "at" else ""
            raise HTTPException(422, f"{name}: given more than once; give it once{hint}")


@router.get("/{name}/slice", response_model=SliceOut)
def slice_2d(job_id: str, name: str, request: Request,
             axes: str = Query("0,1", description="two grid axes, by index or name: '0,1' or 'theta,omega'"),
             at: str | None = Query(None, description="coordinates of the other axes: all of them "
                                    "in axis order ('0.5,1.2'), or some as axis:value pairs "
                                    "('theta:0.5' or '2:0.5'; the rest take their midpoint); "
                                    "the nearest grid point is used (a bounded axis refuses a "
                                    "coordinate beyond half a cell of its ends)"),
             component: int = Query(0, ge=0, description="entry of a trailing axis (policy action)"),
             settings: Settings = Depends(get_settings), session: Session = Depends(get_session)):
    given_once(request, ("axes", "at", "component"))
    artifact = _artifact(session, job_id, name)
    grid_axes = store.grid_axes(artifact.axes)
    if len(grid_axes) < 2:
        raise HTTPException(422, f"{short(name, 100)} has no two grid axes to slice (its axes: "
                                 f"{[a['name'] for a in artifact.axes]}); download it whole with "
                                 f"format=npy or format=json")
    tokens = axes.split(",")
    if len(tokens) != 2:
        raise HTTPException(422, "axes: give exactly two axes, e.g. axes=0,1")
    i, j = (_axis_index(t, grid_axes) for t in tokens)
    if i == j:
        raise HTTPException(422, "axes: the two axes must differ")
    others = [k for k in range(len(grid_axes)) if k not in (i, j)]
    fixed = _fixed_coordinates(at, grid_axes, others) if at else {}
    has_trailing = len(artifact.shape) > len(grid_axes)
    if component and not has_trailing:
        raise HTTPException(422, f"component: '{name}' has no axis besides the grid's, so only 0")
    try:
        cut = store.read_slice(settings.artifact_dir, artifact.path, grid_axes, i, j, fixed, component)
    except ValueError as exc:
        raise HTTPException(422, str(exc)) from None
    finite = cut.values[np.isfinite(cut.values)] if cut.values.dtype.kind == "f" else cut.values.ravel()
    head = SliceOut(
        name=name, axes=[grid_axes[i], grid_axes[j]],
        coords={"x": cut.coords[0].tolist(), "y": cut.coords[1].tolist()},
        at={grid_axes[k]["name"]: x for k, (_n, x) in cut.at.items()},
        at_index={grid_axes[k]["name"]: n for k, (n, _x) in cut.at.items()},
        component=component if has_trailing else None, values=[],
        min=float(finite.min()) if finite.size else None, max=float(finite.max()) if finite.size else None)
    return StreamingResponse(_slice_json(head, cut.values), media_type="application/json")


def _slice_json(head: SliceOut, plane: np.ndarray):
    """The slice's JSON, its values a row at a time: as one SliceOut (nested Python lists of
    objects, validated, then serialised) a 10⁷-value slice took 790 MB of the API's memory
    over its 40 MB plane."""
    text = head.model_dump_json()
    marker = '"values":[]'
    before, after = text.rsplit(marker, 1)     # min and max follow: no text there
    pieces, size = [f'{before}"values":['.encode()], 0
    for a in range(plane.shape[0]):
        row = to_json(_nullable(plane[a]))     # pydantic's encoder: json.dumps took 6 times as long
        pieces.append(row if a == 0 else b"," + row)
        size += len(row)
        if size >= 1 << 20:         # about a MiB a write: a write per row is slower
            yield b"".join(pieces)
            pieces, size = [], 0
    pieces.append(f"]{after}".encode())
    yield b"".join(pieces)
