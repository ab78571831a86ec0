"""A submitted job: status, waiting with a progress bar, artifacts and slices."""

from __future__ import annotations

import io
import json
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Iterator, Sequence
from urllib.parse import quote

import numpy as np
from tqdm.auto import tqdm

from strider.errors import JobFailed, StriderError, WaitTimeout

if TYPE_CHECKING:
    from strider.client import Client

TERMINAL = ("succeeded", "failed", "cancelled")


@dataclass(frozen=True)
class Artifact:
    """A downloaded result array.

    Attributes:
        name: artifact name (``value``, ``policy``, ``basin``, ``time``, ...).
        array: the whole array, shaped like the state grid (plus trailing action axes).
        axes: one dict per grid axis: ``name``, ``unit``, ``lower``, ``upper``,
            ``divisions``, ``periodic``; a policy adds one for its trailing action axis
            (``name``, ``labels``, ``units``, no bounds).
        meta: the job's artifact-list entry as the service gave it.
    """

    name: str
    array: np.ndarray
    axes: list[dict]
    meta: dict

    @property
    def grid_axes(self) -> list[dict]:
        """The state-grid axes only (those with bounds)."""
        return [a for a in self.axes if "lower" in a and "upper" in a]

    def axis_index(self, axis: int | str) -> int:
        """The position of ``axis``, given by index or by name."""
        names = [a.get("name") for a in self.axes]
        if isinstance(axis, str):
            if names.count(axis) != 1:
                found = "names no axis" if axis not in names else "names more than one axis"
                raise StriderError(f"'{axis}' {found} of '{self.name}'; its axes are {names}")
            return names.index(axis)
        _require_index(axis)
        if not -len(self.axes) <= axis < len(self.axes):
            raise StriderError(f"'{self.name}' has {len(self.axes)} axes {names}; there is no "
                               f"axis {int(axis)}")
        return int(axis) % len(self.axes)

    def coords(self, axis: int | str) -> np.ndarray:
        """Coordinates of the points on ``axis`` (an index or a name): a grid axis's (periodic
        axes exclude ``upper``), or the times of a trajectory's step axis (``attrs["dt"]``
        apart)."""
        i = self.axis_index(axis)
        ax = self.axes[i]
        n = ax["divisions"]
        if "lower" not in ax or "upper" not in ax:
            dt = (self.meta.get("attrs") or {}).get("dt")
            if ax.get("name") == "step" and dt is not None:
                return dt * np.arange(n)
            raise StriderError(f"axis {i} ('{ax.get('name')}') of '{self.name}' is not a grid "
                               f"axis: it has no coordinates, only {n} entries")
        # as the service's grid places them (lower + k * spacing), to the last bit: the
        # slice endpoint's coords and `at` are those, and np.linspace differed by an ulp
        cells = n if ax.get("periodic") else max(n - 1, 1)
        spacing = (float(ax["upper"]) - float(ax["lower"])) / cells
        return float(ax["lower"]) + spacing * np.arange(n)


class Job:
    """A job on the service. ``data`` is the last fetched JSON; ``refresh()`` updates it."""

    def __init__(self, client: "Client", job_id: str, data: dict | None = None):
        self.client = client
        self.id = job_id
        self.data = dict(data or {})

    def __repr__(self) -> str:
        return f"Job(id={self.id!r}, status={self.data.get('status')!r})"

    @property
    def _path(self) -> str:
        if "/" in str(self.id):   # the service routes on the decoded path: %2F is a "/" there
            raise StriderError(f"no job {self.id!r} (a job id holds no '/')", 404)
        return f"/v1/jobs/{segment(self.id)}"

    def refresh(self) -> "Job":
        self.data = self.client.get_json(self._path)
        return self

    def status(self) -> str:
        """The current status, fetched from the service."""
        return self.refresh().data["status"]

    @property
    def kind(self) -> str | None:
        """The job kind (dp, ddp, pi2, experiment), from the last fetched JSON."""
        return self.data.get("kind")

    @property
    def progress(self) -> dict:
        return self.data.get("progress") or {}

    @property
    def result(self) -> dict | None:
        """The result summary (iterations, residual, wall_s, states, ...) once finished."""
        summary_view = "result" not in self.data       # a listing's view="summary" leaves it out
        if summary_view or (self.data["result"] is None and self.data.get("status") not in TERMINAL):
            self.refresh()
        return self.data.get("result")

    @property
    def artifacts(self) -> list[dict]:
        if not self.data.get("artifacts"):
            self.refresh()
        return self.data.get("artifacts") or []

    def cancel(self) -> "Job":
        body = self.client.request_json("POST", f"{self._path}/cancel")
        if isinstance(body, dict) and "status" in body:
            self.data.update(body)
        return self

    def delete(self) -> int:
        """Remove this finished job and its artifacts from the service; returns the bytes
        freed. A queued or running job is refused (409): cancel it first."""
        return self.client.request_json("DELETE", self._path)["bytes_freed"]

    def wait(self, progress: bool = True, timeout: float | None = None,
             poll: float = 0.5, outage: float = 60.0) -> "Job":
        """Block until the job finishes; raise ``JobFailed`` unless it succeeded.

        Args:
            progress: show a tqdm bar (iterations out of ``max_iterations``, residual, ETA).
            timeout: seconds to wait before raising ``WaitTimeout``; None waits forever.
            poll: seconds between status requests.
            outage: seconds the service may stay unreachable (or answer 5xx) before the
                error is raised; jobs live in the service's database and survive restarts.
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        bar = tqdm(total=None, desc=f"job {self.id}", unit="it", disable=not progress,
                   dynamic_ncols=True, leave=True)
        down_since = None
        try:
            while True:
                try:
                    self.refresh()
                    down_since = None
                except StriderError as exc:
                    if exc.status is not None and exc.status < 500:
                        raise
                    down_since = down_since or time.monotonic()
                    if time.monotonic() - down_since > outage:
                        raise
                    if deadline is not None and time.monotonic() >= deadline:
                        raise WaitTimeout(f"job {self.id}: the service has not answered for "
                                          f"{time.monotonic() - down_since:.0f} s, and the "
                                          f"{timeout} s timeout is over ({exc})") from exc
                    bar.set_postfix({"status": "service unreachable"}, refresh=True)
                    time.sleep(poll)
                    continue
                _update_bar(bar, self.data)
                if self.data["status"] in TERMINAL:
                    if self.data["status"] == "succeeded":  # converged early: show it full
                        bar.total = bar.n
                        bar.refresh()
                    break
                if deadline is not None and time.monotonic() >= deadline:
                    raise WaitTimeout(f"job {self.id} still {self.data['status']} "
                                      f"after {timeout} s")
                time.sleep(poll)
        finally:
            bar.close()
        status = self.data["status"]
        if status == "failed":
            raise JobFailed(self, f"job {self.id} failed: {self.data.get('error') or 'no error text'}")
        if status == "cancelled":
            why = self.data.get("error")
            raise JobFailed(self, f"job {self.id} was cancelled" + (f": {why}" if why else ""))
        return self

    def events(self) -> Iterator[dict]:
        """The server-sent progress stream: one job dict per change, ending when it finishes.

        Raises ``StriderError`` (404) where the job is deleted while streamed, and where the
        stream stops before the job finished (the service stopped or restarted)."""
        with self.client.stream("GET", f"{self._path}/events") as response:
            event, data = "message", []
            for line in response.iter_lines():
                if line.startswith("event:"):
                    event = line[6:].strip()
                elif line.startswith("data:"):
                    data.append(line[5:].strip())
                elif not line and data:
                    body = json.loads("\n".join(data))
                    if event == "deleted":
                        raise StriderError(body.get("detail") or f"job {self.id} was deleted", 404)
                    self.data = body
                    if event == "end":
                        return
                    yield self.data
                    event, data = "message", []
        raise StriderError(f"the event stream of job {self.id} ended before the job finished "
                           f"(last seen {self.data.get('status')}): the service stopped or "
                           "restarted; call events() again")

    def _artifact_meta(self, name: str) -> dict:
        metas = self.artifacts  # may fetch the job: read it once
        for meta in metas:
            if meta.get("name") == name:
                return meta
        known = [m.get("name") for m in metas]
        status = self.data.get("status")
        pending = {"queued": " (it is queued: a job's artifacts appear when it succeeds)",
                   "running": " (it is running: a job's artifacts appear when it succeeds)",
                   "failed": " (it failed: such a job keeps none)",
                   "cancelled": " (it was cancelled: such a job keeps none)"}.get(status, "")
        raise StriderError(f"job {self.id} has no artifact '{name}'; it has {known}{pending}", 404)

    def artifact(self, name: str) -> Artifact:
        """Download a whole artifact as a numpy array, with its axis metadata."""
        meta = self._artifact_meta(name)
        response = self.client.request("GET", f"{self._path}/artifacts/{segment(name)}",
                                       params={"format": "npy"})
        array = np.load(io.BytesIO(response.content), allow_pickle=False)
        return Artifact(name, array, list(meta.get("axes") or []), meta)

    def slice(self, name: str, axes: Sequence[int | str] = (0, 1),
              at: Sequence[float] | dict | None = None) -> dict:
        """A 2-D slice of an artifact as the service's JSON (``values``, ``coords``, ...);
        ``axes``: the two free grid axes, by index or name.

        ``at`` fixes the other axes: a sequence of coordinates in axis order (one per
        axis not in ``axes``), or a dict ``{axis index or name: coordinate}`` for some of
        them; the service puts the rest at their midpoint.
        """
        params = {"axes": ",".join(_axis_token(a) for a in axes)}
        if isinstance(at, str):     # iterating it gave a bare float() error about one letter
            raise StriderError(f"at={at!r}: give a sequence of coordinates or a dict "
                               f"{{axis: coordinate}}, not a string")
        try:
            if isinstance(at, dict):
                params["at"] = ",".join(f"{k}:{float(v)!r}" for k, v in at.items())
            elif at is not None and len(at):
                params["at"] = ",".join(repr(float(v)) for v in at)
        except (TypeError, ValueError) as exc:
            raise StriderError(f"at={at!r}: every coordinate must be a number ({exc})") from None
        return self.client.get_json(f"{self._path}/artifacts/{segment(name)}/slice", **params)

    def nearest(self, state: Sequence[float], phase: str | None = None,
                rows: bool = True) -> dict:
        """The motion-library trajectory whose start is nearest to ``state`` = (z, ẋ, ż):
        ``index``, ``distance``, ``start``, and its ``rows`` (time, x, z, ẋ, ż, phase)."""
        try:
            coordinates = ",".join(repr(float(v)) for v in state)
        except (TypeError, ValueError) as exc:
            raise StriderError(f"state={state!r}: give three numbers, z, ẋ and ż ({exc})") from None
        params = {"state": coordinates, "phase": phase, "rows": str(bool(rows)).lower()}
        return self.client.get_json(f"{self._path}/library/nearest", **params)


def segment(text: str) -> str:
    """``text`` as one URL path segment: a job id or artifact name with "?", "#" or ".." in
    it names no other resource (the service answers 404 for it)."""
    quoted = quote(str(text), safe="")
    return quoted.replace(".", "%2E") if quoted in (".", "..") else quoted


def _require_index(axis) -> None:
    """An axis not given by name must be an integer index (a float is not cut down)."""
    if isinstance(axis, (bool, float)) or not isinstance(axis, (int, np.integer)):
        raise TypeError(f"an axis is an index (int) or a name (str), not {axis!r}")


def _axis_token(axis) -> str:
    if isinstance(axis, str):
        return axis
    _require_index(axis)
    return str(int(axis))


def _update_bar(bar, data: dict) -> None:
    spec = data.get("spec") or {}
    if bar.total is None:  # known once the job's spec has been fetched
        bar.total = spec.get("max_iterations") or spec.get("updates")  # dp, ddp / pi2
    prog = data.get("progress") or {}
    iteration = prog.get("iteration")
    if iteration is None:                   # a pi2 job counts updates (its iteration is null)
        iteration = prog.get("update")
    if iteration is not None:
        if bar.total is not None and iteration > bar.total:
            bar.total = iteration
        bar.n = iteration
    postfix = {"status": data.get("status")}
    if prog.get("stages"):  # a recipe run as named stages: the bar counts those done
        bar.total = prog["stages"]
        bar.n = bar.total if data.get("status") == "succeeded" else prog["stage_index"] - 1
        postfix["stage"] = prog["stage"]
    if prog.get("residual") is not None:
        postfix["residual"] = f"{prog['residual']:.2e}"
    if prog.get("cost") is not None:
        postfix["cost"] = f"{prog['cost']:.3e}"
    if prog.get("eta_s") is not None:
        postfix["eta"] = f"{prog['eta_s']:.1f}s"
    bar.set_postfix(postfix, refresh=False)
    bar.refresh()
