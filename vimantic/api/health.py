"""`GET /healthz`: liveness and store status."""

from __future__ import annotations

from fastapi import APIRouter, Depends

from vimantic import __version__
from vimantic.api.deps import get_service
from vimantic.api.models import HealthOut
from vimantic.service import Service

router = APIRouter(tags=["service"])


@router.get("/healthz", response_model=HealthOut, summary="Liveness and store status")
def healthz(service: Service = Depends(get_service)) -> HealthOut:
    kb = service.kb
    if kb.remote_url is not None:
        store, where = "remote", kb.remote_url
    elif kb.path is not None:
        store, where = "disk", str(kb.path)
    else:
        store, where = "memory", None
    return HealthOut(
        status="ok",
        store=store,
        path=where,
        maps=len(service.maps()),
        version=__version__,
        reasoning_pending=0 if service.reasoning is None else service.reasoning.pending,
        compaction="idle" if kb.compaction is None else kb.compaction.state,
    )
