"""Checkpoints of long solves: value and policy saved every few tens of seconds,
so a job re-claimed after its worker died resumes instead of restarting.

A job holds one checkpoint per solve it makes: ``checkpoint.npz`` for a DP job, and
``checkpoint-<key>.npz`` for each solve of a resumable experiment (its key names the solve).
"""

from __future__ import annotations

import logging
import os
import time
from pathlib import Path

import numpy as np

from workers.monitor import progress_dict

log = logging.getLogger(__name__)


def path_for(artifact_dir: Path, job_id: str, key: str = "") -> Path:
    return artifact_dir / job_id / (f"checkpoint-{key}.npz" if key else "checkpoint.npz")


def save(path: Path, iteration: int, value: np.ndarray, policy: np.ndarray) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    np.savez(tmp, iteration=np.int64(iteration), value=value, policy=policy)
    os.replace(tmp, path)  # a reader never sees half a checkpoint


def load(path: Path) -> tuple[int, np.ndarray, np.ndarray] | None:
    if not path.exists():
        return None
    with np.load(path) as data:
        return int(data["iteration"]), data["value"], data["policy"]


def remove_all(artifact_dir: Path, job_id: str) -> None:
    for path in (artifact_dir / job_id).glob("checkpoint*.npz"):
        path.unlink(missing_ok=True)


class Checkpoints:
    """The checkpoints of one job's solves, written from their progress callbacks.

    ``resume(key, size)`` gives (initial tables or None, iteration to start from);
    ``progress(key)`` is the solve's callback: it forwards to ``report`` and saves at most
    every ``every_s``; ``save_latest()`` writes the newest tables of every solve (used when
    a worker stops mid-solve).
    """

    def __init__(self, artifact_dir: Path, job_id: str, report, every_s: float):
        self.artifact_dir, self.job_id, self.report, self.every_s = artifact_dir, job_id, report, every_s
        self._latest: dict[str, object] = {}
        self._saved_at: dict[str, float] = {}

    def resume(self, key: str, size: int):
        saved = load(path_for(self.artifact_dir, self.job_id, key))
        if saved is None or saved[1].size != size:
            return None, 0
        log.info("job %s resumes solve %r from its checkpoint at sweep %d", self.job_id,
                 key or "dp", saved[0])
        return (saved[1], saved[2]), saved[0]

    def progress(self, key: str = ""):
        self._saved_at[key] = time.monotonic()

        def callback(p) -> None:
            # a recipe of several solves says which one reports (walking, running, …)
            self.report({**progress_dict(p), "solve": key} if key else p)
            self._latest[key] = p
            if time.monotonic() - self._saved_at[key] >= self.every_s:
                self._save(key, p)

        return callback

    def save_latest(self) -> None:
        for key, p in self._latest.items():
            self._save(key, p)

    def _save(self, key: str, p) -> None:
        save(path_for(self.artifact_dir, self.job_id, key), p.iteration, p.value, p.policy)
        self._saved_at[key] = time.monotonic()
