"""The sample plugin: `GET /maps/{map}/tasks/count-rooms` and `vimantic count-rooms MAP`."""

from __future__ import annotations

from pathlib import Path

import typer
from fastapi import APIRouter, Depends
from pyoxigraph import NamedNode

from queries.explain import Trace
from queries.map_facts import require_map
from vimantic.api.deps import get_service
from vimantic.cli.backend import open_backend
from vimantic.cli.output import console, reporting
from vimantic.plugins import Plugin
from vimantic.service import Service

router = APIRouter(tags=["sample"])

PLUGIN = Plugin(
    name="count-rooms",
    summary="How many rooms a map has",
    routers=("tests.vimantic.plugin_sample.plugin:router",),
    commands=(("count-rooms", "tests.vimantic.plugin_sample.plugin:count_rooms"),),
    queries=("tests.vimantic.plugin_sample/count_rooms",),
)


@router.get("/maps/{map_id}/tasks/count-rooms")
def count_rooms_route(map_id: str, service: Service = Depends(get_service)) -> dict[str, object]:
    trace = Trace()
    iris = require_map(service.kb, map_id, trace)
    rows = trace.select(service.kb, "tests.vimantic.plugin_sample", "count_rooms", {"graph": NamedNode(iris.graph)})
    return {"map": map_id, "rooms": int(rows[0]["rooms"]) if rows else 0}


def count_rooms(
    map_id: str = typer.Argument(..., metavar="MAP"),
    data: Path | None = typer.Option(None, "--data"),
    server: str | None = typer.Option(None, "--server"),
) -> None:
    """Print how many rooms MAP has."""
    with reporting():
        backend = open_backend(data, server)
        try:
            answer = backend.request("GET", f"/maps/{map_id}/tasks/count-rooms").json()
        finally:
            backend.close()
    console.print(f"{answer['map']} has {answer['rooms']} rooms")
