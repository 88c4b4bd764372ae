"""A `vimantic serve` in its own process, over an on-disk store, for benchmarks that go through the network."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path
from types import TracebackType

import httpx


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


VIMANTIC = ("vimantic", "serve", "--log-level", "warning")


class ServerProcess:
    """`python -m vimantic serve --data DIR` on a free loopback port; a context manager. `program` names another
    module (and its first arguments) that takes `--data` and `--port` and answers `/healthz`, such as a floor of
    `bench.ack_floor`."""

    def __init__(self, data: Path, *extra: str, program: tuple[str, ...] = VIMANTIC) -> None:
        self.data = data
        self.program = program
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.extra = extra
        self.process: subprocess.Popen[bytes] | None = None

    def __enter__(self) -> ServerProcess:
        command = [sys.executable, "-m", *self.program, "--data", str(self.data), "--port", str(self.port), *self.extra]
        self.process = subprocess.Popen(command, stdout=subprocess.DEVNULL, env={**os.environ, "PYTHONUNBUFFERED": "1"})
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"{' '.join(self.program)} exited with {self.process.returncode}")
            try:
                if httpx.get(self.url + "/healthz", timeout=1).status_code == 200:
                    return self
            except httpx.TransportError:
                time.sleep(0.05)
        self.process.kill()  # never leave a server behind to skew the next measurements
        self.process.wait()
        raise RuntimeError(f"{' '.join(self.program)} did not answer /healthz within 60 s")

    def wait_reasoned(self, *, timeout: float = 300.0) -> float:
        """Wait until live reasoning has caught up with every committed change (`/healthz` says no reasoning job is
        pending) and the store's compaction after the bulk loads is done, so that what follows is measured on a
        server at rest; returns the seconds waited."""
        started = time.monotonic()
        while time.monotonic() - started < timeout:
            health = httpx.get(self.url + "/healthz", timeout=10).json()
            if health.get("reasoning_pending", 0) == 0 and health.get("compaction", "idle") == "idle":
                break
            time.sleep(0.25)
        return time.monotonic() - started

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None) -> None:
        assert self.process is not None
        self.process.terminate()
        try:
            self.process.wait(30)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
