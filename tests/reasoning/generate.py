"""Generated maps for the owlrl-equivalence tests and the reasoning benchmark: real statements, random content.

A map is built from records with `kb.mapping`, the same functions ingestion writes with, so the generated A-box
has exactly the shape of a live map: a house with rooms and doors, robots, frames, detections (fused or filtered
out) and objects located in rooms, some of them confirmed (count >= gamma).
"""

from __future__ import annotations

import random
from dataclasses import dataclass

from kb import mapping
from kb import vocabulary as v
from kb.iris import MapIris
from kb.records import Box, DetectionRecord, DoorRecord, FrameRecord, LayoutRecord, MapSettings, ObjectRecord, Pose, RobotRecord, RoomRecord
from reasoning.terms import Triple3, canonical

OBJECT_CLASSES = (
    "Toilet", "Bed", "Couch", "Oven", "Refrigerator", "Microwave", "Toaster", "Sink", "Chair", "DiningTable", "Tv",
    "Bottle", "Cup", "Book", "PottedPlant", "Clock", "Toothbrush", "Laptop", "Remote", "Bowl", "Banana",
)


@dataclass(frozen=True)
class GeneratedMap:
    map_id: str
    lines: list[str]
    """The A-box as N-Triples lines, as ingestion writes them."""

    def triples(self) -> list[Triple3]:
        """The A-box in Oxigraph's serialisation (as read back from a store)."""
        return canonical(self.lines)


def generate_map(seed: int, *, rooms: int = 4, objects: int = 8, detections: int = 40, robots: int = 1, map_id: str | None = None) -> GeneratedMap:
    """A random map of the given size; the same seed gives the same map."""
    rng = random.Random(seed)
    map_id = map_id or f"gen-{seed}"
    iris = MapIris.of(map_id)
    room_records = tuple(
        RoomRecord(id=f"room{i}", polygon=((4.0 * i, 0.0), (4.0 * i + 4, 0.0), (4.0 * i + 4, 3.0), (4.0 * i, 3.0)),
                   category=f"{v.VM}Kitchen" if i == 0 and rng.random() < 0.3 else None)
        for i in range(rooms)
    )
    doors = tuple(DoorRecord(rooms=(f"room{i}", f"room{i + 1}"), at=(4.0 * i + 4, 1.5)) for i in range(rooms - 1))
    lines = [*mapping.house_statements(iris), *mapping.settings_statements(iris, MapSettings()),
             *mapping.layout_statements(iris, LayoutRecord(room_records, doors))]
    counts = [0] * objects
    seq = 0
    names = [f"robot-{r + 1}" for r in range(robots)]
    for d in range(detections):
        robot = names[d % robots]
        if d % 3 == 0 or seq == 0:
            seq += 1
            lines += mapping.frame_statements(iris, FrameRecord(robot, seq, 1000.0 + seq, Pose(rng.uniform(0, 4 * rooms), 1.5, 0.0, 0.0)))
        number = rng.randrange(objects) + 1 if rng.random() < 0.85 else None
        if number is not None:
            counts[number - 1] += 1
        box = Box(rng.uniform(0, 4 * rooms), rng.uniform(0, 3), 0.5, 0.0, 0.3, 0.3, 0.3)
        lines += mapping.detection_statements(
            iris,
            DetectionRecord(robot, seq, d, "thing", round(rng.uniform(0.8, 1.0), 3), box, number,
                            None if number is not None else "low-score", '{"bottle":0.9}' if rng.random() < 0.2 else None),
        )
    for n in range(1, objects + 1):
        cls = rng.choice(OBJECT_CLASSES)
        room = rng.randrange(rooms) if rng.random() < 0.95 else None
        if n == 1:  # every map has a toilet in a room, so that a crisp category can follow
            cls, room = "Toilet", rooms - 1
        lines += mapping.object_statements(
            iris,
            ObjectRecord(n, f"{v.VM}{cls}", Box(4.0 * (room or 0) + 2, 1.5, 0.5, 0.0, 0.3, 0.3, 0.3), round(rng.uniform(0.8, 1.0), 3),
                         max(counts[n - 1], 1), 1000.0, 1000.0 + n, None if room is None else f"room{room}"),
        )
    for name in names:
        lines += mapping.robot_statements(iris, RobotRecord(name, Pose(1.0, 1.0, 0.0, 0.0), 1000.0 + seq))
    return GeneratedMap(map_id, lines)
