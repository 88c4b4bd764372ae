"""Small builders shared by tests: layouts and v1 messages; and waiting for state no event announces."""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable
from typing import Any

from pyoxigraph import NamedNode

from ingest import LayoutIn
from kb import KnowledgeBase
from kb.iris import MapIris

TWO_ROOMS: dict[str, Any] = {
    "rooms": [
        {"id": "kitchen1", "polygon": [[0, 0], [4, 0], [4, 3], [0, 3]]},
        {"id": "corridor1", "polygon": [[4, 0], [6, 0], [6, 3], [4, 3]]},
    ],
    "doors": [{"rooms": ["kitchen1", "corridor1"], "at": [4, 1.5]}],
}


def eventually(check: Callable[[], bool], timeout: float = 15.0) -> bool:
    """For state no event announces (a disconnect seen by the server, a background thread's work): look again
    until it holds, or `timeout` seconds pass; whether it held."""
    deadline = time.monotonic() + timeout
    pause = threading.Event()
    while time.monotonic() < deadline:
        if check():
            return True
        pause.wait(0.02)
    return check()


def layout(data: dict[str, Any] | None = None) -> LayoutIn:
    return LayoutIn.model_validate(data or TWO_ROOMS)


def detection(category: str = "bottle", x: float = 1.0, y: float = 0.0, z: float = 0.7, *, score: float = 0.9,
              yaw: float = 0.0, size: tuple[float, float, float] = (0.08, 0.08, 0.25), **extra: Any) -> dict[str, Any]:
    return {"category": category, "score": score, "position": {"x": x, "y": y, "z": z}, "yaw": yaw,
            "size": {"x": size[0], "y": size[1], "z": size[2]}, **extra}


def detections_message(seq: int, *dets: dict[str, Any], robot: str = "r1", stamp: float | None = None,
                       pose: tuple[float, float, float] | None = (1.0, 1.0, 0.0), frame: str = "robot") -> dict[str, Any]:
    message: dict[str, Any] = {"type": "detections", "robot": robot, "seq": seq, "stamp": stamp if stamp is not None else 1000.0 + seq,
                               "frame": frame, "detections": list(dets)}
    if pose is not None:
        message["robot_pose"] = {"x": pose[0], "y": pose[1], "z": 0.0, "yaw": pose[2]}
    return message


def localization(seq: int, x: float, y: float, yaw: float = 0.0, *, robot: str = "r1", stamp: float | None = None) -> dict[str, Any]:
    return {"type": "localization", "robot": robot, "seq": seq, "stamp": stamp if stamp is not None else 1000.0 + seq,
            "pose": {"x": x, "y": y, "z": 0.0, "yaw": yaw}}


def ndjson(*messages: dict[str, Any]) -> bytes:
    return "\n".join(json.dumps(m) for m in messages).encode()


def map_statements(kb: KnowledgeBase, map_id: str) -> set[str]:
    """Every statement of a map's graph, as N-Triples text, to compare the store before and after."""
    graph = NamedNode(MapIris.of(map_id).graph)
    return {f"{q.subject} {q.predicate} {q.object}" for q in kb.store.quads_for_pattern(None, None, None, graph)}
