"""A hand-built map where each cause of error the report manager names occurs once, and its ground truth.

The map is BEHIND_A_WALL in the paper's mode (score ≥ 0.8, ≤ 2 m from the robot, merge within 0.1 m, shown at γ = 2),
filled by detections in the map frame from robots r1 and r2 (which never localize: no range check), one detection
a frame, sequence numbers counting from 1 in the order below, stamps 1000 + seq:
- bed_0: seen twice by r1 as a bed: right;
- chair_0: seen three times as a couch (r1 twice, r2 once): the couch is a wrong object (a label confusion) and
  chair_0 is undetected (fused into the couch);
- chair_1: seen twice at its place, and twice 0.65 m further north (0.15 m from its box, within the criterion): the
  second chair is a duplicate of the first;
- a vase where nothing is, seen three times by r1: a phantom;
- bottle_0: seen three times with score 0.5 (low score) and once by r3 standing 3 m away (too far): filtered;
- cup_0: seen once, below γ;
- bowl_0: seen twice, then a person removes the bowl: removed;
- tv_0: never seen;
- dining_table_0: never seen, though bottle_1 standing on it is (twice, right): the bottle's detections touch the
  table's box but are not the table's;
- book_0: seen twice 0.35 m east of it (0.27 m between the boxes, beyond the criterion): the book is misplaced, and
  book_0 undetected;
- remote_0 and remote_1, 0.15 m apart: each seen twice at its place, but the detections' boxes are 0.07 m apart, so
  the paper's rules merge them into one object, which matches one of them: the other is undetected (merged).
"""

from __future__ import annotations

import itertools
from typing import Any

from queries.objects import list_objects
from tests.helpers import detection, detections_message
from tests.queries.houses import BEHIND_A_WALL, House
from vimantic.service import Service

CHAIR = (0.5, 0.5, 0.9)
TABLE = (1.2, 0.8, 0.8)


def _object(id_: str, category: str, x: float, y: float, z: float, size: tuple[float, float, float] = (0.08, 0.08, 0.25)) -> dict[str, Any]:
    return {"id": id_, "category": category, "position": {"x": x, "y": y, "z": z}, "yaw": 0.0, "size": {"x": size[0], "y": size[1], "z": size[2]}}


TRUTH: dict[str, Any] = {
    "map": "errs",
    "objects": [
        _object("bed_0", "bed", 2.0, 2.0, 0.3, (2.0, 1.6, 0.6)),
        _object("chair_0", "chair", 5.0, 1.0, 0.45, CHAIR),
        _object("chair_1", "chair", 6.0, 1.0, 0.45, CHAIR),
        _object("bottle_0", "bottle", 3.0, 4.0, 0.8),
        _object("cup_0", "cup", 6.0, 5.0, 0.8),
        _object("bowl_0", "bowl", 1.0, 3.5, 0.8),
        _object("tv_0", "tv", 7.0, 4.0, 1.0, (0.1, 1.0, 0.6)),
        _object("dining_table_0", "dining table", 6.5, 3.0, 0.4, TABLE),
        _object("bottle_1", "bottle", 6.5, 3.0, 0.925),
        _object("book_0", "book", 2.0, 5.5, 0.8),
        _object("remote_0", "remote", 7.5, 5.5, 0.8),
        _object("remote_1", "remote", 7.5, 5.65, 0.8),
    ],
}


def furnish(service: Service, map_id: str = "errs") -> House:
    """The map of the module docstring; returns its House (the bowl already removed)."""
    house = House(service, map_id, BEHIND_A_WALL)
    seq = itertools.count(1)

    def seen(robot: str, category: str, x: float, y: float, z: float, n: int, *, score: float = 0.9, size: tuple[float, float, float] = (0.08, 0.08, 0.25)) -> list[dict[str, Any]]:
        return [detections_message(next(seq), detection(category, x, y, z, score=score, size=size), robot=robot, frame="map", pose=None) for _ in range(n)]

    house.ingest(
        *seen("r1", "bed", 2.0, 2.0, 0.3, 2, size=(2.0, 1.6, 0.6)),  # 1
        *seen("r1", "couch", 5.0, 1.0, 0.45, 2, score=0.85, size=CHAIR),  # 2
        *seen("r2", "couch", 5.05, 1.0, 0.45, 1, score=0.95, size=CHAIR),
        *seen("r1", "chair", 6.0, 1.0, 0.45, 2, size=CHAIR),  # 3
        *seen("r2", "chair", 6.0, 1.65, 0.45, 2, size=CHAIR),  # 4
        *seen("r1", "vase", 1.0, 5.0, 0.8, 3),  # 5
        *seen("r1", "bottle", 3.0, 4.0, 0.8, 3, score=0.5),
        detections_message(next(seq), detection("bottle", 3.0, 0.0, 0.8), robot="r3", pose=(0.0, 4.0, 0.0)),  # 3 m ahead
        *seen("r2", "cup", 6.0, 5.0, 0.8, 1),  # 6
        *seen("r2", "bottle", 6.5, 3.0, 0.925, 2),  # 7
        *seen("r1", "bowl", 1.0, 3.5, 0.8, 2),  # 8
        *seen("r1", "book", 2.35, 5.5, 0.8, 2),  # 9
        *seen("r1", "remote", 7.5, 5.5, 0.8, 2),  # 10
        *seen("r1", "remote", 7.5, 5.65, 0.8, 2),
    )
    bowl = next(o.id for o in list_objects(service.kb, service.objects, map_id, category="bowl"))
    service.ingestion.delete_object(map_id, bowl).result()
    return house
