"""The find-object task: `POST /maps/{map}/tasks/find-object` (a plugin; see `vimantic.plugins`)."""

from __future__ import annotations

from fastapi import APIRouter, Depends

from queries import find_object
from vimantic.api.deps import get_service
from vimantic.api.maps import MapId
from vimantic.api.models import FindObjectIn, FindObjectOut
from vimantic.plugins import Plugin
from vimantic.service import Service

router = APIRouter(tags=["tasks"])

PLUGIN = Plugin(
    name="find-object",
    summary="Objects of a category ranked by expected cost from a robot; likely places from the priors when none is known",
    routers=("vimantic.api.tasks:router",),
    commands=(("find", "vimantic.cli.find:find"),),
    queries=(
        "queries/closest_objects",
        "queries/objects",
        "queries/robots",
        "queries/room_priors",
        "queries/surface_priors",
        "queries/room_categories",
        "queries/has_grid",
        "queries/grid_info",
        "queries/grid_image",
    ),
)


def run_find_object(service: Service, map_id: str, body: FindObjectIn) -> FindObjectOut:
    start = None if body.from_ is None else (body.from_.x, body.from_.y)
    result = find_object(
        service.kb,
        service.objects,
        map_id,
        body.category,
        robot=body.robot,
        start=start,
        limit=body.limit,
        min_score=body.min_score,
        min_detections=body.min_detections,
        room=body.room,
        miss_penalty=body.miss_penalty,
        independence=body.independence,
        robot_radius=body.robot_radius,
        room_vocabulary=service.ingestion.room_categories,
        audit=body.explain,
    )
    return FindObjectOut.of(result, explain=body.explain)


@router.post(
    "/maps/{map_id}/tasks/find-object",
    response_model=FindObjectOut,
    summary="Objects of a category, cheapest to reach first",
    responses={404: {"description": "No such map, robot or room"}, 422: {"description": "An unknown category or a malformed request"}},
)
def find_object_task(body: FindObjectIn, map_id: str = MapId, service: Service = Depends(get_service)) -> FindObjectOut:
    """Candidates shown in the map (count ≥ γ) ranked by expected cost = path length + (1 − P(real)) · miss_penalty.

    Path lengths are measured over the map's occupancy grid when it has one, else over its rooms and doors; P(real)
    = 1 − (1 − score)^(1 + independence·(detections − 1)). When no instance is known, `places` lists likely places
    from the priors (surfaces it is typically on, rooms it is typically in), nearest first.
    """
    return run_find_object(service, map_id, body)
