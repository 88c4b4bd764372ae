"""A map's object-manager settings on their own: `GET /maps/{map}/settings`, `PUT /maps/{map}/settings`.

`PUT /maps/{map}` replaces them together with the layout; these routes let a person tune them alone (the web
page's settings panel) without resending the layout. The settings are the mode ("default" fusion or "paper"),
the default fusion's existence threshold, score and distance limits, negative evidence and camera, and the
paper's confidence threshold, distance, merge distance and γ (`ingest.layout.SettingsIn`). PUT replaces them
all: a client that changes one sends the others as GET gave them (the camera included).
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

EXAMPLE = {
    "mode": "default", "existence_threshold": 0.8, "fusion_min_score": 0.4, "fusion_max_distance": 4.0, "negative_evidence": True,
    "min_score": 0.8, "max_distance": 2.0, "merge_distance": 0.1, "gamma": 2,
}
"""The defaults as a body of `PUT /maps/{map}/settings` (no camera: negative evidence only from robots that send theirs)."""


class SettingsBody(SettingsIn):
    """The settings as `PUT /maps/{map}/settings` takes them: JSON numbers only (no `true` for γ = 1, no "3"),
    a JSON boolean for negative evidence."""

    model_config = ConfigDict(extra="forbid", strict=True)


def _out(settings: MapSettings) -> SettingsOut:
    return SettingsOut.of(settings)


@router.get("/maps/{map_id}/settings", response_model=SettingsOut, summary="A map's object-manager settings (mode, thresholds, γ, merge distance, camera)")
def get_settings(map_id: str = MapId, service: Service = Depends(get_service)) -> SettingsOut:
    return _out(kb_maps.read_settings(service.kb, require_map(service.kb, map_id)))


@router.put(
    "/maps/{map_id}/settings",
    response_model=SettingsOut,
    dependencies=[Depends(require_writer)],
    summary="Replace a map's object-manager settings",
    openapi_extra={"requestBody": {"content": {"application/json": {"example": EXAMPLE}}}},
)
async def put_settings(body: SettingsBody, map_id: str = MapId, service: Service = Depends(get_service)) -> SettingsOut:
    """Omitted fields take their defaults (the paper's Table 2 for its four). They apply to the detections
    ingested from now on; objects already fused stay as they are (re-fuse the map to rebuild them), while the
    existence threshold (default mode) or γ (paper mode) changes at once which objects the map shows."""
    return _out(await committed(service.ingestion.put_settings(map_id, body)))
