"""The room locator's fast path (bounding boxes, exact for axis-aligned rectangles) answers what shapely answers.

The reference is the locator as it was: an STRtree query with the `intersects` predicate, the lowest layout index
among the hits. Points are drawn at random and on every edge and corner, where rounding would show.
"""

from __future__ import annotations

import random

from shapely import Point, Polygon, STRtree

from ingest.rooms import RoomLocator
from kb.records import LayoutRecord, RoomRecord

ROOMS = (
    RoomRecord("living", ((0, 0), (6.3, 0), (6.3, 4.1), (0, 4.1))),
    RoomRecord("kitchen", ((6.3, 0), (9.7, 0), (9.7, 4.1), (6.3, 4.1))),  # shares a wall with the living room
    RoomRecord("hall", ((0, 4.1), (4, 4.1), (4, 5.1), (1, 5.1), (1, 7.3), (0, 7.3))),  # an L
    RoomRecord("bath", ((4, 4.1), (6.5, 4.6), (6, 7), (3.5, 6.5))),  # a rotated square
    RoomRecord("closet", ((6.5, 4.6), (9.7, 4.1), (9.7, 7))),  # a triangle
    RoomRecord("nook", ((1, 5.1), (2.2, 5.1), (2.2, 6.05), (1, 6.05))),  # a rectangle inside the L's bounding box
    RoomRecord("store", ((2.2, 6.05), (3.3, 6.05), (3.3, 5.1), (2.2, 5.1))),  # a rectangle listed clockwise
)


def test_every_point_is_located_as_shapely_locates_it() -> None:
    rng = random.Random(11)
    points = [(rng.uniform(-1, 11), rng.uniform(-1, 8)) for _ in range(3000)]
    for room in ROOMS:
        corners = list(room.polygon)
        points += corners
        for (ax, ay), (bx, by) in zip(corners, corners[1:] + corners[:1], strict=True):
            points += [(ax + t * (bx - ax), ay + t * (by - ay)) for t in (0.25, 0.5, 0.1 * rng.random())]
    locator = RoomLocator(LayoutRecord(rooms=ROOMS))
    polygons = [Polygon(room.polygon) for room in ROOMS]
    tree = STRtree(polygons)
    for x, y in points:
        hits = tree.query(Point(x, y), predicate="intersects")
        expected = ROOMS[int(min(hits))].id if len(hits) else None
        assert locator.locate(x, y) == expected, (x, y)
    assert locator.locate(6.3, 2.0) == "living"  # on the shared wall: the first room of the layout
