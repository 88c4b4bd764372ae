"""The FastAPI application: routes from one module per concept, errors mapped once, bodies limited.

A route module may also define `lifespan(app)`, an async context manager entered when the app starts and
left when it stops (for background tasks such as outgoing robot connections).
"""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import AsyncExitStack, asynccontextmanager

from fastapi import FastAPI

from vimantic import __version__
from vimantic.api import errors, health, ingest, maps, objects, plugins, sparql
from vimantic.api import robots_ws
from vimantic.api import robots, rosbridge
from vimantic.api import events, grid_image, map_settings, web
from vimantic.api import auth, export, graph_store
from vimantic.api import rooms
from vimantic.api import fusion
from vimantic.api.limits import BodyLimit
from vimantic.config import Settings
from vimantic.plugins import discover as discover_plugins
from vimantic.service import Service

DESCRIPTION = """
A semantic-map knowledge service for indoor robots: robots stream packed object detections and their
localization, the service fuses them into objects in an Oxigraph store under an OWL ontology, and answers
task queries. Writes need `Authorization: Bearer <token>` when the service has a token.
"""

ROUTE_MODULES = (health, maps, ingest, objects, plugins, sparql, robots_ws, map_settings, events, grid_image, web, rosbridge, robots, graph_store, export, rooms, fusion)


def create_app(service: Service, settings: Settings) -> FastAPI:
    """The app over an open service; the caller owns the service and closes it."""

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        async with AsyncExitStack() as stack:
            for module in ROUTE_MODULES:
                if hasattr(module, "lifespan"):
                    await stack.enter_async_context(module.lifespan(app))
            yield

    app = FastAPI(title="vimantic", version=__version__, description=DESCRIPTION, lifespan=lifespan)
    app.state.service = service
    app.state.settings = settings
    errors.install(app)
    for module in ROUTE_MODULES:
        app.include_router(module.router)
    # Task plugins (entry-point group vimantic.plugins; vimantic's own tasks are plugins too).
    app.state.plugins = discover_plugins()
    for plugin in app.state.plugins:
        for router in plugin.load_routers():
            app.include_router(router)
    app.add_middleware(BodyLimit, max_bytes=settings.max_body_bytes)
    auth.install(app, settings)  # read protection and CORS, when configured
    return app
