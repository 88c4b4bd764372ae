"""Navigation: a map's occupancy grid (`PUT/GET/DELETE /maps/{map}/grid`) and path lengths (`POST …/tasks/path`)."""

from __future__ import annotations

import base64
import binascii
from typing import Annotated

from fastapi import APIRouter, Depends
from pydantic import BaseModel, ConfigDict, Field

from kb.errors import InvalidInput, NotFound
from queries.explain import Trace
from queries.map_facts import require_map, robot_state
from queries.navigation import GridInfo, Navigator, delete_grid, put_grid, read_grid_info
from vimantic.api.auth import require_writer
from vimantic.api.deps import committed, get_service
from vimantic.api.maps import MapId
from vimantic.api.models import Name, Point, PointIn, QueryRunOut
from vimantic.plugins import Plugin
from vimantic.service import Service

router = APIRouter(tags=["navigation"])

PLUGIN = Plugin(
    name="navigation",
    summary="Occupancy grids attached to maps, and path lengths over the grid or the rooms and doors",
    routers=("vimantic.api.navigation:router",),
    commands=(("grid", "vimantic.cli.navigation:grid"), ("path", "vimantic.cli.navigation:path")),
    queries=("queries/has_grid", "queries/grid_info", "queries/grid_image", "queries/robots"),
)

YAML_EXAMPLE = "image: ViMantic_House20.pgm\nresolution: 0.050000\norigin: [-20.000000, -20.000000, 0.000000]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"


class GridIn(BaseModel):
    """A ROS map_server map: its YAML text and its PGM image (base64)."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={"examples": [{"yaml": YAML_EXAMPLE, "pgm_base64": "UDUKMyAyCjI1NQr+AP7+/s0=", "robot_radius": 0.2}]},
    )
    yaml: Annotated[str, Field(min_length=1, max_length=100_000, description="The map_server YAML file's text.")]
    pgm_base64: Annotated[str, Field(min_length=1, description="The PGM image (P5 or P2) the YAML names, base64-encoded.")]
    robot_radius: Annotated[float, Field(ge=0.0, le=5.0, allow_inf_nan=False, description="Default inflation radius, metres.")] = 0.2


class GridOut(BaseModel):
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [{
                "map": "house20", "image": "ViMantic_House20.pgm", "width": 800, "height": 800, "resolution": 0.05,
                "origin": [-20.0, -20.0, 0.0], "negate": False, "occupied_thresh": 0.65, "free_thresh": 0.196, "mode": "trinary",
                "robot_radius": 0.2, "free_cells": 8506, "sha256": "3f1c…",
            }]
        }
    )
    map: str
    image: str
    width: int
    height: int
    resolution: float = Field(description="Metres per cell.")
    origin: list[float] = Field(min_length=3, max_length=3, description="Pose of the lower-left cell in the map frame: [x, y, yaw].")
    negate: bool
    occupied_thresh: float
    free_thresh: float
    mode: str
    robot_radius: float = Field(description="The default inflation radius, metres.")
    free_cells: int
    sha256: str

    @classmethod
    def of(cls, info: GridInfo) -> GridOut:
        m = info.metadata
        return cls(
            map=info.map_id, image=m.image, width=info.width, height=info.height, resolution=m.resolution, origin=list(m.origin),
            negate=m.negate, occupied_thresh=m.occupied_thresh, free_thresh=m.free_thresh, mode=m.mode,
            robot_radius=info.robot_radius, free_cells=info.free_cells, sha256=info.sha256,
        )


class PathIn(BaseModel):
    """A path between two points, or from a robot's last pose to a point."""

    model_config = ConfigDict(
        extra="forbid",
        populate_by_name=True,
        json_schema_extra={"examples": [{"from": {"x": -4.47, "y": 0.07}, "to": {"x": -0.72, "y": 0.88}, "robot_radius": 0.25}, {"robot": "r1", "to": {"x": 2, "y": 1}}]},
    )
    from_: Annotated[PointIn | None, Field(alias="from")] = None
    robot: Name | None = None
    to: PointIn
    robot_radius: Annotated[float | None, Field(ge=0.0, le=5.0, allow_inf_nan=False)] = None
    explain: bool = False


class PathOut(BaseModel):
    model_config = ConfigDict(
        json_schema_extra={"examples": [{"from": {"x": 0.5, "y": 0.5}, "to": {"x": 5, "y": 0.5}, "via": "rooms", "reachable": True,
                                         "length": 5.43, "waypoints": [{"x": 0.5, "y": 0.5}, {"x": 4.0, "y": 2.5}, {"x": 5.0, "y": 0.5}], "explain": None}]}
    )
    start: Point = Field(alias="from")
    to: Point
    via: str = Field(description="'grid', 'rooms' or 'straight-line'.")
    reachable: bool
    length: float | None = Field(description="Metres; null when unreachable.")
    waypoints: list[Point] = Field(description="The path's corners, start and end included.")
    explain: list[QueryRunOut] | None = None


@router.put("/maps/{map_id}/grid", response_model=GridOut, dependencies=[Depends(require_writer)], summary="Attach an occupancy grid to a map")
async def put_map_grid(body: GridIn, map_id: str = MapId, service: Service = Depends(get_service)) -> GridOut:
    """The grid replaces any earlier one; path lengths of this map are measured over it from now on."""
    try:
        pgm = base64.b64decode(body.pgm_base64, validate=True)
    except (binascii.Error, ValueError) as error:
        raise InvalidInput(f"pgm_base64 must be the PGM file in base64: {error}") from error
    return GridOut.of(await committed(put_grid(service.kb, map_id, body.yaml, pgm, body.robot_radius)))


@router.get("/maps/{map_id}/grid", response_model=GridOut, summary="The occupancy grid attached to a map")
def get_map_grid(map_id: str = MapId, service: Service = Depends(get_service)) -> GridOut:
    trace = Trace()
    info = read_grid_info(service.kb, require_map(service.kb, map_id, trace), trace)
    if info is None:
        raise NotFound(f"map {map_id!r} has no occupancy grid; PUT /maps/{map_id}/grid to attach one")
    return GridOut.of(info)


@router.delete("/maps/{map_id}/grid", dependencies=[Depends(require_writer)], summary="Detach a map's occupancy grid")
async def delete_map_grid(map_id: str = MapId, service: Service = Depends(get_service)) -> dict[str, str]:
    require_map(service.kb, map_id, Trace())
    await committed(delete_grid(service.kb, map_id))
    return {"deleted": "grid", "map": map_id}


def run_path(service: Service, map_id: str, body: PathIn) -> PathOut:
    if (body.robot is None) == (body.from_ is None):
        raise InvalidInput("give exactly one of 'robot' (a robot's name) or 'from' (a point {x, y})")
    trace = Trace()
    iris = require_map(service.kb, map_id, trace)
    start = robot_state(service.kb, iris, trace, body.robot).position if body.robot else (body.from_.x, body.from_.y)  # type: ignore[union-attr]
    assert start is not None
    navigator = Navigator.load(service.kb, iris, trace, body.robot_radius)
    route = navigator.route(start, (body.to.x, body.to.y))
    return PathOut.model_validate({
        "from": Point(x=start[0], y=start[1]),
        "to": Point(x=body.to.x, y=body.to.y),
        "via": navigator.via,
        "reachable": route is not None,
        "length": None if route is None else route.length,
        "waypoints": [] if route is None else [Point(x=x, y=y) for x, y in route.waypoints],
        "explain": QueryRunOut.all_of(trace) if body.explain else None,
    })


@router.post("/maps/{map_id}/tasks/path", response_model=PathOut, response_model_by_alias=True, summary="A path and its length")
def path_task(body: PathIn, map_id: str = MapId, service: Service = Depends(get_service)) -> PathOut:
    """Over the map's occupancy grid (A* over free cells inflated by the robot radius) when it has one, else over its
    rooms and doors (never through a wall), else a straight line."""
    return run_path(service, map_id, body)
