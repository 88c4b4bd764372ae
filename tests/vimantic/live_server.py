"""A real uvicorn over a service that can be stopped and started again on the same port and store.

The suite's `server` fixture serves one app for a whole test; resending after a dropped connection needs a server
that goes away and comes back, as after a crash or a deploy.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import uvicorn
from pyoxigraph import NamedNode

from kb.iris import MapIris
from vimantic.config import Settings
from vimantic.server import bound_socket, uvicorn_server
from vimantic.service import Service

@dataclass
class LiveServer:
    """uvicorn in a thread over `service`; `stop()` shuts it down (websockets get 1012), `start()` brings it back."""

    service: Service
    settings: Settings = field(default_factory=Settings)
    port: int = 0
    _server: uvicorn.Server | None = None
    _thread: threading.Thread | None = None

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def ws_url(self, map_id: str, robot: str) -> str:
        return f"ws://127.0.0.1:{self.port}/maps/{map_id}/robots/{robot}"

    def start(self) -> LiveServer:
        sock = bound_socket("127.0.0.1", self.port)
        self.port = sock.getsockname()[1]
        self._server = uvicorn_server(self.service, self.settings, log_level="warning")
        self._thread = threading.Thread(target=self._server.run, kwargs={"sockets": [sock]}, daemon=True)
        self._thread.start()
        deadline = time.monotonic() + 20
        while not self._server.started:
            if time.monotonic() > deadline or not self._thread.is_alive():
                raise RuntimeError("uvicorn did not start")
            time.sleep(0.01)
        return self

    def stop(self) -> None:
        if self._server is not None and self._thread is not None:
            self._server.should_exit = True
            self._thread.join(20)
            self._server = self._thread = None

    def restart(self) -> None:
        self.stop()
        self.start()


def after_ingests(service: Service, count: int, action: Callable[[], Any]) -> threading.Thread:
    """Run `action` in a thread once `count` ingest batches are committed (heard on the change feed)."""
    reached = threading.Event()
    seen = 0

    def listener(event: Any) -> None:
        nonlocal seen
        if event.kind == "ingest":
            seen += 1
            if seen == count:
                reached.set()

    service.ingestion.changes.subscribe(listener)

    def run() -> None:
        if reached.wait(60):
            action()

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread


COUNTS = """
PREFIX vm: <https://w3id.org/vimantic/ontology#>
SELECT ?graph (COUNT(DISTINCT ?d) AS ?detections) (COUNT(DISTINCT ?f) AS ?frames) WHERE {
  GRAPH ?graph { { ?d a vm:Detection } UNION { ?f a vm:Frame } }
} GROUP BY ?graph
"""

FUSED = """
PREFIX vm: <https://w3id.org/vimantic/ontology#>
SELECT ?graph (COUNT(?d) AS ?linked) (SUM(COALESCE(?n, 0)) AS ?counted) WHERE {
  GRAPH ?graph { { ?d vm:isPartOf ?o } UNION { ?o vm:nDetections ?n } }
} GROUP BY ?graph
"""


def store_counts(service: Service, map_id: str) -> dict[str, int]:
    """Distinct detections and frames of a map, detections linked to objects, and the objects' nDetections summed.

    A message stored twice would leave `linked` != `counted` (its detections fused twice) even though its
    triples, keyed by (robot, seq), cannot appear twice.
    """
    graph = {"graph": NamedNode(MapIris.of(map_id).graph)}
    counts = {"detections": 0, "frames": 0, "linked": 0, "counted": 0}
    for row in service.kb.select(COUNTS, graph):
        counts["detections"], counts["frames"] = int(row["detections"]), int(row["frames"])
    for row in service.kb.select(FUSED, graph):
        counts["linked"], counts["counted"] = int(row["linked"]), int(row["counted"] or 0)
    return counts
