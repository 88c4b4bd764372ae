"""`GET /maps/{map}/export` (the map as a self-contained OWL ontology) and `POST /maps/{map}/import`."""

from __future__ import annotations

import asyncio

from fastapi import APIRouter, Depends, Query, Request
from fastapi.responses import Response

from kb.export import EXTENSIONS, FORMATS, export_map, import_map
from kb.results import GRAPH_FORMATS
from vimantic.api.auth import require_writer
from vimantic.api.deps import committed, get_service
from vimantic.api.maps import MapId
from vimantic.service import Service

router = APIRouter(tags=["maps"])

MEDIA_TYPES = {"turtle": "text/turtle", "rdfxml": "application/rdf+xml", "nquads": "application/n-quads", "ntriples": GRAPH_FORMATS["ntriples"].media_type}
FORMAT_PATTERN = "^(" + "|".join(FORMATS) + ")$"


@router.get(
    "/maps/{map_id}/export",
    summary="The map as an OWL ontology (T-box + A-box), for Protégé, rdflib, owlready2",
    responses={200: {"content": {m: {} for m in MEDIA_TYPES.values()}}, 404: {"description": "No such map"}},
)
async def export(
    map_id: str = MapId,
    format: str = Query("turtle", pattern=FORMAT_PATTERN, description="turtle, rdfxml (owlready2, Protégé), nquads (keeps the graphs), ntriples."),
    inferred: bool = Query(False, description="Include the map's inferred graph."),
    service: Service = Depends(get_service),
) -> Response:
    body = await asyncio.to_thread(export_map, service.kb, map_id, format, inferred=inferred)
    filename = f"{map_id}.{EXTENSIONS[format]}"
    return Response(body, media_type=MEDIA_TYPES[format], headers={"Content-Disposition": f'attachment; filename="{filename}"'})


def format_named_by(content_type: str | None) -> str:
    """The import format a Content-Type names (text/turtle, application/rdf+xml, application/n-quads,
    application/n-triples); Turtle for none or any other (curl's default form type included)."""
    media_type = (content_type or "").split(";")[0].strip().lower()
    return next((name for name, media in MEDIA_TYPES.items() if media == media_type), "turtle")


@router.post(
    "/maps/{map_id}/import",
    dependencies=[Depends(require_writer)],
    summary="Write a map from an export (or any file describing one map) as this map",
    responses={409: {"description": "The map exists and replace is false"}, 422: {"description": "Unparsable, or not one map"}},
)
async def import_(
    request: Request,
    map_id: str = MapId,
    format: str | None = Query(None, pattern=FORMAT_PATTERN, description="turtle, rdfxml, nquads, ntriples; default: from Content-Type, else turtle."),
    replace: bool = Query(False, description="Replace the map when it exists."),
    service: Service = Depends(get_service),
) -> dict[str, object]:
    if format is None:
        format = format_named_by(request.headers.get("content-type"))
    data = await request.body()
    future = await asyncio.to_thread(import_map, service.kb, map_id, data, format, replace=replace, invalidate=service.ingestion.invalidate)
    report = await committed(future)
    await committed(service.ingestion.rewritten([map_id]))  # the map's followers re-read it
    return {
        "map": report.map,
        "source_map": report.source_map,
        "statements": report.statements,
        "inferred": report.inferred,
        "skipped": report.skipped,
        "replaced": report.replaced,
    }
