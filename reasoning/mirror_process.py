"""The maps' mirrors (`reasoning.mirrors.Mirrors`) in a child process, so that reasoning runs beside ingestion.

Ingestion, the event loop and the reasoner share one interpreter lock in the service's process; a profile of 50
robots streaming showed the reasoner holding it a quarter of the time, parsing change sets and joining sets. In a
child (`python -m reasoning.mirror_child`, over a socket pair, like the query workers) that work takes the other
core; the reasoner's thread only sends the committed change sets' lines and waits, without the lock, for the
inferred graph's difference.

If the child dies, the next call starts a new one and raises `MirrorsLost`; the caller loads its maps again.
"""

from __future__ import annotations

import logging
import subprocess
import threading
from collections.abc import Iterable
from multiprocessing.connection import Connection

from kb import child_process
from reasoning.mirrors import GraphChanges, Loaded, MirrorsLost, Updated
from reasoning.schema import Schema
from reasoning.terms import Triple3

log = logging.getLogger(__name__)

NICENESS = 5
"""The child's scheduling priority below the service's (what `os.nice` adds), and the reasoner's thread's. On a small
machine the child takes the CPU that acknowledging writes leaves: four interleaved pairs of 60k-detection HTTP ingest
runs gave 4,970-5,592 det/s niced vs 4,656-5,386 det/s not."""
STOP_SECONDS = 5.0
"""How long `close` waits for the child to exit before killing it."""


class MirrorProcess:
    """`Mirrors` in a child process, with the same methods; one caller at a time (the reasoner's thread).

    >>> from reasoning.schema import compile_schema
    >>> sub = "<http://www.w3.org/2000/01/rdf-schema#subClassOf>"
    >>> mirrors = MirrorProcess(compile_schema([("<urn:Cup>", sub, "<urn:Thing>")]), ())
    >>> mirrors.load("m", b"<urn:c1> <http://www.w3.org/1999/02/22-rdf-syntax-ns#type> <urn:Cup> .\\n", [], b"").added
    {('<urn:c1>', '<http://www.w3.org/1999/02/22-rdf-syntax-ns#type>', '<urn:Thing>')}
    >>> mirrors.close()
    """

    def __init__(self, schema: Schema, background: Iterable[Triple3]) -> None:
        self._init = (schema, frozenset(background))
        self._lock = threading.Lock()
        self._process: subprocess.Popen[bytes] | None = None
        self._conn: Connection | None = None
        self._closed = False
        self.restarts = 0
        """Children started after the first (each one lost every map)."""
        self._start()

    @property
    def pid(self) -> int | None:
        return None if self._process is None else self._process.pid

    def load(self, map_id: str, dump: bytes, materialised: Iterable[Triple3], stored: bytes) -> Loaded:
        return self._call("load", map_id, dump, list(materialised), stored)  # type: ignore[no-any-return]

    def update(
        self, map_id: str, changes: list[GraphChanges], materialised_out: set[Triple3], materialised_in: set[Triple3]
    ) -> Updated:
        return self._call("update", map_id, changes, materialised_out, materialised_in)  # type: ignore[no-any-return]

    def forget(self, map_id: str) -> None:
        self._call("forget", map_id)

    def close(self) -> None:
        """Stop the child (it exits when asked; killed if it does not within `STOP_SECONDS`)."""
        with self._lock:
            self._closed = True
            self._stop()

    # ------------------------------------------------------------------ the child
    def _call(self, method: str, *args: object) -> object:
        with self._lock:
            if self._closed:
                raise RuntimeError("the reasoner's process is stopped")
            assert self._conn is not None
            try:
                self._conn.send((method, args))
                status, result = self._conn.recv()
            except (EOFError, OSError) as error:
                log.error("the reasoner's process (pid %s) died; starting a new one", self.pid)
                self._stop()
                self._start()
                self.restarts += 1
                raise MirrorsLost("the reasoner's process died; its maps are loaded again") from error
        if status == "error":
            raise result
        return result

    def _start(self) -> None:
        self._process, self._conn = child_process.spawn("reasoning.mirror_child")
        self._conn.send(self._init)

    def _stop(self) -> None:
        process, conn = self._process, self._conn
        self._conn = self._process = None
        if process is not None and conn is not None:
            child_process.stop(process, conn, STOP_SECONDS)
