"""The reasoner's child process (`python -m reasoning.mirror_child FD`, started by `reasoning.mirror_process`).

It holds every map's closure: its heap is frozen after each load and every second, so that its collections stay
short, and thawed and collected every ten minutes (the policy of `kb.heap`, here without a thread).
"""

from __future__ import annotations

import gc
import os
import signal
import sys
import time
from multiprocessing.connection import Connection
from typing import Any

from kb.heap import FREEZE_EVERY, RECLAIM_EVERY
from reasoning.mirrors import Mirrors

NICENESS = 5
"""The child's scheduling priority below the service's (what `os.nice` adds)."""


def _child_main(conn: Connection) -> None:
    """The child's loop: (schema, background) first, then (method, args) in, ("ok", result) or ("error", exc) out.

    It ends when the parent says so or its socket closes (the parent exited or died); Ctrl-C in a terminal reaches the
    whole process group, and the parent, which shuts down gracefully, decides."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # Ingestion first: on a small machine the child takes the CPU that acknowledging writes leaves (four interleaved
    # pairs of 60k-detection HTTP ingest runs: 4,970-5,592 det/s niced vs 4,656-5,386 det/s not).
    os.nice(NICENESS)
    schema, background = conn.recv()
    mirrors = Mirrors(schema, background)
    frozen = thawed = time.monotonic()
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            return
        if message is None:
            return
        method, args = message
        try:
            reply: tuple[str, Any] = ("ok", getattr(mirrors, method)(*args))
        except Exception as error:  # noqa: BLE001 - raised again in the parent
            reply = ("error", error)
        try:
            conn.send(reply)
        except (OSError, ValueError):
            return
        now = time.monotonic()
        if now - thawed >= RECLAIM_EVERY:
            gc.unfreeze()
            gc.collect()
            thawed = now
        if method == "load" or now - frozen >= FREEZE_EVERY:
            gc.freeze()
            frozen = now


if __name__ == "__main__":
    _child_main(Connection(int(sys.argv[1])))
