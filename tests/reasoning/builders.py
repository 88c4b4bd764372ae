"""A two-room map and detections placed in the map frame, for the reasoning tests."""

from __future__ import annotations

import json
from typing import Any

from ingest import LayoutIn
from ingest.parse import parse_body
from kb.iris import MapIris
from tests.helpers import detection, detections_message
from vimantic.service import Service

ROOMS: dict[str, Any] = {
    "rooms": [
        {"id": "bath", "polygon": [[0, 0], [3, 0], [3, 3], [0, 3]]},
        {"id": "bed", "polygon": [[3, 0], [7, 0], [7, 3], [3, 3]]},
    ],
    "doors": [{"rooms": ["bath", "bed"], "at": [3, 1.5]}],
}
# Where each class stands (x, y) and its size, away from the others so that detections fuse per object.
PLACES: dict[str, tuple[float, float, tuple[float, float, float]]] = {
    "toilet": (1.0, 1.0, (0.65, 0.4, 0.78)),
    "sink": (2.2, 2.4, (0.45, 0.5, 0.2)),
    "toothbrush": (2.4, 2.6, (0.02, 0.02, 0.19)),
    "bed": (5.0, 1.5, (2.0, 1.4, 0.5)),
    "book": (6.2, 0.5, (0.18, 0.25, 0.03)),
    "toilet-in-bed": (4.0, 2.5, (0.65, 0.4, 0.78)),
}


def new_map(service: Service, map_id: str = "home") -> MapIris:
    service.ingestion.put_map(map_id, LayoutIn.model_validate(ROOMS)).result()
    return MapIris.of(map_id)


def see(service: Service, map_id: str, place: str, times: int, *, start_seq: int, score: float = 0.9, robot: str = "r1") -> int:
    """Ingest `times` frames each with one detection of the object at `place`; returns the next free seq."""
    x, y, size = PLACES[place]
    label = place.split("-")[0]
    messages = [
        detections_message(start_seq + i, detection(label, x, y, size[2] / 2, score=score, size=size), robot=robot, frame="map", pose=(x - 0.5, y, 0.0))
        for i in range(times)
    ]
    parsed, rejected = parse_body("\n".join(json.dumps(m) for m in messages).encode())
    service.ingestion.ingest(map_id, parsed, rejected=rejected).result()
    return start_seq + times
