"""A map's object-manager settings on their own: `GET /maps/{map}/settings`, `PUT /maps/{map}/settings`.

`PUT /maps/{map}` replaces them together with the layout; these routes let a person tune them alone (the web
page's settings panel) without resending the layout.
"""

from __future__ import annotations

from fastapi import APIRouter, Depends
from pydantic import ConfigDict

from ingest import SettingsIn
from kb import maps as kb_maps
from kb.records import MapSettings
from queries.objects import require_map
from vimantic.api.auth import require_writer
from vimantic.api.deps import committed, get_service
from vimantic.api.maps import MapId
from vimantic.api.models import SettingsOut
from vimantic.service import Service

router = APIRouter(tags=["maps"])


class SettingsBody(SettingsIn):
    """The settings as `PUT /maps/{map}/settings` takes them: JSON numbers only (no `true` for γ = 1, no "3")."""

    model_config = ConfigDict(extra="forbid", strict=True)


def _out(settings: MapSettings) -> SettingsOut:
    return SettingsOut.of(settings)


@router.get("/maps/{map_id}/settings", response_model=SettingsOut, summary="A map's thresholds, γ and merge distance")
def get_settings(map_id: str = MapId, service: Service = Depends(get_service)) -> SettingsOut:
    return _out(kb_maps.read_settings(service.kb, require_map(service.kb, map_id)))


@router.put(
    "/maps/{map_id}/settings",
    response_model=SettingsOut,
    dependencies=[Depends(require_writer)],
    summary="Replace a map's thresholds, γ and merge distance",
    openapi_extra={"requestBody": {"content": {"application/json": {"example": {"min_score": 0.8, "max_distance": 2.0, "merge_distance": 0.1, "gamma": 2}}}}},
)
async def put_settings(body: SettingsBody, map_id: str = MapId, service: Service = Depends(get_service)) -> SettingsOut:
    """Omitted fields take the paper's defaults (Table 2). They apply to the detections ingested from now on;
    objects already fused stay as they are, and γ changes at once which objects the map shows."""
    return _out(await committed(service.ingestion.put_settings(map_id, body)))
