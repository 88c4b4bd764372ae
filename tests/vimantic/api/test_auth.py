"""Auth: every write route of the app refuses a missing and a wrong token (found by walking the app's routes,
so that a route added later is held to it too); reads protected on request; CORS off unless configured."""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from websockets.exceptions import InvalidStatus, WebSocketException
from websockets.sync.client import connect

from tests.conftest import RunningServer, start_server
from tests.helpers import TWO_ROOMS
from vimantic.api import create_app
from vimantic.cli.serve import check_exposure, is_loopback
from vimantic.config import Settings
from vimantic.service import Service

TOKEN = "route-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}

READS_BY_POST = {
    "/sparql": "queries by POST; its updates are checked in test_sparql_protocol",
    "/maps/{map_id}/tasks/find-object": "a task query",
    "/maps/{map_id}/tasks/choose-robot": "a task query; with dispatch it needs the token (checked below)",
    "/maps/{map_id}/tasks/path": "a task query",
    "/maps/{map_id}/tasks/find-for": "a task query",
    "/maps/{map_id}/tasks/ask": "a task query (a request in words)",
    "/maps/{map_id}/report": "compares a posted ground truth with the map; writes nothing",
}
"""POST routes that only read. A new non-GET route must need the token or be listed here, with the reason."""

READ_WEBSOCKETS = {"/maps/{map_id}/events": "the web page's live feed of a map"}
"""Websocket routes that only read; every other one carries a robot's data in and needs the token."""


@pytest.fixture
def server_settings() -> Settings:
    return Settings(token=TOKEN)


@pytest.fixture
def client(server: RunningServer) -> Iterator[httpx.Client]:
    with server.client() as c:
        assert c.put("/maps/anto", json=TWO_ROOMS, headers=AUTH).status_code == 201
        yield c


def _routes(service: Service) -> list[Any]:
    """Every route of the app, also those of included routers."""

    def walk(routes: list[Any]) -> Iterator[Any]:
        for route in routes:
            if hasattr(route, "original_router"):  # FastAPI ≥ 0.116 keeps included routers as such
                yield from walk(route.original_router.routes)
            else:
                yield route

    return list(walk(create_app(service, Settings(token=TOKEN)).routes))


def _concrete(path: str) -> str:
    values = {"map_id": "anto", "object_id": "1", "robot": "r1", "name": "r1"}
    return re.sub(r"\{(\w+)(?::\w+)?\}", lambda m: values.get(m.group(1), "x"), path)


def _write_routes(service: Service) -> list[tuple[str, str]]:
    found = []
    for route in _routes(service):
        for method in sorted(getattr(route, "methods", None) or ()):
            if method in ("GET", "HEAD", "OPTIONS"):
                continue
            if method == "POST" and route.path in READS_BY_POST:
                continue
            found.append((method, route.path))
    return found


def test_the_app_has_the_write_routes_this_test_knows_of(service: Service) -> None:
    routes = set(_write_routes(service))
    expected = {("PUT", "/maps/{map_id}"), ("DELETE", "/maps/{map_id}"), ("POST", "/maps/{map_id}/ingest"), ("PUT", "/store"), ("POST", "/store"), ("DELETE", "/store"), ("POST", "/maps/{map_id}/import")}
    assert expected <= routes


def test_every_write_route_refuses_a_missing_and_a_wrong_token(server: RunningServer, client: httpx.Client) -> None:
    server.settle()  # the new map's inferred graph is written first, or it would land during the requests
    before = client.get("/sparql", params={"query": "SELECT (COUNT(*) AS ?n) WHERE { GRAPH ?g { ?s ?p ?o } }"}).json()
    failures = []
    for method, path in _write_routes(server.service):
        url = _concrete(path) + ("?graph=https://example.org/g" if path == "/store" else "")
        for headers in ({}, {"Authorization": "Bearer not-the-token"}, {"Authorization": TOKEN}):
            response = client.request(method, url, headers={"Content-Type": "application/json", **headers}, content=b"{}")
            if response.status_code != 401:
                failures.append(f"{method} {path} with {headers or 'no token'}: {response.status_code} {response.text[:100]}")
    assert failures == [], "write routes must depend on vimantic.api.auth.require_writer (or be listed in READS_BY_POST)"
    after = client.get("/sparql", params={"query": "SELECT (COUNT(*) AS ?n) WHERE { GRAPH ?g { ?s ?p ?o } }"}).json()
    assert after == before  # nothing was written


def test_a_dispatching_choose_robot_needs_the_token(client: httpx.Client) -> None:
    response = client.post("/maps/anto/tasks/choose-robot", json={"room_category": "kitchen", "dispatch": True})
    assert response.status_code == 401


def test_robot_websockets_refuse_a_missing_token(server: RunningServer) -> None:
    refused = []
    for route in _routes(server.service):
        if getattr(route, "methods", None) is None and route.path not in READ_WEBSOCKETS and hasattr(route, "path"):
            url = server.url.replace("http://", "ws://") + _concrete(route.path)
            try:
                with connect(url, open_timeout=5, close_timeout=1) as socket:
                    socket.recv(timeout=5)  # a server that accepts must close at once
                refused.append((route.path, False))
            except InvalidStatus as error:
                refused.append((route.path, error.response.status_code in (401, 403)))
            except (WebSocketException, TimeoutError):
                refused.append((route.path, True))
    assert refused and all(ok for _, ok in refused), refused


# ------------------------------------------------------------------------------------ protected reads, CORS
@pytest.fixture
def guarded(tmp_path: Path) -> Iterator[str]:
    with Service.open(tmp_path / "guarded") as service:
        server, thread, url = start_server(service, Settings(token=TOKEN, protect_reads=True, cors_origins=("https://planner.example",)))
        yield url
        server.should_exit = True
        thread.join(10)


@pytest.mark.parametrize("path", ["/maps", "/sparql?query=ASK%7B%7D", "/store?default", "/maps/anto/objects", "/openapi.json"])
def test_protected_reads_need_the_token(guarded: str, path: str) -> None:
    with httpx.Client(base_url=guarded) as c:
        assert c.get(path).status_code == 401
        assert c.get(path, headers={"Authorization": "Bearer wrong"}).status_code == 401
        assert c.get(path, headers=AUTH).status_code in (200, 404)
        assert c.get("/healthz").status_code == 200


def test_protected_reads_cover_websockets(guarded: str) -> None:
    with pytest.raises(InvalidStatus):
        with connect(guarded.replace("http://", "ws://") + "/maps/anto/events", open_timeout=5):
            pass


def test_cors_answers_only_the_configured_origin(guarded: str, server: RunningServer) -> None:
    preflight = {"Origin": "https://planner.example", "Access-Control-Request-Method": "POST", "Access-Control-Request-Headers": "authorization"}
    with httpx.Client(base_url=guarded) as c:
        allowed = c.options("/sparql", headers=preflight)
        assert allowed.status_code == 200 and allowed.headers["access-control-allow-origin"] == "https://planner.example"
        other = c.options("/sparql", headers={**preflight, "Origin": "https://evil.example"})
        assert "access-control-allow-origin" not in other.headers
    with server.client() as c:  # the default: no CORS at all
        response = c.get("/healthz", headers={"Origin": "https://planner.example"})
        assert "access-control-allow-origin" not in response.headers


def test_binding_beyond_loopback_without_a_token_is_warned_of(capsys: pytest.CaptureFixture[str]) -> None:
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost") and not is_loopback("0.0.0.0")
    check_exposure(Settings(host="127.0.0.1"))
    assert capsys.readouterr().err == ""
    check_exposure(Settings(host="0.0.0.0"))
    assert "without a token" in capsys.readouterr().err
    check_exposure(Settings(host="0.0.0.0", token=TOKEN))
    assert capsys.readouterr().err == ""
