"""Objects: `GET /maps/{map}/objects` with filters, `GET` one with its detections, `DELETE /maps/{map}/objects/{id}`."""

from __future__ import annotations

from fastapi import APIRouter, Depends, Path, Query

from ingest.refuse import objects_as_of
from queries import list_objects
from queries.objects import record_views
from queries.object_details import object_details
from vimantic.api.auth import require_writer
from vimantic.api.deps import committed, get_service
from vimantic.api.maps import MapId
from vimantic.api.models import ObjectDetailsOut, ObjectsOut, ObjectOut
from vimantic.service import Service

router = APIRouter(tags=["objects"])


@router.get("/maps/{map_id}/objects", response_model=ObjectsOut, summary="The fused objects of a map")
def get_objects(
    map_id: str = MapId,
    category: str | None = Query(None, max_length=100, description="A class label; subclasses included ('furniture')."),
    room: str | None = Query(None, max_length=128, description="A room id of the layout."),
    min_detections: int | None = Query(
        None, ge=1, description="Every object with at least this many detections, shown or not. Default: the objects the map shows."
    ),
    min_score: float = Query(0.0, ge=0.0, le=1.0),
    as_of: float | None = Query(
        None, ge=0.0, le=1e11, allow_inf_nan=False,
        description="A Unix time: the objects as fusion had them from the frames stamped up to then (re-fused from the stored detections).",
    ),
    service: Service = Depends(get_service),
) -> ObjectsOut:
    if as_of is not None:
        records = objects_as_of(service.kb, service.ingestion.fusion, map_id, as_of)
        views = record_views(service.kb, service.objects, map_id, records, category=category, room=room, min_detections=min_detections, min_score=min_score)
        return ObjectsOut(map=map_id, count=len(views), objects=[ObjectOut.of(v) for v in views])
    views = list_objects(service.kb, service.objects, map_id, category=category, room=room, min_detections=min_detections, min_score=min_score)
    return ObjectsOut(map=map_id, count=len(views), objects=[ObjectOut.of(v) for v in views])


@router.get("/maps/{map_id}/objects/{object_id}", response_model=ObjectDetailsOut, summary="One object and its detections")
def get_object(
    map_id: str = MapId,
    object_id: int = Path(ge=1, le=2**62),
    limit: int = Query(500, ge=0, le=100_000, description="At most this many detections, newest first."),
    service: Service = Depends(get_service),
) -> ObjectDetailsOut:
    """Whatever its detection count (also below γ); its detections with robot, frame time, label, score and box."""
    return ObjectDetailsOut.of(map_id, object_details(service.kb, service.objects, map_id, object_id, limit=limit))


@router.delete("/maps/{map_id}/objects/{object_id}", dependencies=[Depends(require_writer)], summary="Remove a wrong object")
async def delete_object(
    map_id: str = MapId, object_id: int = Path(ge=1, le=2**62), service: Service = Depends(get_service)
) -> dict[str, object]:
    """The object leaves the map; its detections stay recorded, marked `vm:filteredOut "removed"`."""
    removed = await committed(service.ingestion.delete_object(map_id, object_id))
    return {"removed": object_id, "category": service.objects.label(removed.class_iri)}
