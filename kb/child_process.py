"""Helper processes that answer one request at a time over a socket pair (the query workers, the reasoner's child).

A child is a plain subprocess running a module (`python -m package.module FD ...`), rather than multiprocessing's
spawn, which would re-run the parent's __main__ script in the child (any script that embeds vimantic without a
__main__ guard). Messages are pickled by `multiprocessing.connection.Connection`; `None` asks the child to stop, and
so does its socket closing (the parent exited, or died).
"""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
from collections.abc import Callable
from multiprocessing.connection import Connection
from typing import Any


def spawn(module: str, *args: str) -> tuple[subprocess.Popen[bytes], Connection]:
    """Start `python -m module FD *args`; returns the process and the parent's end of the connection."""
    parent, child = socket.socketpair()
    command = [sys.executable, "-m", module, str(child.fileno()), *args]
    try:
        process = subprocess.Popen(command, pass_fds=[child.fileno()], stdin=subprocess.DEVNULL, close_fds=True)
    finally:
        child.close()
    return process, Connection(parent.detach())


def serve(conn: Connection, answer: Callable[[Any], Any]) -> None:
    """The child's loop: each message in, `answer(message)` out, until `None` or the parent's socket closes.

    Ctrl-C in a terminal reaches the whole process group: the child ignores it, and the parent, which shuts down
    gracefully, decides when it ends."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            return
        if message is None:
            return
        reply = answer(message)
        try:
            conn.send(reply)
        except (OSError, ValueError):
            return


def stop(process: subprocess.Popen[bytes], conn: Connection, timeout: float) -> None:
    """Ask the child to stop; kill it if it has not within `timeout` seconds; close the connection."""
    try:
        conn.send(None)
    except (OSError, ValueError):
        pass
    try:
        process.wait(timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait(timeout)
    conn.close()
