"""A map's robots: `GET /maps/{map}/robots`, client mode (`POST`, `DELETE /maps/{map}/robots[/{name}]`) and goals.

The listing merges what the store knows of each robot (its last pose and when it was last seen, kept across
restarts) with its live connection in the fleet (transport, connected, since, message and error counts, the
rosbridge URL of a client-mode robot), so robots on the native websocket, on `WS /rosbridge` and in client
mode all show, and so do robots that only ever posted to `/ingest`.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends, Path, Request, Response
from pydantic import BaseModel, ConfigDict, Field
from starlette.concurrency import run_in_threadpool

from kb import maps
from kb.errors import NotFound
from kb.iris import MapIris
from kb.records import RobotRecord
from vimantic.api.auth import require_writer
from vimantic.api.deps import get_service
from vimantic.api.maps import MapId
from vimantic.fleet import RobotLink, dispatch
from vimantic.rosbridge import RosbridgeClients
from vimantic.service import Service

router = APIRouter(tags=["robots"])

RobotName = Path(description="The robot's name, as it names itself.", examples=["giraff-1"], max_length=128)
Finite = Annotated[float, Field(allow_inf_nan=False)]


class PoseOut(BaseModel):
    x: float
    y: float
    z: float
    yaw: float


class RobotOut(BaseModel):
    """A robot of a map: where it was last, and how it is connected now."""

    name: str
    pose: PoseOut | None = Field(description="Its last pose in the map frame (from the store), if it ever sent one.")
    last_seen: float | None = Field(description="Unix time of its latest message in the store.")
    transport: str | None = Field(description="websocket, rosbridge-server or rosbridge-client; null if never connected since start.")
    connected: bool
    since: float | None = Field(description="When its connection (or, disconnected, its last one) opened.")
    last_message: float | None
    messages: int
    errors: int
    last_error: str | None
    url: str | None = Field(description="A client-mode robot's rosbridge URL.")


class RobotsOut(BaseModel):
    map: str
    count: int
    robots: list[RobotOut]


class RobotIn(BaseModel):
    """A robot whose rosbridge the service is to connect to (client mode)."""

    model_config = ConfigDict(extra="forbid")
    name: Annotated[str, Field(min_length=1, max_length=128, examples=["giraff-1"])]
    url: Annotated[str, Field(min_length=1, max_length=2048, examples=["ws://192.0.2.10:9090"])]


class GoalIn(BaseModel):
    """A navigation goal in the map frame."""

    model_config = ConfigDict(extra="forbid")
    x: Finite
    y: Finite
    yaw: Finite = 0.0


class GoalOut(BaseModel):
    robot: str
    transport: str
    goal: GoalIn


def _clients(request: Request) -> RosbridgeClients:
    return request.app.state.rosbridge_clients  # type: ignore[no-any-return]


def _robot_out(name: str, link: RobotLink | None, record: RobotRecord | None) -> RobotOut:
    pose = None if record is None or record.pose is None else PoseOut(x=record.pose.x, y=record.pose.y, z=record.pose.z, yaw=record.pose.yaw)
    return RobotOut(
        name=name,
        pose=pose,
        last_seen=None if record is None else record.last_seen,
        transport=None if link is None else link.transport,
        connected=link is not None and link.connected,
        since=None if link is None else link.since,
        last_message=None if link is None else link.last_message,
        messages=0 if link is None else link.messages,
        errors=0 if link is None else link.errors,
        last_error=None if link is None else link.last_error,
        url=None if link is None else link.url,
    )


def _stored_robots(service: Service, map_id: str) -> list[RobotRecord]:
    if not maps.map_exists(service.kb, map_id):
        raise NotFound(f"there is no map {map_id!r}")
    return maps.read_robots(service.kb, MapIris.of(map_id))


@router.get("/maps/{map_id}/robots", response_model=RobotsOut, summary="The map's robots and their connections")
async def list_robots(map_id: str = MapId, service: Service = Depends(get_service)) -> RobotsOut:
    records = {r.name: r for r in await run_in_threadpool(_stored_robots, service, map_id)}
    links = {link.name: link for link in service.fleet.links(map_id)}
    robots = [_robot_out(name, links.get(name), records.get(name)) for name in sorted(set(records) | set(links))]
    return RobotsOut(map=map_id, count=len(robots), robots=robots)


@router.post(
    "/maps/{map_id}/robots",
    response_model=RobotOut,
    status_code=202,
    dependencies=[Depends(require_writer)],
    summary="Connect to a robot's rosbridge (client mode)",
    responses={
        200: {"description": "Already connecting to that robot at that URL"},
        404: {"description": "No such map"},
        409: {"description": "The robot is connected over another transport"},
        422: {"description": "A bad name or URL"},
    },
)
async def add_robot(body: RobotIn, request: Request, response: Response, map_id: str = MapId, service: Service = Depends(get_service)) -> RobotOut:
    """The service connects out to `url` (the robot's rosbridge_server, as the original ViMantic server did),
    subscribes to its detections and tf, advertises and publishes room scores, objects in rooms and goals,
    and reconnects with exponential backoff until `DELETE /maps/{map}/robots/{name}`. Answers 202 at once: the
    connection state shows in `GET /maps/{map}/robots`."""
    records = {r.name: r for r in await run_in_threadpool(_stored_robots, service, map_id)}
    link, created = await _clients(request).add(map_id, body.name, body.url)
    if not created:
        response.status_code = 200
    return _robot_out(body.name, link, records.get(body.name))


@router.delete(
    "/maps/{map_id}/robots/{name}",
    dependencies=[Depends(require_writer)],
    summary="Disconnect a client-mode robot",
    responses={404: {"description": "No client-mode robot of that name on that map"}},
)
async def remove_robot(request: Request, map_id: str = MapId, name: str = RobotName) -> dict[str, str]:
    """Closes the connection and stops reconnecting. The robot's pose and detections stay in the map."""
    await _clients(request).remove(map_id, name)
    return {"disconnected": name}


@router.post(
    "/maps/{map_id}/robots/{name}/goal",
    response_model=GoalOut,
    dependencies=[Depends(require_writer)],
    summary="Send a robot a navigation goal",
    responses={404: {"description": "No such map or robot"}, 409: {"description": "The robot is not connected (or cannot take goals now)"}},
)
async def send_goal(body: GoalIn, map_id: str = MapId, name: str = RobotName, service: Service = Depends(get_service)) -> GoalOut:
    """Over whatever connection the robot has: a `goal` frame on the native websocket, a
    `geometry_msgs/PoseStamped` on `/move_base_simple/goal` (frame "map") over rosbridge."""
    link = await dispatch(service, map_id, name, x=body.x, y=body.y, yaw=body.yaw)
    return GoalOut(robot=name, transport=link.transport, goal=body)
