"""Path lengths over a graph built from a layout's room polygons and doors.

A path may only leave a room through one of its doors, and inside a room it runs in straight segments that stay
within the room's polygon: between two points of a non-convex room it bends at the room's reflex corners. The
shortest path inside a simple polygon bends only at reflex vertices, so the visibility graph over doors, reflex
corners and the two end points gives the exact shortest path through the rooms (walls are the polygons' edges;
furniture is not modelled here, the occupancy grid is for that).

>>> from kb.records import DoorRecord, LayoutRecord, RoomRecord
>>> layout = LayoutRecord(
...     rooms=(RoomRecord("a", ((0, 0), (4, 0), (4, 3), (0, 3))), RoomRecord("b", ((4, 0), (8, 0), (8, 3), (4, 3)))),
...     doors=(DoorRecord(("a", "b"), (4.0, 2.5)),),
... )
>>> route = RoomGraph(layout).route((3.0, 0.5), (5.0, 0.5))
>>> round(route.length, 3), route.waypoints[1]
(4.472, (4.0, 2.5))
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import networkx as nx
import shapely
from shapely import LineString, Point, Polygon
from shapely.geometry.polygon import orient
from shapely.ops import nearest_points

from kb.records import LayoutRecord

XY = tuple[float, float]

SNAP_DISTANCE = 0.5
"""A point outside every room but this close to one (localization noise, a box centre on a wall) joins that room."""
_COVER_TOLERANCE = 1e-6
"""Segments along a wall or through a corner count as inside the room."""


@dataclass(frozen=True)
class Route:
    """A path between two points: its length in metres, its corners, and what it was measured over."""

    length: float
    waypoints: tuple[XY, ...]
    via: str
    """'rooms' (the layout's room graph), 'grid' (the occupancy grid) or 'straight-line' (no layout to follow)."""


@dataclass(frozen=True)
class _Room:
    id: str
    polygon: Polygon
    inside: Polygon
    """The polygon grown by a hair, so that segments on its edges are covered."""
    corners: tuple[XY, ...]
    """The reflex corners, where paths inside the room may bend."""
    bounds: tuple[float, float, float, float]
    """`inside`'s bounding box, to rule a point out without shapely."""

    def holds(self, point: XY) -> bool:
        """Whether `inside` covers the point (a point covered by a polygon intersects it, and conversely)."""
        x, y = point
        minx, miny, maxx, maxy = self.bounds
        return minx <= x <= maxx and miny <= y <= maxy and bool(shapely.intersects_xy(self.inside, x, y))

    def sees(self, a: XY, b: XY) -> bool:
        if a == b:
            return self.holds(a)
        return bool(self.inside.covers(LineString([a, b])))


def _reflex_corners(polygon: Polygon) -> tuple[XY, ...]:
    ring = list(orient(polygon, 1.0).exterior.coords)[:-1]  # counter-clockwise
    corners = []
    for i, (x, y) in enumerate(ring):
        px, py = ring[i - 1]
        nx_, ny = ring[(i + 1) % len(ring)]
        if (x - px) * (ny - y) - (y - py) * (nx_ - x) < -1e-12:  # a right turn on a CCW ring: reflex
            corners.append((float(x), float(y)))
    return tuple(corners)


class RoomGraph:
    """The navigation graph of one layout: doors and reflex corners, joined where they see each other in a room."""

    def __init__(self, layout: LayoutRecord) -> None:
        self.rooms: dict[str, _Room] = {}
        for record in layout.rooms:
            polygon = Polygon(record.polygon)
            inside = polygon.buffer(_COVER_TOLERANCE)
            shapely.prepare(inside)
            self.rooms[record.id] = _Room(record.id, polygon, inside, _reflex_corners(polygon), tuple(inside.bounds))
        self.graph = nx.Graph()
        self._members: dict[str, list[tuple[object, XY]]] = {room_id: [] for room_id in self.rooms}
        """Per room, its graph nodes with the point each is seen from inside the room."""
        for room in self.rooms.values():
            for k, corner in enumerate(room.corners):
                node = ("corner", room.id, k)
                self.graph.add_node(node, xy=corner)
                self._members[room.id].append((node, corner))
        for index, door in enumerate(layout.doors):
            node = ("door", index)
            self.graph.add_node(node, xy=door.at)
            for room_id in door.rooms:
                room = self.rooms.get(room_id)
                anchor = self._anchor(room, door.at) if room is not None else None
                if anchor is None:
                    continue
                # A door a little off the room's wall is entered at the nearest point of the wall.
                gap = math.dist(anchor, door.at)
                self._members[room_id].append((node, anchor))
                if gap > 0:
                    self.graph.nodes[node].setdefault("gaps", {})[room_id] = gap
        for room_id, members in self._members.items():
            room = self.rooms[room_id]
            for i, (a, pa) in enumerate(members):
                for b, pb in members[i + 1 :]:
                    if room.sees(pa, pb):
                        weight = math.dist(pa, pb) + self._gap(a, room_id) + self._gap(b, room_id)
                        if not self.graph.has_edge(a, b) or self.graph.edges[a, b]["weight"] > weight:
                            self.graph.add_edge(a, b, weight=weight)

    @property
    def empty(self) -> bool:
        return not self.rooms

    def _gap(self, node: object, room_id: str) -> float:
        return float(self.graph.nodes[node].get("gaps", {}).get(room_id, 0.0))

    @staticmethod
    def _anchor(room: _Room, point: XY) -> XY | None:
        """Where `point` is in `room`: itself when inside, else the nearest point of the room within the snap distance."""
        if room.holds(point):
            return point
        p = Point(point)
        if room.polygon.distance(p) > SNAP_DISTANCE:
            return None
        near = nearest_points(room.polygon, p)[0]
        return (float(near.x), float(near.y))

    def locate(self, point: XY) -> list[tuple[str, XY]]:
        """The rooms holding `point` (several on a shared wall), each with where the point is in it.

        A point in no room is placed in the nearest room within `SNAP_DISTANCE`; farther away it is in none.
        """
        holding = [(room.id, point) for room in self.rooms.values() if room.holds(point)]
        if holding:
            return holding
        p = Point(point)
        nearest = min(self.rooms.values(), key=lambda room: room.polygon.distance(p), default=None)
        if nearest is None:
            return []
        anchor = self._anchor(nearest, point)
        return [] if anchor is None else [(nearest.id, anchor)]

    def room_of(self, point: XY) -> str | None:
        """The id of the room holding `point` (the first one on a shared wall), or None."""
        found = self.locate(point)
        return found[0][0] if found else None

    def route(self, start: XY, goal: XY) -> Route | None:
        """The shortest path from `start` to `goal` through rooms and doors, or None when there is none."""
        routes = self.routes(start, [goal])
        return routes[0]

    def routes(self, start: XY, goals: Sequence[XY]) -> list[Route | None]:
        """Shortest paths from one start to several goals (one Dijkstra run)."""
        graph = self.graph.copy()
        source = ("start",)
        starts = self.locate(start)
        self._attach(graph, source, start, starts)
        targets = []
        for i, goal in enumerate(goals):
            target = ("goal", i)
            ends = self.locate(goal)
            self._attach(graph, target, goal, ends)
            # Two points of the same room that see each other are joined directly.
            for room_id, anchor in starts:
                for goal_room, goal_anchor in ends:
                    if goal_room == room_id and self.rooms[room_id].sees(anchor, goal_anchor):
                        weight = math.dist(start, anchor) + math.dist(anchor, goal_anchor) + math.dist(goal_anchor, goal)
                        if not graph.has_edge(source, target) or graph.edges[source, target]["weight"] > weight:
                            graph.add_edge(source, target, weight=weight)
            targets.append(target)
        if not graph.has_node(source) or graph.degree(source) == 0:
            return [None] * len(goals)
        lengths, paths = nx.single_source_dijkstra(graph, source, weight="weight")
        out: list[Route | None] = []
        for target in targets:
            if target not in lengths:
                out.append(None)
                continue
            points = tuple(tuple(graph.nodes[n]["xy"]) for n in paths[target])
            out.append(Route(float(lengths[target]), points, "rooms"))  # type: ignore[arg-type]
        return out

    def _attach(self, graph: nx.Graph, node: object, point: XY, located: list[tuple[str, XY]]) -> None:
        """Join a free point to the doors and corners it sees in the rooms holding it (`located`, see `locate`)."""
        graph.add_node(node, xy=(float(point[0]), float(point[1])))
        for room_id, anchor in located:
            room = self.rooms[room_id]
            offset = math.dist(point, anchor)
            for member, seen_from in self._members[room_id]:
                if room.sees(anchor, seen_from):
                    weight = offset + math.dist(anchor, seen_from) + self._gap(member, room_id)
                    if not graph.has_edge(node, member) or graph.edges[node, member]["weight"] > weight:
                        graph.add_edge(node, member, weight=weight)

    def representative_point(self, room_id: str) -> XY:
        """A point well inside a room, to send a robot to it: its centroid when inside, else shapely's interior point."""
        polygon = self.rooms[room_id].polygon
        centre = polygon.centroid
        if not polygon.contains(centre):
            centre = polygon.representative_point()
        return (float(centre.x), float(centre.y))

    def polygon(self, room_id: str) -> Polygon:
        return self.rooms[room_id].polygon


def straight_route(start: XY, goal: XY) -> Route:
    """The straight segment, for maps without a layout."""
    return Route(math.dist(start, goal), (start, goal), "straight-line")
