"""Bodies and websocket frames over the limit are refused, and change nothing.

The module's server has a 64 KiB body limit and a 16 KiB robot frame limit (`tests.security.conftest`). Every
route that takes a body gets one just over the limit, declared (Content-Length) and chunked (none): 413 and the
store unchanged. A robot websocket frame over its limit closes the connection with 1009 after acknowledging
what came before; a rosbridge op over the body limit gets an error status. A body just under the limit passes.
"""

from __future__ import annotations

import json
from collections.abc import Iterator

import httpx
import pytest
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

from kb.iris import MapIris
from tests.conftest import RunningServer
from tests.helpers import detection, detections_message, ndjson
from tests.security.conftest import LIMITS
from tests.security.routes import MAP, TOKEN, HttpRoute, fingerprint, http_routes
from vimantic.api import create_app
from vimantic.config import Settings
from vimantic.service import Service

AUTH = {"Authorization": f"Bearer {TOKEN}"}
MAX_BODY = LIMITS["max_body_bytes"]
MAX_FRAME = LIMITS["ws_max_frame_bytes"]


def _body_routes() -> list[HttpRoute]:
    with Service.open(None) as service:
        return [r for r in http_routes(create_app(service, Settings())) if r.method in ("POST", "PUT", "PATCH", "DELETE")]


BODY_ROUTES = _body_routes()


def _padded(size: int) -> bytes:
    """A JSON document of exactly `size` bytes."""
    head = b'{"pad": "'
    return head + b"x" * (size - len(head) - 2) + b'"}'


def _chunks(body: bytes, size: int = 8192) -> Iterator[bytes]:
    for start in range(0, len(body), size):
        yield body[start : start + size]


@pytest.mark.parametrize("route", BODY_ROUTES, ids=str)
def test_a_body_over_the_limit_is_refused_with_413(secured: RunningServer, route: HttpRoute) -> None:
    before = fingerprint(secured)
    body = _padded(MAX_BODY + 1)
    headers = {**AUTH, "Content-Type": "application/json"}
    with httpx.Client(base_url=secured.url, timeout=30) as http:
        declared = http.request(route.method, route.url(), content=body, headers=headers)
        assert declared.status_code == 413, f"{route}: {declared.status_code} {declared.text[:200]}"
        chunked = http.request(route.method, route.url(), content=_chunks(body), headers=headers)
        assert chunked.status_code == 413, f"{route} (chunked): {chunked.status_code} {chunked.text[:200]}"
        assert "limit" in chunked.json()["error"]
    assert fingerprint(secured) == before


def test_a_batch_just_under_the_limit_is_ingested(secured: RunningServer) -> None:
    messages, seq = [], 1000
    while len(ndjson(*messages, detections_message(seq, detection("bottle")))) <= MAX_BODY:
        messages.append(detections_message(seq, detection("bottle")))
        seq += 1
    body = ndjson(*messages)
    assert MAX_BODY - 1000 <= len(body) <= MAX_BODY
    answer = httpx.post(f"{secured.url}/maps/{MAP}/ingest", content=body, headers={**AUTH, "Content-Type": "application/x-ndjson"}, timeout=30)
    assert answer.status_code == 200, answer.text
    assert answer.json()["accepted"] + answer.json()["duplicates"] == len(messages)


def test_a_robot_frame_over_the_limit_closes_1009_after_acknowledging_the_rest(secured: RunningServer) -> None:
    before = fingerprint(secured)
    url = secured.url.replace("http://", "ws://") + f"/maps/{MAP}/robots/r1"
    small = json.dumps(detections_message(2000, detection("bottle")))
    big = json.dumps({**detections_message(2001, detection("bottle")), "padding": "x" * MAX_FRAME})  # unknown fields are ignored
    assert len(big) > MAX_FRAME
    answers = []
    with connect(url, additional_headers=AUTH, open_timeout=10, max_size=None) as ws:
        assert json.loads(ws.recv(timeout=10))["type"] == "hello"
        ws.send(small)
        ws.send(big)
        with pytest.raises(ConnectionClosed) as closed:
            while True:
                answers.append(json.loads(ws.recv(timeout=10)))
    assert closed.value.rcvd is not None and closed.value.rcvd.code == 1009
    assert {"ack": 2000} in answers
    after = fingerprint(secured)
    assert not any(MapIris.of(MAP).frame("r1", 2001) in quad for quad in after - before), "the oversized frame was stored"


def test_a_rosbridge_op_over_the_limit_is_refused_with_an_error_status(secured: RunningServer) -> None:
    before = fingerprint(secured)
    url = secured.url.replace("http://", "ws://") + f"/maps/{MAP}/rosbridge?robot=r9"
    big = json.dumps({"op": "publish", "topic": "/ViMantic/Detections", "msg": {"pad": "x" * (MAX_BODY + 1)}})
    with connect(url, additional_headers=AUTH, open_timeout=10, max_size=None) as ws:
        ws.send(big)
        status = json.loads(ws.recv(timeout=10))
    assert status["op"] == "status" and status["level"] == "error", status
    assert fingerprint(secured) == before
