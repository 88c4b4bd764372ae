"""A real `vimantic serve` process over an on-disk store, which a test can SIGKILL and start again.

The process is started with the interpreter running the tests (`python -m vimantic serve`, or a launcher
module given as `module`), on a free loopback port, its stderr kept in a file so that a test can read what
the service logged (recovery warnings) after it died.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from types import TracebackType

import httpx

REPOSITORY = Path(__file__).resolve().parents[2]
START_TIMEOUT = 60.0


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


class ServeProcess:
    """`vimantic serve --data DATA` in a child process; a context manager that stops it on exit.

    Args:
        data: the store directory (kept across restarts).
        log: file the child's stderr is appended to.
        module: the module run with `python -m` (default `vimantic`); its arguments are the CLI's.
        env: extra environment variables for the child.
        extra: more `serve` options, such as `--token-file`.
    """

    def __init__(self, data: Path, log: Path, *extra: str, module: str = "vimantic", env: dict[str, str] | None = None) -> None:
        self.data, self.log, self.extra, self.module = data, log, extra, module
        self.env = {**os.environ, "PYTHONUNBUFFERED": "1", **(env or {})}
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.process: subprocess.Popen[bytes] | None = None

    def start(self) -> ServeProcess:
        """Start the process and return once `/healthz` answers 200."""
        command = [sys.executable, "-m", self.module, "serve", "--data", str(self.data), "--port", str(self.port), "--log-level", "warning", *self.extra]
        with self.log.open("ab") as stderr:
            self.process = subprocess.Popen(command, cwd=REPOSITORY, stdout=subprocess.DEVNULL, stderr=stderr, env=self.env)
        deadline = time.monotonic() + START_TIMEOUT
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"vimantic serve exited with {self.process.returncode}; its log:\n{self.log.read_text()[-3000:]}")
            try:
                if httpx.get(self.url + "/healthz", timeout=2).status_code == 200:
                    return self
            except httpx.TransportError:
                time.sleep(0.05)  # the port is not open yet: nothing to await but the next try
        raise RuntimeError(f"vimantic serve did not answer /healthz within {START_TIMEOUT:g} s")

    def kill(self) -> int:
        """SIGKILL the process (no shutdown code runs) and return its exit status."""
        assert self.process is not None
        self.process.send_signal(signal.SIGKILL)
        return self.process.wait(30)

    def wait(self, timeout: float = 30) -> int:
        """Wait for the process to end by itself (a launcher that kills itself)."""
        assert self.process is not None
        return self.process.wait(timeout)

    def stop(self) -> int:
        """SIGTERM: the graceful stop (`vimantic serve` closes the store and exits 0)."""
        assert self.process is not None
        if self.process.poll() is None:
            self.process.terminate()
            try:
                return self.process.wait(30)
            except subprocess.TimeoutExpired:
                self.process.kill()
        return self.process.wait(30)

    def __enter__(self) -> ServeProcess:
        return self.start()

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None) -> None:
        if self.process is not None and self.process.poll() is None:
            self.stop()
