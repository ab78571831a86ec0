"""Run a throwaway local service (API + worker) in a subprocess, e.g. for tests or notebooks."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class LocalService:
    """``python -m api.serve`` on a free port with its own data folder.

    Use as a context manager; ``url`` is ready (``/v1/health`` answers) once it is entered.

    Args:
        data_dir: folder for the database and artifacts; a temporary one when None.
        token: sets ``STRIDER_API_TOKEN`` for the service.
        args: extra arguments for ``api.serve``.
        startup_s: how long to wait for the health check. The first start of a fresh
            install compiles the solver kernels before it answers: minutes on a slow machine
            (about 4 on a 2.0 GHz Xeon VM); later starts load them in seconds.
        cwd: working folder of the service (the repository root when it is not installed).
        port: where to listen; a free one when None.
    """

    def __init__(self, data_dir: str | Path | None = None, token: str | None = None,
                 args: tuple[str, ...] = (), startup_s: float = 600.0, cwd: str | Path | None = None,
                 port: int | None = None):
        self._tmp = None if data_dir else tempfile.TemporaryDirectory(prefix="strider-")
        self.data_dir = Path(data_dir or self._tmp.name)
        self.token = token
        self.port = port or free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.args = list(args)
        self.startup_s = startup_s
        self.cwd = cwd
        self.log_path = self.data_dir / "service.log"
        self.process: subprocess.Popen | None = None

    def __enter__(self) -> "LocalService":
        env = dict(os.environ, STRIDER_DATA_DIR=str(self.data_dir))
        env.pop("STRIDER_API_TOKEN", None)
        if self.token:
            env["STRIDER_API_TOKEN"] = self.token
        self.data_dir.mkdir(parents=True, exist_ok=True)
        self._log = open(self.log_path, "wb")
        # Own process group, so the worker the launcher starts goes down with it.
        self.process = subprocess.Popen(
            [sys.executable, "-m", "api.serve", "--port", str(self.port), *self.args],
            env=env, cwd=self.cwd, stdout=self._log, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            self._wait_healthy()
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def _wait_healthy(self) -> None:
        deadline = time.monotonic() + self.startup_s
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"service exited with {self.process.returncode}:\n{self.log()}")
            try:
                if httpx.get(f"{self.url}/v1/health", timeout=2).status_code == 200:
                    return
            except httpx.HTTPError:
                pass
            time.sleep(0.3)
        raise RuntimeError(f"service not healthy after {self.startup_s} s:\n{self.log()}")

    def log(self) -> str:
        return self.log_path.read_text(errors="replace")[-5000:] if self.log_path.exists() else ""

    def __exit__(self, *exc) -> None:
        if self.process:
            pgid = self.process.pid  # a new session's group id is its leader's pid
            if self.process.poll() is None:
                os.killpg(pgid, signal.SIGTERM)
                try:
                    self.process.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    pass
            try:  # whatever of the group is still there (a worker the launcher left behind)
                os.killpg(pgid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self.process.wait()
        if getattr(self, "_log", None):
            self._log.close()
        if self._tmp:
            self._tmp.cleanup()
