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


class ServerProcess:
    """`python -m vimantic serve --data DIR` on a free loopback port; a context manager."""

    def __init__(self, data: Path, *extra: str) -> None:
        self.data = data
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.extra = extra
        self.process: subprocess.Popen[bytes] | None = None

    def __enter__(self) -> ServerProcess:
        command = [sys.executable, "-m", "vimantic", "serve", "--data", str(self.data), "--port", str(self.port), "--log-level", "warning", *self.extra]
        self.process = subprocess.Popen(command, stdout=subprocess.DEVNULL, env={**os.environ, "PYTHONUNBUFFERED": "1"})
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"vimantic serve exited with {self.process.returncode}")
            try:
                if httpx.get(self.url + "/healthz", timeout=1).status_code == 200:
                    return self
            except httpx.TransportError:
                time.sleep(0.05)
        self.process.kill()  # never leave a server behind to skew the next measurements
        self.process.wait()
        raise RuntimeError("vimantic serve did not answer /healthz within 60 s")

    def wait_quiet(self, *, busy: float = 0.05, window: float = 1.0, timeout: float = 120.0) -> float:
        """Wait until the server and its children (the reasoner's, the query workers) have used under `busy` of a
        core for `window` seconds, so that what follows is measured on a server that has caught up (live reasoning
        after a large ingest takes seconds); returns the seconds waited. Linux (/proc)."""
        assert self.process is not None
        started = time.monotonic()
        last = _cpu_seconds(self.process.pid)
        while time.monotonic() - started < timeout:
            time.sleep(window)
            now = _cpu_seconds(self.process.pid)
            if now - last < busy * window:
                break
            last = now
        return time.monotonic() - started

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None) -> None:
        assert self.process is not None
        self.process.terminate()
        try:
            self.process.wait(30)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


def _cpu_seconds(pid: int) -> float:
    """CPU seconds (user + system) of a process and its children, from /proc."""
    total = 0.0
    pending = [pid]
    while pending:
        current = pending.pop()
        try:
            with open(f"/proc/{current}/stat") as stat:
                fields = stat.read().rsplit(")", 1)[1].split()
            for task in os.listdir(f"/proc/{current}/task"):  # children are listed under the thread that started them
                with open(f"/proc/{current}/task/{task}/children") as children:
                    pending.extend(int(c) for c in children.read().split())
        except (FileNotFoundError, ProcessLookupError):
            continue
        total += (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    return total
