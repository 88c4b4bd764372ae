"""Dispatching a navigation goal to a robot over whatever connection it has, for any route or task that needs it."""

from __future__ import annotations

import asyncio
import math
from typing import TYPE_CHECKING

from kb import maps
from kb.errors import Conflict, InvalidInput, NotFound
from kb.iris import MapIris, validate_map_id
from vimantic.fleet.registry import RobotLink

if TYPE_CHECKING:
    from vimantic.service import Service


async def dispatch(service: Service, map_id: str, robot: str, *, x: float, y: float, yaw: float = 0.0) -> RobotLink:
    """Send robot `robot` of map `map_id` to (x, y) facing `yaw` (map frame, metres, radians); its link.

    A websocket robot gets a `goal` frame; a rosbridge robot (either mode) a `geometry_msgs/PoseStamped` on
    `/move_base_simple/goal` in frame "map".

    Raises:
        InvalidInput: a coordinate that is not finite.
        NotFound: no such map, or a robot the map has never seen nor had connected.
        Conflict: the robot is known but not connected now (or its connection cannot take goals now).
    """
    validate_map_id(map_id)
    if not all(math.isfinite(v) for v in (x, y, yaw)):
        raise InvalidInput(f"a goal needs finite x, y and yaw; got ({x}, {y}, {yaw})")
    if service.fleet.get(map_id, robot) is None:
        if not await asyncio.to_thread(maps.map_exists, service.kb, map_id):
            raise NotFound(f"there is no map {map_id!r}")
        known = await asyncio.to_thread(maps.read_robots, service.kb, MapIris.of(map_id))
        if any(r.name == robot for r in known):
            raise Conflict(f"robot {robot!r} is in map {map_id!r} but not connected now; the goal was not sent")
        raise NotFound(f"map {map_id!r} has no robot {robot!r}")
    return await service.fleet.send_goal(map_id, robot, x, y, yaw)
