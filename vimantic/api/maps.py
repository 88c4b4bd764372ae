"""Maps: `PUT /maps/{map}` (layout and settings), `GET /maps`, `GET /maps/{map}`, `DELETE /maps/{map}`."""

from __future__ import annotations

from fastapi import APIRouter, Depends, Path, Response

from ingest import LayoutIn
from kb import maps as kb_maps
from kb.iris import MapIris
from kb.records import MapSettings
from queries import map_summary
from vimantic.api.auth import require_writer
from vimantic.api.deps import committed, get_service
from vimantic.api.models import DoorOut, MapCounts, MapListOut, MapOut, MapPutOut, RoomOut, SettingsOut
from vimantic.service import Service

router = APIRouter(tags=["maps"])
MapId = Path(description="The map id: letters, digits, '_', '.', '-'.", examples=["anto"], max_length=64)

LAYOUT_EXAMPLE = {
    "rooms": [
        {"id": "kitchen1", "polygon": [[0, 0], [4, 0], [4, 3], [0, 3]], "category": None},
        {"id": "corridor1", "polygon": [[4, 0], [6, 0], [6, 3], [4, 3]]},
    ],
    "doors": [{"rooms": ["kitchen1", "corridor1"], "at": [4, 1.5]}],
    "settings": {"min_score": 0.8, "max_distance": 2.0, "merge_distance": 0.1, "gamma": 2},
}


@router.put(
    "/maps/{map_id}",
    response_model=MapPutOut,
    dependencies=[Depends(require_writer)],
    summary="Create a map, or replace its layout and settings",
    responses={201: {"model": MapPutOut, "description": "Created"}},
    openapi_extra={"requestBody": {"content": {"application/json": {"example": LAYOUT_EXAMPLE}}}},
)
async def put_map(layout: LayoutIn, response: Response, map_id: str = MapId, service: Service = Depends(get_service)) -> MapPutOut:
    """Objects and detections of an existing map stay; their rooms are reassigned to the new layout."""
    result = await committed(service.ingestion.put_map(map_id, layout))
    response.status_code = 201 if result.created else 200
    return MapPutOut(map=map_id, created=result.created, rooms=result.rooms, doors=result.doors)


@router.get("/maps", response_model=MapListOut, summary="List the maps")
def list_maps(service: Service = Depends(get_service)) -> MapListOut:
    return MapListOut(maps=service.maps())


@router.get("/maps/{map_id}", response_model=MapOut, summary="A map's layout, settings and counts")
def get_map(map_id: str = MapId, service: Service = Depends(get_service)) -> MapOut:
    counts = map_summary(service.kb, map_id)  # raises NotFound first
    iris = MapIris.of(map_id)
    settings: MapSettings = kb_maps.read_settings(service.kb, iris)
    layout = kb_maps.read_layout(service.kb, iris)
    room_labels = service.ingestion.room_categories
    return MapOut(
        map=map_id,
        settings=SettingsOut.of(settings),
        rooms=[
            RoomOut(id=r.id, polygon=list(r.polygon), category=None if r.category is None else room_labels.label(r.category))
            for r in layout.rooms
        ],
        doors=[DoorOut(rooms=d.rooms, at=d.at) for d in layout.doors],
        counts=MapCounts(**counts),
    )


@router.delete("/maps/{map_id}", dependencies=[Depends(require_writer)], summary="Delete a map and everything in it")
async def delete_map(map_id: str = MapId, service: Service = Depends(get_service)) -> dict[str, str]:
    await committed(service.ingestion.delete_map(map_id))
    return {"deleted": map_id}
