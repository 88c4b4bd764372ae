"""The find-for task: `POST /maps/{map}/tasks/find-for`, the objects that afford a function (a plugin; see `vimantic.plugins`)."""

from __future__ import annotations

from fastapi import APIRouter, Depends

from queries.functions import find_for
from vimantic.api.ask_models import FindForIn, FindForOut
from vimantic.api.deps import get_service
from vimantic.api.maps import MapId
from vimantic.plugins import Plugin
from vimantic.service import Service

router = APIRouter(tags=["tasks"])

PLUGIN = Plugin(
    name="find-for",
    summary="Objects that afford a function ('heating food'), ranked as find-object ranks them, each with its reasoning chain",
    routers=("vimantic.api.find_for:router",),
    commands=(("find-for", "vimantic.cli.find_for:find_for"),),
    queries=("queries/function_texts", "queries/affordances", "queries/class_parents", "queries/closest_objects", "queries/room_priors", "queries/surface_priors"),
)


def run_find_for(service: Service, map_id: str, body: FindForIn) -> FindForOut:
    start = None if body.from_ is None else (body.from_.x, body.from_.y)
    result = find_for(
        service.kb,
        service.objects,
        map_id,
        body.function,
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
    return FindForOut.of(result, explain=body.explain)


@router.post(
    "/maps/{map_id}/tasks/find-for",
    response_model=FindForOut,
    summary="Objects that afford a function, cheapest to reach first",
    responses={404: {"description": "No such map, robot or room"}, 422: {"description": "An unknown function or a malformed request"}},
)
def find_for_task(body: FindForIn, map_id: str = MapId, service: Service = Depends(get_service)) -> FindForOut:
    """The objects whose class (or a superclass) affords the function in the T-box (`ontologies/functions.ttl`:
    `vm:Microwave rdfs:subClassOf [owl:onProperty vm:affords; owl:hasValue vm:HeatingFood]`), ranked as
    `find-object` ranks them (expected cost = path length + (1 − P(real)) · miss_penalty), each with its chain
    instance → class → superclass → function. When none is known, `places` lists likely places from the priors of
    the classes that afford it, nearest first.
    """
    return run_find_for(service, map_id, body)
