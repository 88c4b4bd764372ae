"""One map's navigation: path lengths over its occupancy grid when it has one, else over its rooms and doors.

The grid is the better model (it knows furniture, wall thickness and door widths, and the robot's size); the room
graph needs only the layout; a map with neither measures straight lines. Every answer says which it used (`via`).
"""

from __future__ import annotations

import math
import threading
import weakref
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass

from pyoxigraph import NamedNode

from kb import mapping
from kb.iris import MapIris
from kb.records import DoorRecord, LayoutRecord
from kb.revisions import OTHER
from kb.store import KnowledgeBase
from queries.explain import Trace
from queries.navigation.grid_store import GRIDS, GridInfo, read_grid_info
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

LAYOUT_KINDS = frozenset({"", "room", "door", "grid", OTHER})
"""The subjects (`kb.revisions` kinds) a map's navigation is read from: the house, its rooms, doors and grid (and,
to be safe, anything not minted under the map's IRI)."""


@dataclass(frozen=True)
class _KeptLayout:
    since: int
    layout: LayoutRecord
    grid: GridInfo | None


class KeptLayouts:
    """Maps' layouts and grid descriptions as last read, by (store, graph), while `kb.revisions` says none of
    `LAYOUT_KINDS` changed: reading them costs four queries (~0.8 ms) and a layout changes once in a map's life."""

    def __init__(self) -> None:
        self._kept: weakref.WeakKeyDictionary[KnowledgeBase, dict[str, _KeptLayout]] = weakref.WeakKeyDictionary()
        self._lock = threading.Lock()

    def read(self, kb: KnowledgeBase, iris: MapIris, trace: Trace) -> tuple[LayoutRecord, GridInfo | None]:
        revisions = kb.revisions
        if revisions is None:
            return read_layout(kb, iris, trace), read_grid_info(kb, iris, trace)
        revisions.watch(iris.graph)
        with self._lock:
            kept = self._kept.setdefault(kb, {}).get(iris.graph)
        if kept is not None and not revisions.kinds_changed(iris.graph, LAYOUT_KINDS, kept.since):
            return kept.layout, kept.grid
        since = revisions.now()  # before reading (see kb.revisions)
        kept = _KeptLayout(since, read_layout(kb, iris, trace), read_grid_info(kb, iris, trace))
        with self._lock:
            self._kept.setdefault(kb, {})[iris.graph] = kept
        return kept.layout, kept.grid


LAYOUTS = KeptLayouts()


@dataclass
class Navigator:
    """Path lengths in one map."""

    rooms: RoomGraph
    grid: PassableGrid | None = None
    reach: float = DEFAULT_REACH

    @classmethod
    def load(cls, kb: KnowledgeBase, iris: MapIris, trace: Trace, robot_radius: float | None = None, *, audit: bool = False) -> Navigator:
        """The navigator of a stored map: its layout, and its grid inflated by `robot_radius` (default: the grid's own).

        The layout and grid description are those last read while they have not changed (`KeptLayouts`); with `audit`
        they are read again, so that `trace` holds the queries.
        """
        if audit:
            layout, info = read_layout(kb, iris, trace), read_grid_info(kb, iris, trace)
        else:
            layout, info = LAYOUTS.read(kb, iris, trace)
        rooms = ROOM_GRAPHS.get(layout)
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
