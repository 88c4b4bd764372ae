"""`GET /plugins`: the task plugins the service loaded, with their routes, CLI commands and queries."""

from __future__ import annotations

from fastapi import APIRouter, Request
from pydantic import BaseModel, ConfigDict, Field

router = APIRouter(tags=["plugins"])


class PluginOut(BaseModel):
    name: str
    summary: str
    routes: list[str] = Field(description="'METHOD /path' of each HTTP route it adds.")
    commands: list[str] = Field(description="The `vimantic` CLI commands it adds.")
    queries: list[str] = Field(description="The .rq files it owns, as <package>/<name>.")


class PluginsOut(BaseModel):
    model_config = ConfigDict(
        json_schema_extra={"examples": [{"plugins": [{
            "name": "find-object", "summary": "Objects of a category ranked by expected cost …",
            "routes": ["POST /maps/{map_id}/tasks/find-object"], "commands": ["find"], "queries": ["queries/closest_objects"],
        }]}]}
    )
    plugins: list[PluginOut]


@router.get("/plugins", response_model=PluginsOut, summary="The task plugins loaded")
def list_plugins(request: Request) -> PluginsOut:
    out = []
    for plugin in request.app.state.plugins:
        routes = [
            f"{method} {route.path}"
            for r in plugin.load_routers()
            for route in r.routes
            for method in sorted(getattr(route, "methods", None) or ())
        ]
        out.append(PluginOut(name=plugin.name, summary=plugin.summary, routes=routes, commands=[n for n, _ in plugin.commands], queries=list(plugin.queries)))
    return PluginsOut(plugins=out)
