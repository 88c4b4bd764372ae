"""The floor under the robots benchmark: the least a Python service on this stack must do per frame, and no more.

`python -m bench.ack_floor --port P --mode ack|store [--data DIR]` serves `WS /maps/{map}/robots/{robot}` on the same
stack as `vimantic serve` (uvicorn, the sans-I/O websockets protocol, no compression) and speaks enough of its v1
protocol for `vimantic.client.RobotClient`: a hello, then `{"ack": seq}` for each detections frame.
- `ack`: parse the frame's JSON and acknowledge it at once (the transport's floor);
- `store`: also write what vimantic writes for it (the frame, its detections, the objects' counts and the robot's
  last-seen time: 48 statement writes for 5 detections from a robot standing still, where vimantic's are 54) into an on-disk pyoxigraph store, committed in groups by one thread, the same SPARQL
  update form as `kb.transaction`, and acknowledge once committed (the store's floor).
No fusion, no validation, no reasoning: what the robots benchmark measures beyond these is vimantic's own work.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import queue
import threading
from dataclasses import dataclass, field
from typing import Any

import uvicorn
from pyoxigraph import Store
from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import PlainTextResponse
from starlette.routing import Route, WebSocketRoute
from starlette.websockets import WebSocket, WebSocketDisconnect

VM = "https://w3id.org/vimantic/ontology#"
XSD = "http://www.w3.org/2001/XMLSchema#"
GRAPH = "<https://w3id.org/vimantic/map/bench>"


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


class Committer:
    """One thread commits the frames waiting in its queue as one SPARQL update (group commit), then acknowledges them."""

    def __init__(self, store: Store) -> None:
        self.store = store
        self.jobs: queue.Queue[tuple[dict[str, Any], Any]] = queue.Queue()
        self.written = _Written()
        threading.Thread(target=self._run, daemon=True).start()

    def _run(self) -> None:
        while True:
            group = [self.jobs.get()]
            while len(group) < 256:
                try:
                    group.append(self.jobs.get_nowait())
                except queue.Empty:
                    break
            deletes: list[str] = []
            inserts: list[str] = []
            for message, _ in group:
                d, i = _statements(message, self.written)
                deletes += d
                inserts += i
            operations = []
            if deletes:
                operations.append("DELETE DATA { GRAPH " + GRAPH + " {\n" + "\n".join(deletes) + "\n} }")
            operations.append("INSERT DATA { GRAPH " + GRAPH + " {\n" + "\n".join(inserts) + "\n} }")
            self.store.update(" ;\n".join(operations))
            for message, done in group:
                done(message["seq"])


def app(mode: str, data: str | None) -> Starlette:
    committer = Committer(Store(data)) if mode == "store" else None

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

    return Starlette(routes=[WebSocketRoute("/maps/{map}/robots/{robot}", robot), Route("/healthz", healthz)])


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m bench.ack_floor", description=__doc__)
    parser.add_argument("--port", type=int, required=True)
    parser.add_argument("--mode", choices=("ack", "store"), required=True)
    parser.add_argument("--data")
    args = parser.parse_args()
    uvicorn.run(app(args.mode, args.data), host="127.0.0.1", port=args.port, log_level="warning", ws="websockets-sansio",
                ws_per_message_deflate=False)


if __name__ == "__main__":
    main()
