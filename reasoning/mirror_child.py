"""The reasoner's child process (`python -m reasoning.mirror_child FD`, started by `reasoning.mirror_process`).

It holds every map's closure, so its heap is frozen like the service's (`kb.heap`), and it runs at a lower priority
than the service: ingestion first.
"""

from __future__ import annotations

import os
import sys
from multiprocessing.connection import Connection
from typing import Any

from kb import child_process
from kb.heap import HeapFreezer
from reasoning.mirror_process import NICENESS
from reasoning.mirrors import Mirrors


def _child_main(conn: Connection) -> None:
    """(schema, background) first, then (method, args) in, ("ok", result) or ("error", exception) out."""
    os.nice(NICENESS)
    schema, background = conn.recv()
    mirrors = Mirrors(schema, background)

    def answer(message: tuple[str, tuple[Any, ...]]) -> tuple[str, Any]:
        method, args = message
        try:
            return ("ok", getattr(mirrors, method)(*args))
        except Exception as error:  # noqa: BLE001 - raised again in the parent
            return ("error", error)

    HeapFreezer().start()  # a daemon thread; the loop waits for messages without the interpreter lock
    child_process.serve(conn, answer)


if __name__ == "__main__":
    _child_main(Connection(int(sys.argv[1])))
