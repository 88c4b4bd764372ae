"""One map's navigation: path lengths over its occupancy grid when it has one, else over its rooms and doors.

The grid is the better model (it knows furniture, wall thickness and door widths, and the robot's size); the room
graph needs only the layout; a map with neither measures straight lines. Every answer says which it used (`via`).
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass

from pyoxigraph import NamedNode

from kb import mapping
from kb.iris import MapIris
from kb.records import DoorRecord, LayoutRecord
from kb.store import KnowledgeBase
from queries.explain import Trace
from queries.navigation.grid_store import GRIDS, read_grid_info
from queries.navigation.gridsearch import DEFAULT_REACH, PassableGrid
from queries.navigation.rooms import XY, RoomGraph, Route, straight_route


def read_layout(kb: KnowledgeBase, iris: MapIris, trace: Trace) -> LayoutRecord:
    """The map's rooms and doors (kb's own layout queries, recorded in `trace`)."""
    graph = {"graph": NamedNode(iris.graph)}
    rooms = tuple(mapping.room_from_row(iris, r) for r in trace.select(kb, "kb", "map_rooms", graph))
    doors = tuple(
        DoorRecord(rooms=(str(r["roomA"]), str(r["roomB"])), at=(float(r["x"]), float(r["y"])))
        for r in trace.select(kb, "kb", "map_doors", graph)
    )
    return LayoutRecord(rooms=rooms, doors=doors)


class RoomGraphCache:
    """Room graphs by layout: building one costs milliseconds of shapely work, and a layout rarely changes.

    Keyed by the layout's value (a frozen record), so a changed layout is simply another key; a room graph is never
    changed once built (each query routes over a copy), so one may serve several threads.
    """

    def __init__(self, size: int = 32) -> None:
        self.size = size
        self._graphs: OrderedDict[LayoutRecord, RoomGraph] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, layout: LayoutRecord) -> RoomGraph:
        with self._lock:
            graph = self._graphs.get(layout)
            if graph is not None:
                self._graphs.move_to_end(layout)
                return graph
        graph = RoomGraph(layout)
        with self._lock:
            self._graphs[layout] = graph
            while len(self._graphs) > self.size:
                self._graphs.popitem(last=False)
        return graph


ROOM_GRAPHS = RoomGraphCache()


@dataclass
class Navigator:
    """Path lengths in one map."""

    rooms: RoomGraph
    grid: PassableGrid | None = None
    reach: float = DEFAULT_REACH

    @classmethod
    def load(cls, kb: KnowledgeBase, iris: MapIris, trace: Trace, robot_radius: float | None = None) -> Navigator:
        """The navigator of a stored map: its layout, and its grid inflated by `robot_radius` (default: the grid's own)."""
        rooms = ROOM_GRAPHS.get(read_layout(kb, iris, trace))
        info = read_grid_info(kb, iris, trace)
        grid = None
        if info is not None:
            grid = GRIDS.passable(kb, iris, info, info.robot_radius if robot_radius is None else robot_radius, trace)
        return cls(rooms, grid)

    @property
    def via(self) -> str:
        if self.grid is not None:
            return "grid"
        return "straight-line" if self.rooms.empty else "rooms"

    def room_of(self, point: XY) -> str | None:
        return None if self.rooms.empty else self.rooms.room_of(point)

    def _region(self, point: XY, room: str | None):  # type: ignore[no-untyped-def]
        room = room if room in self.rooms.rooms else self.room_of(point)
        return None if room is None else self.rooms.polygon(room)

    def route(self, start: XY, goal: XY, *, start_room: str | None = None, goal_room: str | None = None) -> Route | None:
        """The shortest path from `start` to `goal`, or None when there is none.

        `start_room` / `goal_room` (room ids) say which room an end point is in when it is known (an object's
        `vm:locatedIn`): on a grid, an end point is joined to a passable cell of its own room, never through a wall.
        """
        if self.grid is not None:
            a = self.grid.join(start, within=self._region(start, start_room), reach=self.reach)
            b = self.grid.join(goal, within=self._region(goal, goal_room), reach=self.reach)
            return None if a is None or b is None else self.grid.route(a, b)
        if self.rooms.empty:
            return straight_route(start, goal)
        return self.rooms.route(start, goal)

    def lengths(self, start: XY, goals: Sequence[tuple[XY, str | None]], *, start_room: str | None = None) -> list[float | None]:
        """Path lengths from one start to several goals (each with its room when known); None: unreachable."""
        if not goals:
            return []
        if self.grid is not None:
            a = self.grid.join(start, within=self._region(start, start_room), reach=self.reach)
            if a is None:
                return [None] * len(goals)
            ends = [self.grid.join(g, within=self._region(g, room), reach=self.reach) for g, room in goals]
            return self.grid.lengths(a, ends)
        if self.rooms.empty:
            return [math.dist(start, g) for g, _ in goals]
        return [None if r is None else r.length for r in self.rooms.routes(start, [g for g, _ in goals])]

    def length(self, start: XY, goal: XY, *, start_room: str | None = None, goal_room: str | None = None) -> float | None:
        """One path length (A* on a grid)."""
        route = self.route(start, goal, start_room=start_room, goal_room=goal_room)
        return None if route is None else route.length
