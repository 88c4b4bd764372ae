"""The floor under the robots benchmark: the least a Python service on this stack must do per frame, and no more.

`python -m bench.ack_floor --port P --mode ack|store|entailed|aside [--data DIR]` serves `WS /maps/{map}/robots/{robot}` on the same
stack as `vimantic serve` (uvicorn, the sans-I/O websockets protocol, no compression) and speaks enough of its v1
protocol for `vimantic.client.RobotClient`: a hello, then `{"ack": seq}` for each detections frame.
- `ack`: parse the frame's JSON and acknowledge it at once (the transport's floor);
- `store`: also write what vimantic writes for it (the frame, its detections, the objects' counts and the robot's
  last-seen time: 48 statement writes for 5 detections from a robot standing still, where vimantic's are 54) into an on-disk pyoxigraph store, committed in groups by one thread, the same SPARQL
  update form as `kb.transaction`, and acknowledge once committed (the store's floor);
- `entailed`: `store`, and in the same update the entailments vimantic's reasoner writes for the frame into the map's
  inferred graph (each detection's three super-types, its robot and the four inverse and super-property links to its
  frame and object; the frame's two super-types: 42 statements for 5 detections), the floor of the statements vimantic
  commits for a frame in all, each in a transaction;
- `aside`: `store`, with those entailments written as vimantic's reasoner writes them: gathered by a second thread
  for up to a second and bulk-loaded beside the committer when 4,000 or more wait (no transaction), or else
  committed with the next group; a frame's acknowledgement waits for its own statements, not for its entailments.
`GET /stats` says what the committing thread did: commits, statements, and its CPU and wall time inside the store.
No fusion, no validation, no reasoning: what the robots benchmark measures beyond these is vimantic's own work.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import queue
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import uvicorn
from pyoxigraph import RdfFormat, Store
from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import JSONResponse, PlainTextResponse
from starlette.routing import Route, WebSocketRoute
from starlette.websockets import WebSocket, WebSocketDisconnect

VM = "https://w3id.org/vimantic/ontology#"
XSD = "http://www.w3.org/2001/XMLSchema#"
GRAPH = "<https://w3id.org/vimantic/map/bench>"
INFERRED = "<https://w3id.org/vimantic/map/bench/inferred>"
TYPE = "<http://www.w3.org/1999/02/22-rdf-syntax-ns#type>"


@dataclass
class _Written:
    """What the floor last wrote that a later frame replaces."""

    counts: dict[tuple[str, int], int] = field(default_factory=dict)
    poses: dict[str, tuple[float, float]] = field(default_factory=dict)
    seen: dict[str, float] = field(default_factory=dict)


def _statements(message: dict[str, Any], written: _Written) -> tuple[list[str], list[str]]:
    """(deletes, inserts) for one frame, shaped like vimantic's: a frame node, 6 statements per detection, each
    object's count replaced, the robot's last-seen time replaced and its pose when it moved (like `kb.transaction`,
    which writes only the lines that changed)."""
    robot, seq = message["robot"], int(message["seq"])
    base = f"https://w3id.org/vimantic/map/bench/{robot}"
    frame = f"<{base}/frame/{seq}>"
    inserts = [
        f"{frame} <http://www.w3.org/1999/02/22-rdf-syntax-ns#type> <{VM}Frame> .",
        f"{frame} <http://www.w3.org/ns/prov#wasAttributedTo> <{base}> .",
        f'{frame} <{VM}seq> "{seq}"^^<{XSD}integer> .',
        f'{frame} <http://www.w3.org/ns/sosa/resultTime> "{message["stamp"]}"^^<{XSD}double> .',
        f'{frame} <{VM}pose> "{message["robot_pose"]["x"]} {message["robot_pose"]["y"]} 0 0" .',
        f'{frame} <{VM}arrival> "{seq}"^^<{XSD}integer> .',
    ]
    deletes: list[str] = []
    for index, det in enumerate(message["detections"]):
        node = f"<{base}/frame/{seq}/detection/{index}>"
        p = det["position"]
        inserts += [
            f"{node} <http://www.w3.org/1999/02/22-rdf-syntax-ns#type> <{VM}Detection> .",
            f"{node} <{VM}inFrame> {frame} .",
            f'{node} <{VM}detectedLabel> "{det["category"]}" .',
            f'{node} <{VM}score> "{det["score"]}"^^<{XSD}double> .',
            f'{node} <{VM}box> "{p["x"]} {p["y"]} {p["z"]} 0 0.1 0.1 0.1" .',
            f"{node} <{VM}isPartOf> <{base}/object/{index}> .",
        ]
        key = (robot, index)
        old = written.counts.get(key, 0)
        written.counts[key] = old + 1
        obj = f"<{base}/object/{index}>"
        if old:
            deletes.append(f'{obj} <{VM}nDetections> "{old}"^^<{XSD}integer> .')
        inserts.append(f'{obj} <{VM}nDetections> "{old + 1}"^^<{XSD}integer> .')
    robot_node = f"<{base}>"
    pose = (message["robot_pose"]["x"], message["robot_pose"]["y"])
    moved_from = written.poses.get(robot)
    if pose != moved_from:
        for axis, value, before in zip("xy", pose, moved_from or (None, None)):
            if before is not None:
                deletes.append(f'{robot_node} <{VM}{axis}> "{before}"^^<{XSD}double> .')
            inserts.append(f'{robot_node} <{VM}{axis}> "{value}"^^<{XSD}double> .')
        written.poses[robot] = pose
    if robot in written.seen:
        deletes.append(f'{robot_node} <{VM}lastSeen> "{written.seen[robot]}"^^<{XSD}double> .')
    inserts.append(f'{robot_node} <{VM}lastSeen> "{message["stamp"]}"^^<{XSD}double> .')
    written.seen[robot] = message["stamp"]
    return deletes, inserts


def _entailments(message: dict[str, Any]) -> list[str]:
    """What vimantic's reasoner infers for one frame of `_statements` (read off its inferred graph for such frames):
    8 statements per detection and 2 for the frame. The objects' own entailments come once per object, not per frame."""
    robot, seq = message["robot"], int(message["seq"])
    base = f"https://w3id.org/vimantic/map/bench/{robot}"
    frame = f"<{base}/frame/{seq}>"
    lines = [f"{frame} {TYPE} <http://www.w3.org/2002/07/owl#Thing> .", f"{frame} {TYPE} <http://www.w3.org/ns/sosa/ObservationCollection> ."]
    for index in range(len(message["detections"])):
        node = f"<{base}/frame/{seq}/detection/{index}>"
        obj = f"<{base}/object/{index}>"
        lines += [
            f"{node} {TYPE} <http://www.w3.org/2002/07/owl#Thing> .",
            f"{node} {TYPE} <http://www.w3.org/ns/prov#Entity> .",
            f"{node} {TYPE} <http://www.w3.org/ns/sosa/Observation> .",
            f"{node} <http://www.w3.org/ns/prov#wasAttributedTo> <{base}> .",
            f"{frame} <{VM}hasDetection> {node} .",
            f"{frame} <http://www.w3.org/ns/sosa/hasMember> {node} .",
            f"{obj} <{VM}isFormedBy> {node} .",
            f"{obj} <http://www.w3.org/ns/prov#wasDerivedFrom> {node} .",
        ]
    return lines


BULK_THRESHOLD = 4000
"""Entailments of one batch at or above which the `aside` floor bulk-loads them beside the committer, as vimantic's
reasoner does with a job's (`kb.writer`'s default `bulk_threshold`)."""
GATHER_S = 1.0
"""The longest the `aside` floor gathers entailments before it writes them: at 50 robots about 21,000, where a bulk
load costs least per statement (18 µs of CPU with RocksDB's own threads, against 25 µs for 4,000; vimantic's reasoning
jobs under that load wrote 14,000-176,000)."""


class Committer:
    """One thread commits the frames waiting in its queue as one SPARQL update (group commit), then acknowledges them.

    `entailments`: None (none are written), "same" (in the same update as their frames) or "aside" (a second thread
    gathers them for up to `GATHER_S` and bulk-loads them beside the committer when `BULK_THRESHOLD` or more wait,
    or else hands them to the committer's next update: the way vimantic's reasoner writes them)."""

    def __init__(self, store: Store, *, entailments: str | None = None, bulk_threshold: int = BULK_THRESHOLD) -> None:
        self.store = store
        self.entailments = entailments
        self.bulk_threshold = bulk_threshold
        self.jobs: queue.Queue[tuple[dict[str, Any], Any] | None] = queue.Queue()
        """Frames with what acknowledges them; None only wakes the committer for the entailments handed to it."""
        self.written = _Written()
        self.stats = {"commits": 0, "statements": 0, "commit_cpu_s": 0.0, "commit_wall_s": 0.0, "entailments": 0, "bulk_loads": 0, "bulk_statements": 0, "bulk_cpu_s": 0.0}
        """What the committing thread did (its CPU and wall time inside `Store.update`, the statements it wrote) and
        what the loader bulk-loaded beside it."""
        self._gathered: queue.Queue[list[str]] = queue.Queue()
        self._handed: list[str] = []
        self._handed_lock = threading.Lock()
        threading.Thread(target=self._run, daemon=True).start()
        if entailments == "aside":
            threading.Thread(target=self._load_aside, daemon=True).start()

    def _run(self) -> None:
        while True:
            taken = [self.jobs.get()]
            while len(taken) < 256:
                try:
                    taken.append(self.jobs.get_nowait())
                except queue.Empty:
                    break
            group = [job for job in taken if job is not None]
            deletes: list[str] = []
            inserts: list[str] = []
            inferred: list[str] = []
            for message, _ in group:
                d, i = _statements(message, self.written)
                deletes += d
                inserts += i
                if self.entailments == "same":
                    inferred += _entailments(message)
            with self._handed_lock:
                inferred += self._handed
                self._handed = []
            if not group and not inferred:
                continue
            operations = []
            if deletes:
                operations.append("DELETE DATA { GRAPH " + GRAPH + " {\n" + "\n".join(deletes) + "\n} }")
            blocks = "GRAPH " + GRAPH + " {\n" + "\n".join(inserts) + "\n}"
            if inferred:
                blocks += " GRAPH " + INFERRED + " {\n" + "\n".join(inferred) + "\n}"
            operations.append("INSERT DATA { " + blocks + " }")
            cpu, wall = time.thread_time(), time.perf_counter()
            self.store.update(" ;\n".join(operations))
            self.stats["commit_cpu_s"] += time.thread_time() - cpu
            self.stats["commit_wall_s"] += time.perf_counter() - wall
            self.stats["commits"] += 1
            self.stats["statements"] += len(deletes) + len(inserts) + len(inferred)
            self.stats["entailments"] += len(inferred)
            if self.entailments == "aside" and group:
                self._gathered.put([line for message, _ in group for line in _entailments(message)])
            for message, done in group:
                done(message["seq"])

    def _load_aside(self) -> None:
        while True:
            lines = self._gathered.get()
            deadline = time.monotonic() + GATHER_S
            while (left := deadline - time.monotonic()) > 0:
                try:
                    lines += self._gathered.get(timeout=left)
                except queue.Empty:
                    break
            if len(lines) < self.bulk_threshold:
                with self._handed_lock:
                    self._handed += lines
                self.jobs.put(None)  # wake the committer, should no frame come
                continue
            cpu = time.thread_time()
            graph = INFERRED + " .\n"
            self.store.bulk_load("".join(line[:-1] + graph for line in lines), format=RdfFormat.N_QUADS)
            self.stats["bulk_cpu_s"] += time.thread_time() - cpu
            self.stats["bulk_loads"] += 1
            self.stats["bulk_statements"] += len(lines)
            self.stats["entailments"] += len(lines)


def app(mode: str, data: str | None, bulk_threshold: int = BULK_THRESHOLD) -> Starlette:
    entailments = {"store": None, "entailed": "same", "aside": "aside"}
    committer = Committer(Store(data), entailments=entailments[mode], bulk_threshold=bulk_threshold) if mode in entailments else None

    async def robot(ws: WebSocket) -> None:
        await ws.accept()
        await ws.send_text(json.dumps({"type": "hello", "max_in_flight": 64}))
        loop = asyncio.get_running_loop()

        def acknowledge(seq: int) -> None:
            loop.call_soon_threadsafe(lambda: asyncio.ensure_future(ws.send_text(json.dumps({"ack": seq}))))

        try:
            while True:
                message = json.loads(await ws.receive_text())
                if message.get("type") != "detections":
                    continue
                if committer is None:
                    await ws.send_text(json.dumps({"ack": message["seq"]}))
                else:
                    committer.jobs.put((message, acknowledge))
        except WebSocketDisconnect:
            pass

    async def healthz(_: Request) -> PlainTextResponse:
        return PlainTextResponse("ok")

    async def stats(_: Request) -> JSONResponse:
        return JSONResponse(committer.stats if committer is not None else {})

    routes = [WebSocketRoute("/maps/{map}/robots/{robot}", robot), Route("/healthz", healthz), Route("/stats", stats)]
    return Starlette(routes=routes)


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m bench.ack_floor", description=__doc__)
    parser.add_argument("--port", type=int, required=True)
    parser.add_argument("--mode", choices=("ack", "store", "entailed", "aside"), required=True)
    parser.add_argument("--data")
    parser.add_argument("--bulk-threshold", type=int, default=BULK_THRESHOLD, help="aside: the fewest entailments bulk-loaded")
    args = parser.parse_args()
    uvicorn.run(app(args.mode, args.data, args.bulk_threshold), host="127.0.0.1", port=args.port, log_level="warning", ws="websockets-sansio",
                ws_per_message_deflate=False)


if __name__ == "__main__":
    main()
