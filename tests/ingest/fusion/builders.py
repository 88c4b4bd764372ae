"""Hand-built detection sequences for the fusion tests: an open room, a robot with a camera, looks at objects."""

from __future__ import annotations

import itertools
import math
from typing import Any

from ingest import Ingestion, parse_body
from kb import KnowledgeBase, maps
from kb.iris import MapIris
from kb.records import ObjectRecord
from tests.helpers import layout, ndjson

MAP = "fusion"
# One open room (12 × 8 m): nothing hides anything.
OPEN_ROOM: dict[str, Any] = {"rooms": [{"id": "hall", "polygon": [[-6, -4], [6, -4], [6, 4], [-6, 4]]}], "doors": []}
# Two rooms with a wall at x = 2 and a door at its far end (2, 3.5).
WALLED: dict[str, Any] = {
    "rooms": [
        {"id": "west", "polygon": [[-4, -4], [2, -4], [2, 4], [-4, 4]]},
        {"id": "east", "polygon": [[2, -4], [8, -4], [8, 4], [2, 4]]},
    ],
    "doors": [{"rooms": ["west", "east"], "at": [2, 3.5]}],
}
CAMERA = {"yaw": 0.0, "z": 1.0, "hfov": 1.01, "vfov": 0.79, "min_range": 0.45, "max_range": 4.5}
CHAIR = (0.5, 0.5, 0.9)


class Robots:
    """Sends detections messages to one map: each robot's sequence numbers and stamps go up by themselves."""

    def __init__(self, ingestion: Ingestion, plan: dict[str, Any] | None = None, *, map_id: str = MAP, **settings: Any) -> None:
        self.ingestion = ingestion
        self.map_id = map_id
        body = dict(plan or OPEN_ROOM)
        if settings:
            body["settings"] = settings
        ingestion.put_map(map_id, layout(body)).result()
        self._seq: dict[str, itertools.count[int]] = {}
        self.stamp = 1000.0

    def look(self, *detections: dict[str, Any], robot: str = "r1", pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
             camera: dict[str, float] | None = CAMERA, frame: str = "robot", dt: float = 0.5) -> dict[str, Any]:
        """One detections message (a camera frame); `detections` in the robot frame unless `frame` is "map"."""
        self.stamp += dt
        seq = next(self._seq.setdefault(robot, itertools.count(1)))
        message: dict[str, Any] = {"type": "detections", "robot": robot, "seq": seq, "stamp": self.stamp, "frame": frame,
                                   "detections": list(detections)}
        if frame == "robot" or pose is not None:
            message["robot_pose"] = {"x": pose[0], "y": pose[1], "z": 0.0, "yaw": pose[2]}
        if camera is not None:
            message["camera"] = camera
        return message

    def send(self, *messages: dict[str, Any]) -> None:
        parsed, rejected = parse_body(ndjson(*messages))
        assert not rejected, rejected
        self.ingestion.ingest(self.map_id, parsed).result(30)

    def objects(self) -> list[ObjectRecord]:
        """Every object of the map, shown or not, as stored."""
        return maps.read_objects(self.ingestion.kb, MapIris.of(self.map_id))

    def shown(self) -> list[ObjectRecord]:
        return [o for o in self.objects() if o.shown]


def thing(category: str, x: float, y: float = 0.0, z: float = 0.45, *, score: float = 0.9, size: tuple[float, float, float] = CHAIR,
          yaw: float = 0.0, scores: dict[str, float] | None = None) -> dict[str, Any]:
    """A detection (robot frame)."""
    det: dict[str, Any] = {"category": category, "score": score, "position": {"x": x, "y": y, "z": z}, "yaw": yaw,
                           "size": {"x": size[0], "y": size[1], "z": size[2]}}
    if scores is not None:
        det["scores"] = scores
    return det


def objects(kb: KnowledgeBase) -> list[ObjectRecord]:
    """Every object of the map, shown or not, as stored."""
    return maps.read_objects(kb, MapIris.of(MAP))


def shown(kb: KnowledgeBase) -> list[ObjectRecord]:
    return [o for o in objects(kb) if o.shown]


def local(name: str) -> str:
    return name.rsplit("#", 1)[-1]


def distance(a: ObjectRecord, x: float, y: float) -> float:
    return math.hypot(a.box.x - x, a.box.y - y)
