"""Which room an object is in: point-in-polygon over the layout's rooms."""

from __future__ import annotations

from shapely import Polygon, intersects_xy, prepare

from kb.records import LayoutRecord


class RoomLocator:
    """Finds the room whose polygon holds a point.

    >>> from kb.records import RoomRecord
    >>> rooms = RoomLocator(LayoutRecord(rooms=(RoomRecord("kitchen1", ((0, 0), (4, 0), (4, 3), (0, 3))),)))
    >>> rooms.locate(1.0, 1.0), rooms.locate(9.0, 9.0)
    ('kitchen1', None)
    """

    def __init__(self, layout: LayoutRecord) -> None:
        self._ids = [room.id for room in layout.rooms]
        self._polygons = [Polygon(room.polygon) for room in layout.rooms]
        # Fusion locates every touched object after every batch: a point is tested against each room's bounding
        # box in Python first; a room that is its bounding box (an axis-aligned rectangle, most rooms) holds the
        # point exactly when the box does (its boundary included, as shapely's `intersects`); other rooms ask shapely.
        self._rooms: list[tuple[str, float, float, float, float, Polygon | None]] = []
        for room_id, polygon in zip(self._ids, self._polygons, strict=True):
            minx, miny, maxx, maxy = polygon.bounds
            corners = {(minx, miny), (maxx, miny), (maxx, maxy), (minx, maxy)}
            rectangle = (
                len(polygon.exterior.coords) == 5 and set(polygon.exterior.coords) == corners and polygon.is_valid
                and minx < maxx and miny < maxy and not polygon.interiors
            )
            if not rectangle:
                prepare(polygon)
            self._rooms.append((room_id, minx, miny, maxx, maxy, None if rectangle else polygon))

    def locate(self, x: float, y: float) -> str | None:
        """The id of the room holding (x, y); on a shared wall, the first room of the layout; None outside."""
        for room_id, minx, miny, maxx, maxy, polygon in self._rooms:
            if minx <= x <= maxx and miny <= y <= maxy and (polygon is None or intersects_xy(polygon, x, y)):
                return room_id
        return None

    def polygon(self, room_id: str) -> Polygon | None:
        for rid, polygon in zip(self._ids, self._polygons, strict=True):
            if rid == room_id:
                return polygon
        return None

    @property
    def room_ids(self) -> list[str]:
        return list(self._ids)
