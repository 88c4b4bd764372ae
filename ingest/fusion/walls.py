"""The walls of a map layout as segments, for line-of-sight tests: room borders with an opening at every door.

Computed from the layout record alone (room polygons and door points), in the same way as the simulator's
`vimantic.simulator.walls` does from a layout document, but kept here because ingestion may not import the
composition root. A border shared by two rooms is kept once; each door cuts an opening of `door_width` into every
border it lies on.

>>> from kb.records import DoorRecord, LayoutRecord, RoomRecord
>>> layout = LayoutRecord(rooms=(RoomRecord("a", ((0, 0), (2, 0), (2, 2), (0, 2))), RoomRecord("b", ((2, 0), (4, 0), (4, 2), (2, 2)))),
...                       doors=(DoorRecord(("a", "b"), (2.0, 1.0)),))
>>> walls = Walls(layout, door_width=0.8)
>>> walls.blocks(1.0, 1.0, 3.0, 1.0), walls.blocks(1.0, 0.3, 3.0, 0.3), walls.blocks(0.5, 0.5, 1.5, 1.5)
(False, True, False)
"""

from __future__ import annotations

import math

from kb.records import LayoutRecord

_ON_WALL = 1e-3


class Walls:
    """Wall segments with their bounding boxes, and a crossing test."""

    def __init__(self, layout: LayoutRecord, door_width: float = 0.8) -> None:
        doors = [door.at for door in layout.doors]
        seen: set[tuple[float, float, float, float]] = set()
        segments: list[tuple[float, float, float, float]] = []
        for room in layout.rooms:
            points = list(room.polygon)
            for (x0, y0), (x1, y1) in zip(points, points[1:] + points[:1]):
                key = _key(x0, y0, x1, y1)
                if key in seen:
                    continue
                seen.add(key)
                segments.extend(_cut(x0, y0, x1, y1, doors, door_width / 2))
        self.segments = [(x0, y0, x1, y1, min(x0, x1), max(x0, x1), min(y0, y1), max(y0, y1)) for x0, y0, x1, y1 in segments]

    def __len__(self) -> int:
        return len(self.segments)

    def blocks(self, x0: float, y0: float, x1: float, y1: float) -> bool:
        """Whether the segment from (x0, y0) to (x1, y1) crosses a wall (touching one at an end point does not)."""
        low_x, high_x = (x0, x1) if x0 < x1 else (x1, x0)
        low_y, high_y = (y0, y1) if y0 < y1 else (y1, y0)
        rx, ry = x1 - x0, y1 - y0
        for ax, ay, bx, by, min_x, max_x, min_y, max_y in self.segments:
            if max_x < low_x or min_x > high_x or max_y < low_y or min_y > high_y:
                continue
            sx, sy = bx - ax, by - ay
            denominator = rx * sy - ry * sx
            if abs(denominator) < 1e-12:
                continue  # parallel: a line of sight along a wall is not blocked by it
            ox, oy = ax - x0, ay - y0
            t = (ox * sy - oy * sx) / denominator
            u = (ox * ry - oy * rx) / denominator
            if 1e-9 < t < 1 - 1e-9 and 0.0 <= u <= 1.0:
                return True
        return False


def _key(x0: float, y0: float, x1: float, y1: float) -> tuple[float, float, float, float]:
    a, b = (round(x0, 6), round(y0, 6)), (round(x1, 6), round(y1, 6))
    return (*a, *b) if a <= b else (*b, *a)


def _cut(x0: float, y0: float, x1: float, y1: float, doors: list[tuple[float, float]], half: float) -> list[tuple[float, float, float, float]]:
    """The pieces of the wall from (x0, y0) to (x1, y1) left once every door on it has its opening."""
    length = math.hypot(x1 - x0, y1 - y0)
    if length == 0.0:
        return []
    ux, uy = (x1 - x0) / length, (y1 - y0) / length
    openings = []
    for px, py in doors:
        along = (px - x0) * ux + (py - y0) * uy
        across = abs((px - x0) * uy - (py - y0) * ux)
        if across <= _ON_WALL and -_ON_WALL <= along <= length + _ON_WALL:
            openings.append((along - half, along + half))
    pieces, start = [], 0.0
    for low, high in sorted(openings):
        if low > start:
            pieces.append((start, min(low, length)))
        start = max(start, high)
    if start < length:
        pieces.append((start, length))
    return [(x0 + ux * a, y0 + uy * a, x0 + ux * b, y0 + uy * b) for a, b in pieces if b - a > 1e-9]
