"""The app's routes, enumerated from the app itself, so that a route added later is covered without editing
these tests; and the map every security test runs against.

A route is a *write* unless it is a GET/HEAD, or one of the few POSTs listed in `READ_ONLY_POSTS` (task
queries that take a JSON body). A websocket is a write unless it is in `READ_ONLY_WEBSOCKETS`. The lists are
deliberately explicit: a new POST route is a write until someone lists it here, and the tests check that every
listed read leaves the store as it was.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from fastapi import FastAPI
from starlette.routing import BaseRoute, Mount, Route, WebSocketRoute

from tests.conftest import RunningServer
from tests.helpers import detection, detections_message, ndjson, localization

TOKEN = "s3cret-token-for-security-tests"
MAP, OTHER = "anto", "other"
SECRET_ROBOT = "spy-robot-7"
"""The other map's robot: no answer about `anto` may name it."""
READ_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})
READ_ONLY_POSTS = frozenset(
    {
        "/sparql",  # queries; an update in the same route needs the token (tested on its own)
        "/maps/{map_id}/tasks/find-object",
        "/maps/{map_id}/tasks/find-for",
        "/maps/{map_id}/tasks/ask",
        "/maps/{map_id}/tasks/path",
        "/maps/{map_id}/tasks/choose-robot",  # without `dispatch`; dispatching needs the token (tested on its own)
        "/maps/{map_id}/report",  # a report against a ground truth in the body; stores nothing
    }
)
READ_ONLY_WEBSOCKETS = frozenset({"/maps/{map_id}/events"})
PATH_VALUES = {"map_id": MAP, "object_id": "1", "robot": "r1", "name": "r1", "relative": "index.html"}
"""What each path parameter is filled with to reach a real resource of the seeded map."""


@dataclass(frozen=True)
class HttpRoute:
    method: str
    path: str
    route: Route

    @property
    def is_write(self) -> bool:
        return self.method not in READ_METHODS and not (self.method == "POST" and self.path in READ_ONLY_POSTS)

    def url(self, **values: str) -> str:
        return fill(self.path, **values)

    def __str__(self) -> str:
        return f"{self.method} {self.path}"


def _flatten(routes: list[BaseRoute]) -> Iterator[BaseRoute]:
    for route in routes:
        inner = getattr(route, "original_router", None)  # FastAPI ≥ 0.16x keeps included routers as a whole
        if inner is not None:
            yield from _flatten(inner.routes)
        elif isinstance(route, Mount):
            yield from _flatten(route.routes)
        else:
            yield route


def http_routes(app: FastAPI) -> list[HttpRoute]:
    out = []
    for route in _flatten(app.routes):
        if isinstance(route, Route):
            out.extend(HttpRoute(method, route.path, route) for method in sorted(route.methods or ()) if method != "HEAD")
    return out


def websocket_paths(app: FastAPI) -> list[str]:
    return sorted({route.path for route in _flatten(app.routes) if isinstance(route, WebSocketRoute) or type(route).__name__ == "APIWebSocketRoute"})


def fill(path: str, **values: str) -> str:
    """`path` with each `{name}` (or `{name:converter}`) replaced by `values`, else `PATH_VALUES`."""
    merged = {**PATH_VALUES, **values}
    return re.sub(r"\{(\w+)(?::\w+)?\}", lambda m: merged.get(m.group(1), "x"), path)


def depends_on(route: Route, name: str) -> bool:
    """Whether a FastAPI route's dependency tree includes a dependency called `name`."""
    def walk(dependant: Any) -> bool:
        return any(getattr(d.call, "__name__", "") == name or walk(d) for d in dependant.dependencies)

    dependant = getattr(route, "dependant", None)
    return dependant is not None and walk(dependant)


def seed(server: RunningServer, token: str | None = TOKEN) -> None:
    """Two maps: `anto` (bottles, a cup, a chair; robot r1) and `other` (robot `SECRET_ROBOT`, never to leak)."""
    headers = {"Authorization": f"Bearer {token}"} if token else {}
    layout = {
        "rooms": [
            {"id": "kitchen1", "polygon": [[0, 0], [4, 0], [4, 3], [0, 3]], "category": "kitchen"},
            {"id": "corridor1", "polygon": [[4, 0], [6, 0], [6, 3], [4, 3]], "category": "corridor"},
        ],
        "doors": [{"rooms": ["kitchen1", "corridor1"], "at": [4, 1.5]}],
    }
    with server.client(headers=headers) as http:
        for map_id in (MAP, OTHER):
            http.put(f"/maps/{map_id}", json=layout).raise_for_status()
        anto = [localization(1, 1.0, 1.0)] + [
            detections_message(seq, detection("bottle", 1.0, 0.0), detection("bottle", 0.2, 1.2), detection("cup", 0.5, -0.6), detection("chair", 1.5, 0.5))
            for seq in range(2, 6)
        ]
        other = [detections_message(seq, detection("teddy bear", 1.0, 0.0), robot=SECRET_ROBOT) for seq in range(1, 4)]
        for map_id, messages in ((MAP, anto), (OTHER, other)):
            answer = http.post(f"/maps/{map_id}/ingest", content=ndjson(*messages), headers={"Content-Type": "application/x-ndjson"})
            answer.raise_for_status()


def fingerprint(server: RunningServer) -> frozenset[str]:
    """Every asserted quad of the store, to compare before and after a request.

    The maps' inferred graphs (`…/inferred`) are left out: the live reasoner rewrites them in the background after
    the seeding writes, whenever it gets to them, so they may change during any request."""
    return frozenset(str(quad) for quad in server.service.kb.store if not (str(quad.graph_name).endswith("/inferred>")))
