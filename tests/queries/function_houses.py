"""A furnished flat for the function tasks (find-for, ask), filled through real ingestion.

Objects are placed by a mapping robot whose frames have increasing stamps (each detection is a new observation).
"""

from __future__ import annotations

import itertools

from tests.helpers import detection
from tests.queries.houses import BATHS_AND_BEDS, House
from vimantic.service import Service

LARGE = (0.5, 0.4, 0.2)

FURNITURE: list[tuple[str, float, float, tuple[float, float, float]]] = [
    ("sink", 8.5, 1.5, LARGE),  # bath_near
    ("sink", 8.5, 10.5, LARGE),  # bath_far
    ("bottle", 7.0, 10.5, (0.08, 0.08, 0.25)),  # bath_far
    ("cup", 2.5, 6.5, (0.08, 0.08, 0.1)),  # bed_b
    ("apple", 3.0, 3.0, (0.08, 0.08, 0.08)),  # bed_a
    ("bed", 1.5, 6.0, (2.0, 1.6, 0.5)),  # bed_b
]
"""(category, x, y, size): what the flat holds. No hair drier, no microwave, no oven."""


class Flat:
    """BATHS_AND_BEDS (tests.queries.houses) as map `map_id`, furnished, with robot r1 in the corridor and r2 in bed_a."""

    def __init__(self, service: Service, map_id: str = "flat") -> None:
        self.house = House(service, map_id, BATHS_AND_BEDS)
        self._stamps = itertools.count(1000)
        for category, x, y, size in FURNITURE:
            self.put(category, x, y, size=size)
        self.house.robot("r1", 5.0, 11.0)
        self.house.robot("r2", 2.0, 1.0)

    def put(self, category: str, x: float, y: float, z: float = 0.8, *, size: tuple[float, float, float] = (0.08, 0.08, 0.25), n: int = 3) -> None:
        self.house.ingest(*(
            {"type": "detections", "robot": "mapper", "seq": next(self.house._seq), "stamp": float(next(self._stamps)), "frame": "map",
             "detections": [detection(category, x, y, z, score=0.9, size=size)]}
            for _ in range(n)
        ))
