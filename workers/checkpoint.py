"""Checkpoints of long solves: value and policy saved every few tens of seconds,
so a job re-claimed after its worker died resumes instead of restarting."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np


def path_for(artifact_dir: Path, job_id: str) -> Path:
    return artifact_dir / job_id / "checkpoint.npz"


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


def remove(path: Path) -> None:
    path.unlink(missing_ok=True)
