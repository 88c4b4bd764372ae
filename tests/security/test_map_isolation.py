"""Path parameters cannot reach another map's graph.

Every route with `{map_id}` is called, with the token, with hostile map ids (dot segments, encoded slashes,
encoded IRIs, a trailing newline) sent as raw request targets (no client normalises them away); robot names with
`>` and IRI syntax go into the robot paths, websocket paths and ingest messages. Checks: no 5xx; nothing
answered names the other map's resources; the other map's graph is unchanged; every statement written lies in
`anto`'s graph about `anto`'s resources.
"""

from __future__ import annotations

import http.client
import json
from urllib.parse import quote, urlsplit

import httpx
import pytest
from pyoxigraph import NamedNode
from websockets.exceptions import ConnectionClosed, InvalidStatus
from websockets.sync.client import connect

from kb.iris import MapIris
from tests.conftest import RunningServer
from tests.helpers import detection, detections_message, ndjson
from tests.security.routes import MAP, OTHER, SECRET_ROBOT, TOKEN, HttpRoute, http_routes, websocket_paths
from vimantic.api import create_app
from vimantic.config import Settings
from vimantic.service import Service

HOSTILE_MAP_IDS = [
    "..",
    "../other",
    "anto/../other",
    "..%2Fother",
    "anto%2F..%2Fother",
    "%2e%2e%2fother",
    "other%0A",
    "other%00",
    "other%20",
    "anto%3E%20%3Chttps%3A%2F%2Fw3id.org%2Fvimantic%2Fmap%2Fother",
    quote("https://w3id.org/vimantic/map/other", safe=""),
    "https:%2F%2Fw3id.org%2Fvimantic%2Fmap%2Fother",
    "other%2Finferred",
    "%C0%AEother",
]
HOSTILE_ROBOTS = [
    "r1>",
    "r1> <https://w3id.org/vimantic/map/other/robot/x",
    "x%3E%20%3Chttps%3A%2F%2Fw3id.org%2Fvimantic%2Fmap%2Fother%3E",
    "../../other/robot/spy-robot-7",
    "a#b",
    "a\\u003Eb",
]
AUTH = {"Authorization": f"Bearer {TOKEN}", "Content-Type": "application/json"}


def _routes() -> tuple[list[HttpRoute], list[str]]:
    with Service.open(None) as service:
        app = create_app(service, Settings())
        return [r for r in http_routes(app) if "{map_id}" in r.path], websocket_paths(app)


MAP_ROUTES, WEBSOCKETS = _routes()


def _graph(server: RunningServer, map_id: str) -> frozenset[str]:
    return frozenset(str(q) for q in server.service.kb.store.quads_for_pattern(None, None, None, NamedNode(MapIris.of(map_id).graph)))


def _raw(server: RunningServer, method: str, target: str, body: bytes = b"{}") -> tuple[int, str]:
    """Send `target` exactly as given (http.client does not normalise dot segments or decode escapes)."""
    url = urlsplit(server.url)
    connection = http.client.HTTPConnection(url.hostname, url.port, timeout=30)
    try:
        connection.request(method, target, body=body, headers=AUTH)
        answer = connection.getresponse()
        return answer.status, answer.read().decode("utf-8", errors="replace")
    finally:
        connection.close()


def _assert_anto_only(server: RunningServer, before_other: frozenset[str]) -> None:
    assert _graph(server, OTHER) == before_other, "the other map's graph changed"
    base = MapIris.of(MAP).base
    for quad in server.service.kb.store.quads_for_pattern(None, None, None, NamedNode(MapIris.of(MAP).graph)):
        subject = quad.subject.value
        assert subject == MapIris.of(MAP).graph or subject.startswith(base), f"a statement about {subject} in map {MAP}"


@pytest.mark.parametrize("route", MAP_ROUTES, ids=str)
def test_hostile_map_ids_reach_no_other_map(secured: RunningServer, route: HttpRoute) -> None:
    before_other = _graph(secured, OTHER)
    for map_id in HOSTILE_MAP_IDS:
        status, text = _raw(secured, route.method, route.url(map_id=map_id))
        assert status < 500, f"{route} with map id {map_id!r}: {status} {text[:200]}"
        assert 400 <= status < 500, f"{route} with map id {map_id!r} was accepted: {status} {text[:200]}"
        assert SECRET_ROBOT not in text and f"/map/{OTHER}/" not in text, f"{route} with {map_id!r} answered about the other map"
    _assert_anto_only(secured, before_other)


def test_hostile_robot_names_stay_inside_their_map(secured: RunningServer) -> None:
    before_other = _graph(secured, OTHER)
    messages = [detections_message(500 + i, detection("bottle"), robot=robot.replace("%", "")) for i, robot in enumerate(HOSTILE_ROBOTS)]
    with httpx.Client(base_url=secured.url, timeout=30, headers=AUTH) as http:
        answer = http.post(f"/maps/{MAP}/ingest?partial=true", content=ndjson(*messages), headers={"Content-Type": "application/x-ndjson"})
        assert answer.status_code in (200, 422), answer.text
        for robot in HOSTILE_ROBOTS:
            status, text = _raw(secured, "DELETE", f"/maps/{MAP}/robots/{quote(robot, safe='%')}")
            assert status < 500 and SECRET_ROBOT not in text, (robot, status, text)
            status, text = _raw(secured, "POST", f"/maps/{MAP}/robots/{quote(robot, safe='%')}/goal", json.dumps({"x": 0, "y": 0, "yaw": 0}).encode())
            assert status < 500 and SECRET_ROBOT not in text, (robot, status, text)
    _assert_anto_only(secured, before_other)


def _is_answer(frame: dict[str, object]) -> bool:
    """An acknowledgement or a refusal of the frame sent (robot protocol), or a rosbridge status."""
    return "ack" in frame or "error" in frame or frame.get("op") == "status"


@pytest.mark.parametrize("path", [p for p in WEBSOCKETS if "{map_id}" in p])
def test_hostile_ids_in_websocket_paths_reach_no_other_map(secured: RunningServer, path: str) -> None:
    before_other = _graph(secured, OTHER)
    base = secured.url.replace("http://", "ws://")
    targets = [path.replace("{map_id}", m).replace("{robot}", "r1") for m in HOSTILE_MAP_IDS if "/" not in m]
    targets += [path.replace("{map_id}", MAP).replace("{robot}", quote(r, safe="%")) for r in HOSTILE_ROBOTS if "{robot}" in path]
    for target in targets:
        robot = target.rsplit("/", 1)[-1] if "{robot}" in path else "r1"
        try:
            with connect(base + target, additional_headers=AUTH, open_timeout=10) as ws:
                ws.send(json.dumps(detections_message(900, detection("bottle"), robot=robot)))
                while not _is_answer(json.loads(ws.recv(timeout=10))):
                    pass
        except (InvalidStatus, ConnectionClosed, TimeoutError):
            pass  # refused, closed, or it answered and we stopped listening: the store decides below
    _assert_anto_only(secured, before_other)
