"""A pose to look at an object from: a free point at a good viewing distance, inside the object's room, facing it.

Candidates lie on rings around the object's footprint — the preferred viewing distance first, then nearer and
farther rings — in 16 directions. A candidate is valid when the robot fits there: inside the room's polygon shrunk
by the robot's radius, clear of every other object's footprint grown by the radius, on a passable cell of the
occupancy grid when the map has one, with a straight line of sight to the object inside the room. Of the valid
candidates of the first ring that has any, the one with the most clearance (distance to walls and furniture) wins.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from shapely import LineString, Point, Polygon

from kb.records import Box
from queries.boxes import footprint
from queries.navigation import Navigator

RINGS = (1.0, 0.75, 1.25, 0.5, 1.5)
"""Multiples of the viewing distance, tried in this order."""
DIRECTIONS = 16


@dataclass(frozen=True)
class ViewPose:
    x: float
    y: float
    yaw: float
    """Facing the object's centre, radians (REP 103)."""
    distance: float
    """From the object's footprint, metres."""


def look_from(
    navigator: Navigator,
    box: Box,
    room: str | None,
    obstacles: list[Polygon],
    *,
    distance: float = 1.0,
    robot_radius: float = 0.2,
) -> ViewPose | None:
    """The pose to look at `box` from, or None when the robot fits nowhere around it."""
    target = footprint(box)
    centre = (box.x, box.y)
    room_shape = navigator.rooms.polygon(room) if room is not None and room in navigator.rooms.rooms else None
    free_area = room_shape.buffer(-robot_radius) if room_shape is not None else None
    sight_area = room_shape.buffer(1e-6) if room_shape is not None else None
    blocked = [o.buffer(robot_radius) for o in obstacles]
    for ring in RINGS:
        best: tuple[float, ViewPose] | None = None
        for k in range(DIRECTIONS):
            angle = 2 * math.pi * k / DIRECTIONS
            exit_distance = _exit_distance(target, centre, angle)
            reach = exit_distance + distance * ring
            x, y = centre[0] + reach * math.cos(angle), centre[1] + reach * math.sin(angle)
            point = Point(x, y)
            if free_area is not None and not free_area.contains(point):
                continue
            if any(b.contains(point) for b in blocked):
                continue
            if navigator.grid is not None:
                cell = navigator.grid.grid.cell_of(x, y)
                if cell is None or not navigator.grid.mask[cell]:
                    continue
            if sight_area is not None and not sight_area.covers(LineString([(x, y), centre])):
                continue
            clearance = min([room_shape.exterior.distance(point)] if room_shape is not None else [math.inf])
            clearance = min([clearance, *(o.distance(point) for o in obstacles)])
            pose = ViewPose(x, y, math.atan2(centre[1] - y, centre[0] - x), distance * ring)
            if best is None or clearance > best[0] + 1e-9:
                best = (clearance, pose)
        if best is not None:
            return best[1]
    return None


def _exit_distance(shape: Polygon, centre: tuple[float, float], angle: float) -> float:
    """How far from `centre` a ray at `angle` leaves `shape`."""
    far = 2 * math.sqrt(shape.area) + 10.0
    ray = LineString([centre, (centre[0] + far * math.cos(angle), centre[1] + far * math.sin(angle))])
    crossing = ray.intersection(shape.exterior)
    if crossing.is_empty:
        return 0.0
    return max(Point(centre).distance(g) for g in getattr(crossing, "geoms", [crossing]))
