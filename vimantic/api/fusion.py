"""Re-fusion: `POST /maps/{map}/refuse` rebuilds a map's objects from its stored detections (see `ingest.refuse`)."""

from __future__ import annotations

from typing import Literal

from fastapi import APIRouter, Body, Depends
from pydantic import BaseModel, ConfigDict, Field

from vimantic.api.auth import require_writer
from vimantic.api.deps import committed, get_service
from vimantic.api.maps import MapId
from vimantic.service import Service

router = APIRouter(tags=["maps"])


class RefuseIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    mode: Literal["default", "paper"] | None = Field(None, description="Re-fuse in this mode (it becomes the map's); default: the map's.")


class RefuseOut(BaseModel):
    map: str
    mode: str = Field(description="The mode the map was re-fused in (now its mode).")
    frames: int = Field(description="Detections frames replayed.")
    detections: int
    fused: int = Field(description="Detections that became part of an object.")
    filtered: dict[str, int] = Field(description="Detections part of no object, by reason.")
    objects: int = Field(description="Objects after re-fusion, shown or not.")
    shown: int = Field(description="Objects the map shows.")
    relinked: int = Field(description="Detections whose object (or reason for none) changed.")


@router.post(
    "/maps/{map_id}/refuse",
    response_model=RefuseOut,
    dependencies=[Depends(require_writer)],
    summary="Rebuild a map's objects from its stored detections (after a change of mode or thresholds)",
)
async def refuse(body: RefuseIn | None = Body(None), map_id: str = MapId, service: Service = Depends(get_service)) -> RefuseOut:
    """Replays every stored detections frame in the order the map received it through a fresh object manager, with
    the map's settings (or `mode`), and replaces the map's objects: the result is what live ingestion of the same
    stream gives. Objects are numbered afresh; detections a person removed stay removed."""
    report = await committed(service.ingestion.refuse(map_id, None if body is None else body.mode))
    return RefuseOut(
        map=report.map_id, mode=report.mode, frames=report.frames, detections=report.detections, fused=report.fused,
        filtered=report.filtered, objects=report.objects, shown=report.shown, relinked=report.relinked,
    )
