"""Every write route refuses a missing or wrong bearer token, and changes nothing; every read changes nothing.

The routes are read from the app (`tests.security.routes`), so a route added later is checked too: a new write
route that forgets `require_writer` fails here, and so does a "read" that writes.
"""

from __future__ import annotations

import json

import httpx
import pytest
from websockets.exceptions import InvalidStatus, ConnectionClosed
from websockets.sync.client import connect

from tests.conftest import RunningServer
from tests.security.routes import (
    MAP,
    READ_ONLY_WEBSOCKETS,
    TOKEN,
    HttpRoute,
    depends_on,
    fill,
    fingerprint,
    http_routes,
    websocket_paths,
)
from tests.helpers import detection, detections_message
from vimantic.api import create_app
from vimantic.config import Settings
from vimantic.service import Service


def _app_routes() -> tuple[list[HttpRoute], list[str]]:
    with Service.open(None) as service:
        app = create_app(service, Settings())
        return http_routes(app), websocket_paths(app)


ROUTES, WEBSOCKETS = _app_routes()
WRITES = [r for r in ROUTES if r.is_write]
READS = [r for r in ROUTES if not r.is_write]
WRITE_SOCKETS = [p for p in WEBSOCKETS if p not in READ_ONLY_WEBSOCKETS]
BAD_AUTHORIZATION = [
    None,
    "Bearer",
    "Bearer wrong",
    f"Bearer {TOKEN[:-1]}",
    f"Bearer {TOKEN}x",
    f"Bearer  {TOKEN} {TOKEN}",
    f"Basic {TOKEN}",
    f"Token {TOKEN}",
    TOKEN,
]
"""Missing, no token, truncated, extended, doubled, wrong scheme, no scheme."""
REACHABLE = {"map_id": "ghost-map", "name": "ghost", "object_id": "999999", "robot": "ghost"}
"""Path values for the control request with the right token: past the token check, onto nothing that exists."""


def _headers(authorization: str | None) -> dict[str, str]:
    headers = {"Content-Type": "application/json"}
    if authorization is not None:
        headers["Authorization"] = authorization
    return headers


def test_the_app_has_write_routes_to_check() -> None:
    assert len(WRITES) >= 10 and {"PUT /maps/{map_id}", "POST /maps/{map_id}/ingest"} <= {str(r) for r in WRITES}
    assert "/maps/{map_id}/robots/{robot}" in WRITE_SOCKETS


@pytest.mark.parametrize("route", WRITES, ids=str)
def test_every_write_route_depends_on_the_writer_check(route: HttpRoute) -> None:
    assert depends_on(route.route, "require_writer"), f"{route} writes but does not depend on require_writer"


@pytest.mark.parametrize("route", WRITES, ids=str)
def test_every_write_route_refuses_a_missing_or_wrong_token_and_changes_nothing(secured: RunningServer, route: HttpRoute) -> None:
    before = fingerprint(secured)
    with httpx.Client(base_url=secured.url, timeout=30) as http:
        for authorization in BAD_AUTHORIZATION:
            answer = http.request(route.method, route.url(), content=b"{}", headers=_headers(authorization), params={"graph": "https://example.org/g"})
            assert answer.status_code == 401, f"{route} with Authorization {authorization!r}: {answer.status_code} {answer.text[:200]}"
            assert answer.headers.get("www-authenticate", "").startswith("Bearer")
            assert "error" in answer.json()
        # Control: the right token gets past the check (to a 2xx/4xx about the request itself, never a 401).
        answer = http.request(
            route.method, route.url(**REACHABLE), content=b"{}", headers=_headers(f"Bearer {TOKEN}"), params={"graph": "https://example.org/ghost"}
        )
        assert answer.status_code != 401 and answer.status_code < 500, f"{route} with the token: {answer.status_code} {answer.text[:200]}"
    after = fingerprint(secured)
    assert {q for q in before ^ after if "ghost" not in q} == set(), f"{route}: a refused request changed the store"


@pytest.mark.parametrize("route", READS, ids=str)
def test_every_read_route_leaves_the_store_as_it_was(secured: RunningServer, route: HttpRoute) -> None:
    before = fingerprint(secured)
    body = json.dumps({"category": "bottle", "from": {"x": 0, "y": 0}, "to": {"x": 1, "y": 1}, "room_category": "kitchen", "objects": [], "rooms": []})
    with httpx.Client(base_url=secured.url, timeout=30) as http:
        answer = http.request(route.method, route.url(), content=body.encode(), headers=_headers(None), params={"query": "ASK {}"})
    assert answer.status_code < 500, f"{route}: {answer.status_code} {answer.text[:200]}"
    assert fingerprint(secured) == before, f"{route} is listed as a read but changed the store"


@pytest.mark.parametrize(
    ("content_type", "body"),
    [
        ("application/sparql-update", "INSERT DATA { GRAPH <https://w3id.org/vimantic/map/anto> { <urn:x> <urn:p> <urn:o> } }"),
        ("application/x-www-form-urlencoded", "update=DROP%20ALL"),
    ],
)
def test_a_sparql_update_without_the_token_is_refused(secured: RunningServer, content_type: str, body: str) -> None:
    before = fingerprint(secured)
    with httpx.Client(base_url=secured.url, timeout=30) as http:
        for authorization in BAD_AUTHORIZATION:
            headers = {"Content-Type": content_type, **({"Authorization": authorization} if authorization else {})}
            answer = http.post("/sparql", content=body.encode(), headers=headers)
            assert answer.status_code == 401, f"{content_type} with {authorization!r}: {answer.status_code} {answer.text[:200]}"
    assert fingerprint(secured) == before


def test_dispatching_a_robot_needs_the_token(secured: RunningServer) -> None:
    body = {"category": "bottle", "room_category": "kitchen", "dispatch": True}
    with httpx.Client(base_url=secured.url, timeout=30) as http:
        for authorization in BAD_AUTHORIZATION:
            answer = http.post(f"/maps/{MAP}/tasks/choose-robot", json=body, headers={k: v for k, v in _headers(authorization).items()})
            assert answer.status_code == 401, f"{authorization!r}: {answer.status_code} {answer.text[:200]}"


def _socket_url(secured: RunningServer, path: str, **query: str) -> str:
    url = secured.url.replace("http://", "ws://") + fill(path)
    if path == "/rosbridge":
        query = {"map": MAP, **query}
    return url + ("?" + "&".join(f"{k}={v}" for k, v in query.items()) if query else "")


@pytest.mark.parametrize("path", WRITE_SOCKETS)
def test_every_write_websocket_refuses_a_missing_or_wrong_token(secured: RunningServer, path: str) -> None:
    before = fingerprint(secured)
    message = json.dumps(detections_message(99, detection("bottle"), robot="r1"))
    for authorization in BAD_AUTHORIZATION:
        headers = {"Authorization": authorization} if authorization else None
        try:
            with connect(_socket_url(secured, path), additional_headers=headers, open_timeout=10) as ws:
                ws.send(message)
                # Not refused at the handshake: then it must close (policy) without storing anything.
                while True:
                    ws.recv(timeout=10)
        except InvalidStatus as refused:
            assert refused.response.status_code in (401, 403), f"{path} {authorization!r}: {refused.response.status_code}"
        except ConnectionClosed as closed:
            assert closed.rcvd is not None and closed.rcvd.code == 1008, f"{path} {authorization!r}: closed with {closed.rcvd}"
    for token in ("wrong", TOKEN[:-1]):
        try:
            with connect(_socket_url(secured, path, token=token), open_timeout=10) as ws:
                ws.send(message)
                while True:
                    ws.recv(timeout=10)
        except InvalidStatus as refused:
            assert refused.response.status_code in (401, 403)
        except ConnectionClosed as closed:
            assert closed.rcvd is not None and closed.rcvd.code == 1008
    assert fingerprint(secured) == before, f"{path}: a refused connection changed the store"
    # Control: the token opens it.
    with connect(_socket_url(secured, path), additional_headers={"Authorization": f"Bearer {TOKEN}"}, open_timeout=10) as ws:
        ws.ping().wait(10)
