"""The choose-robot task: `POST /maps/{map}/tasks/choose-robot` (a plugin; see `vimantic.plugins`)."""

from __future__ import annotations

import asyncio
from typing import Annotated

from fastapi import APIRouter, Depends, Request
from fastapi.responses import JSONResponse
from pydantic import BaseModel, ConfigDict, Field

from kb.errors import Conflict, NotFound
from queries.choose_robot import RobotChoice, choose_robot
from vimantic.api.auth import check_token
from vimantic.api.deps import get_service, get_settings
from vimantic.api.maps import MapId
from vimantic.api.models import Name, ObjectOut, Point, QueryRunOut
from vimantic.config import Settings
from vimantic.plugins import Plugin
from vimantic.service import Service

router = APIRouter(tags=["tasks"])

PLUGIN = Plugin(
    name="choose-robot",
    summary="The room of a category nearest to rooms of another, its object, each robot's path to it, the robot to send",
    routers=("vimantic.api.choose_robot:router",),
    commands=(("choose-robot", "vimantic.cli.choose_robot:choose_robot"),),
    queries=("queries/room_categories", "queries/robots", "queries/objects", "queries/has_grid", "queries/grid_info", "queries/grid_image"),
)
GOAL_TIMEOUT = 10.0


class RobotStatusIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    battery: Annotated[float | None, Field(ge=0.0, le=1.0, allow_inf_nan=False, description="Charge, as a fraction.")] = None
    workload: Annotated[int | None, Field(ge=0, le=1_000_000, description="Tasks queued.")] = None


class ChooseRobotIn(BaseModel):
    """A task "go and check the <category> in the <room_category> near the <near_room_category>"."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {"category": "sink", "room_category": "bathroom", "near_room_category": "bedroom", "dispatch": False},
                {"room_category": "kitchen", "robot_status": {"r1": {"battery": 0.3}, "r2": {"battery": 0.9, "workload": 1}}, "explain": True},
            ]
        },
    )
    category: Annotated[str | None, Field(min_length=1, max_length=100, description="The object to check, e.g. 'sink'; none: the room.")] = None
    room_category: Annotated[str, Field(min_length=1, max_length=100, description="e.g. 'bathroom'")]
    near_room_category: Annotated[str | None, Field(min_length=1, max_length=100, description="e.g. 'bedroom'")] = None
    robots: Annotated[list[Name] | None, Field(max_length=1000, description="Only these robots (default: every robot of the map).")] = None
    robot_status: Annotated[
        dict[Name, RobotStatusIn] | None, Field(max_length=1000, description="Battery and workload by robot; wins over the store's.")
    ] = None
    tie_tolerance: Annotated[float, Field(ge=0.0, le=100.0, allow_inf_nan=False, description="Paths this close (m) are tied.")] = 0.25
    robot_radius: Annotated[float | None, Field(ge=0.0, le=5.0, allow_inf_nan=False)] = None
    view_distance: Annotated[float, Field(ge=0.1, le=10.0, allow_inf_nan=False, description="How far from the object to stop, m.")] = 0.8
    dispatch: bool = Field(False, description="Send the chosen robot the goal (needs the write token when one is set).")
    explain: bool = False


class RoomOptionOut(BaseModel):
    room: str
    category: str
    source: str = Field(description="'asserted' (layout), 'inferred' (reasoning, crisp) or 'score' (reasoning, best probability).")
    near_room: str | None = Field(description="The nearest room of near_room_category.")
    distance_to_near: float | None = Field(description="Path length between the two rooms' inner points, metres.")


class GoalOut(BaseModel):
    x: float
    y: float
    yaw: float = Field(description="Facing the target, radians.")


class TargetOut(BaseModel):
    room: str
    position: Point
    goal: GoalOut = Field(description="Where the robot is sent: a free pose at the viewing distance, facing the object.")
    object: ObjectOut | None = Field(description="The object to check (null: the room is the target).")
    p_real: float | None


class RobotOptionOut(BaseModel):
    name: str
    position: Point | None
    yaw: float | None
    path_length: float | None = Field(description="To the goal, metres; null: no pose, or unreachable.")
    battery: float | None
    workload: int | None
    note: str | None


class DispatchOut(BaseModel):
    robot: str | None
    sent: bool
    error: str | None = None


class ChooseRobotOut(BaseModel):
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [{
                "category": "sink", "room_category": "bathroom", "near_room_category": "bedroom", "via": "rooms",
                "rooms": [{"room": "bath_b", "category": "bathroom", "source": "asserted", "near_room": "bed", "distance_to_near": 4.2}],
                "near_rooms": ["bed"], "room": "bath_b",
                "target": {"room": "bath_b", "position": {"x": 7.5, "y": 1.0}, "goal": {"x": 6.7, "y": 1.0, "yaw": 0.0}, "object": None, "p_real": 0.97},
                "robots": [{"name": "r1", "position": {"x": 1, "y": 1}, "yaw": 0.0, "path_length": 6.1, "battery": None, "workload": None, "note": None}],
                "chosen": "r1", "reason": "shortest path (6.10 m)", "dispatch": None, "explain": None,
            }]
        }
    )
    category: str | None
    room_category: str
    near_room_category: str | None
    via: str = Field(description="What path lengths were measured over: 'grid', 'rooms' or 'straight-line'.")
    rooms: list[RoomOptionOut] = Field(description="Every room of room_category, with its distance to the nearest near room.")
    near_rooms: list[str]
    room: str | None = Field(description="The chosen room.")
    target: TargetOut | None
    robots: list[RobotOptionOut]
    chosen: str | None
    reason: str
    dispatch: DispatchOut | None = None
    explain: list[QueryRunOut] | None = None

    @classmethod
    def of(cls, result: RobotChoice, explain: bool) -> ChooseRobotOut:
        target = result.target
        return cls(
            category=result.category,
            room_category=result.room_category,
            near_room_category=result.near_room_category,
            via=result.via,
            rooms=[RoomOptionOut(room=o.room, category=o.category, source=o.source, near_room=o.near_room, distance_to_near=o.distance_to_near) for o in result.rooms],
            near_rooms=result.near_rooms,
            room=result.room,
            target=None if target is None else TargetOut(
                room=target.room,
                position=Point(x=target.position[0], y=target.position[1]),
                goal=GoalOut(x=target.goal[0], y=target.goal[1], yaw=target.goal[2]),
                object=None if target.object is None else ObjectOut.of(target.object),
                p_real=target.p_real,
            ),
            robots=[
                RobotOptionOut(
                    name=r.name, position=None if r.position is None else Point(x=r.position[0], y=r.position[1]), yaw=r.yaw,
                    path_length=r.path_length, battery=r.battery, workload=r.workload, note=r.note,
                )
                for r in result.robots
            ],
            chosen=result.chosen,
            reason=result.reason,
            explain=QueryRunOut.all_of(result.trace) if explain else None,
        )


def run_choose_robot(service: Service, map_id: str, body: ChooseRobotIn) -> ChooseRobotOut:
    status = {name: (s.battery, s.workload) for name, s in (body.robot_status or {}).items()}
    result = choose_robot(
        service.kb,
        service.objects,
        service.ingestion.room_categories,
        map_id,
        body.room_category,
        category=body.category,
        near_room_category=body.near_room_category,
        robots=body.robots,
        robot_status=status,
        tie_tolerance=body.tie_tolerance,
        robot_radius=body.robot_radius,
        view_distance=body.view_distance,
    )
    return ChooseRobotOut.of(result, body.explain)


@router.post(
    "/maps/{map_id}/tasks/choose-robot",
    response_model=ChooseRobotOut,
    summary="Which robot should go, and where",
    responses={
        409: {"model": ChooseRobotOut, "description": "dispatch was asked but the goal could not be sent (no robot chosen, or it is not connected); the answer has `error` and `dispatch.error`"},
        404: {"description": "No such map, or a named robot the map does not have"},
        422: {"description": "An unknown object class or room category, or a malformed request"},
    },
)
async def choose_robot_task(
    body: ChooseRobotIn,
    request: Request,
    map_id: str = MapId,
    service: Service = Depends(get_service),
    settings: Settings = Depends(get_settings),
) -> ChooseRobotOut | JSONResponse:
    """The rooms of `room_category`, the one nearest (by path) to the rooms of `near_room_category`, its `category`
    object, each robot's path length to a pose facing it, and the chosen robot (shortest path; ties by battery, then
    workload). With `dispatch`, the chosen robot is sent the goal through its live connection."""
    if body.dispatch:
        check_token(settings.token, request.headers.get("authorization"))  # commanding a robot is a write
    answer = await asyncio.to_thread(run_choose_robot, service, map_id, body)
    if not body.dispatch:
        return answer
    if answer.chosen is None or answer.target is None:
        answer.dispatch = DispatchOut(robot=None, sent=False, error=f"no robot was chosen ({answer.reason}); no goal was sent")
    else:
        goal = answer.target.goal
        try:
            await asyncio.wait_for(service.fleet.send_goal(map_id, answer.chosen, goal.x, goal.y, goal.yaw), GOAL_TIMEOUT)
            answer.dispatch = DispatchOut(robot=answer.chosen, sent=True)
        except (NotFound, Conflict) as error:
            answer.dispatch = DispatchOut(robot=answer.chosen, sent=False, error=str(error))
        except TimeoutError:
            answer.dispatch = DispatchOut(robot=answer.chosen, sent=False, error=f"robot {answer.chosen!r} did not take the goal within {GOAL_TIMEOUT:g} s")
    if answer.dispatch.sent:
        return answer
    return JSONResponse({"error": answer.dispatch.error, **answer.model_dump(mode="json")}, status_code=409)
