"""The routes the web page adds, over plain HTTP and a real websocket client: the page's files, the live feed
of changes, one object with its detections, and a map's settings."""

from __future__ import annotations

import json
import struct
import time
import zlib
from collections.abc import Iterator

import httpx
import pytest
from pyoxigraph import NamedNode
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import ClientConnection, connect

from ingest.events import ChangeEvent
from kb import vocabulary as v
from kb.iris import MapIris
from tests.conftest import RunningServer, start_server
from tests.helpers import TWO_ROOMS, detection, detections_message, localization, map_statements
from tests.vimantic.web.helpers import tiny_grid
from vimantic.api import events as live_module
from vimantic.api.events import MAX_PENDING_OBJECTS, Pending
from vimantic.config import Settings


@pytest.fixture
def client(server: RunningServer) -> Iterator[httpx.Client]:
    with server.client() as c:
        assert c.put("/maps/anto", json=TWO_ROOMS).status_code == 201
        yield c


def events(server: RunningServer, map_id: str = "anto") -> ClientConnection:
    return connect(server.url.replace("http://", "ws://") + f"/maps/{map_id}/events", open_timeout=10)


def receive(socket: ClientConnection) -> dict:  # type: ignore[type-arg]
    return json.loads(socket.recv(timeout=10))


# ---------------------------------------------------------------------------------------------- files
def test_the_page_and_its_modules_are_served(client: httpx.Client) -> None:
    page = client.get("/")
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    assert '<script type="module" src="/web/app.js">' in page.text
    for name, media in [("app.js", "text/javascript"), ("view.js", "text/javascript"), ("style.css", "text/css")]:
        served = client.get(f"/web/{name}")
        assert served.status_code == 200 and served.headers["content-type"].startswith(media), name
        assert served.headers["x-content-type-options"] == "nosniff"


@pytest.mark.parametrize(
    "path",
    ["/web/nothing.js", "/web/../api/web.py", "/web/%2e%2e/api/web.py", "/web/..%2fapi%2fweb.py", "/web/", "/web/%2fetc%2fpasswd", "/web/.hidden.js"],
)
def test_files_outside_the_page_are_not_served(client: httpx.Client, path: str) -> None:
    answer = client.get(path)
    assert answer.status_code == 404 and "def " not in answer.text and "root:" not in answer.text


# ---------------------------------------------------------------------------------------------- live feed
def test_the_feed_sends_each_committed_change_with_the_changed_objects(server: RunningServer, client: httpx.Client) -> None:
    with events(server) as socket:
        assert receive(socket) == {"type": "hello", "map": "anto"}
        client.post("/maps/anto/ingest", json=detections_message(1, detection()))
        change = receive(socket)
        assert change["kinds"] == ["ingest"] and change["robots"] == ["r1"] and change["detections"] == 1
        assert [(o["id"], o["category"], o["detections"]) for o in change["objects"]] == [(1, "bottle", 1)]
        assert change["removed"] == [] and change["reload"] is False
        assert client.delete("/maps/anto/objects/1").status_code == 200
        removed = receive(socket)
        assert removed["kinds"] == ["object-removed"] and removed["removed"] == [1] and removed["objects"] == []
        client.post("/maps/anto/ingest", json=localization(2, 1.5, 1.0))
        moved = receive(socket)
        assert moved["robots"] == ["r1"] and moved["objects"] == [] and moved["detections"] == 0


def test_the_feed_of_one_map_hears_nothing_of_another(server: RunningServer, client: httpx.Client) -> None:
    assert client.put("/maps/other", json=TWO_ROOMS).status_code == 201
    with events(server, "other") as socket:
        receive(socket)
        client.post("/maps/anto/ingest", json=detections_message(1, detection()))
        client.post("/maps/other/ingest", json=localization(1, 1.0, 1.0))
        change = receive(socket)  # the first frame is the other map's change, not anto's
        assert change["map"] == "other" and change["detections"] == 0 and change["robots"] == ["r1"]


def test_the_feed_refuses_an_unknown_map_and_an_invalid_id(server: RunningServer, client: httpx.Client) -> None:
    with events(server, "ghost") as socket:
        assert receive(socket) == {"type": "error", "error": "there is no map 'ghost'"}
        with pytest.raises(ConnectionClosed):
            socket.recv(timeout=10)
        assert socket.close_code == 4404
    with events(server, "bad%20id") as socket:
        assert "map id must be" in receive(socket)["error"]
        with pytest.raises(ConnectionClosed):
            socket.recv(timeout=10)
        assert socket.close_code == 1008
    assert client.get("/healthz").status_code == 200


def test_clients_past_the_limit_are_told_to_come_back_later(server: RunningServer, client: httpx.Client, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(live_module, "MAX_CLIENTS", 1)
    with events(server) as first:
        receive(first)
        with events(server) as second:
            assert "try again later" in receive(second)["error"]
            with pytest.raises(ConnectionClosed):
                second.recv(timeout=10)
            assert second.close_code == 1013
        client.post("/maps/anto/ingest", json=localization(1, 1.0, 1.0))
        assert receive(first)["robots"] == ["r1"]  # the first is still fed


def test_the_service_stops_listening_when_the_last_client_leaves(server: RunningServer, client: httpx.Client) -> None:
    listeners = server.service.ingestion.changes.listeners
    before = len(listeners)
    with events(server) as first, events(server) as second:
        receive(first), receive(second)
        assert len(listeners) == before + 1  # one listener for the app, however many clients
    deadline = time.monotonic() + 10
    while len(listeners) != before and time.monotonic() < deadline:
        time.sleep(0.02)  # the server notices the closes asynchronously
    assert len(listeners) == before


def test_raw_writes_reach_the_feed_as_a_rewritten_change(server: RunningServer, client: httpx.Client) -> None:
    client.post("/maps/anto/ingest", json=[detections_message(1, detection()), detections_message(2, detection())])
    assert [o["id"] for o in client.get("/maps/anto/objects", params={"min_detections": 1}).json()["objects"]] == [1]
    assert client.put("/maps/other", json=TWO_ROOMS).status_code == 201
    iris = MapIris.of("anto")
    notes = b"<http://example.org/a> <http://example.org/b> <http://example.org/c> ."
    with events(server) as socket, events(server, "other") as other:
        receive(socket), receive(other)
        update = f"DELETE WHERE {{ GRAPH <{iris.graph}> {{ <{iris.object(1)}> ?p ?o }} }}"
        assert client.post("/sparql", content=update, headers={"Content-Type": "application/sparql-update"}).status_code == 204
        change = receive(socket)
        assert (change["map"], change["kinds"], change["reload"], change["objects"]) == ("anto", ["rewritten"], True, [])
        assert receive(other)["kinds"] == ["rewritten"]  # an update may write any map: every map's followers hear of it
        assert client.get("/maps/anto/objects/1").status_code == 404
        # The graph store: a graph that is no map's changes no map; a map's graph does.
        for graph in ("http://example.org/notes", iris.graph):
            answer = client.post("/store", params={"graph": graph}, content=notes, headers={"Content-Type": "application/n-triples"})
            assert answer.status_code in (201, 204)
        assert receive(socket)["kinds"] == ["rewritten"]
        exported = client.get("/maps/anto/export").content
        assert client.post("/maps/other/import", params={"replace": "true"}, content=exported).status_code == 200
        imported = receive(other)
        assert imported["kinds"] == ["rewritten"] and imported["reload"] is True


def test_changes_for_a_slow_client_are_merged_and_bounded() -> None:
    pending = Pending()
    pending.add(ChangeEvent("anto", "ingest", frozenset({1, 2}), frozenset({"r1"}), 3))
    pending.add(ChangeEvent("anto", "object-removed", frozenset({2})))
    pending.add(ChangeEvent("anto", "ingest", frozenset({5}), frozenset({"r2"}), 1))
    assert (pending.kinds, pending.objects, pending.robots, pending.detections) == (["ingest", "object-removed"], {1, 2, 5}, {"r1", "r2"}, 4)
    flood = Pending()
    for number in range(MAX_PENDING_OBJECTS + 10):
        flood.add(ChangeEvent("anto", "ingest", frozenset({number}), detections=1))
    assert flood.reload and flood.objects == set() and flood.detections == MAX_PENDING_OBJECTS + 10
    rewritten = Pending()
    rewritten.add(ChangeEvent("anto", "ingest", frozenset({1}), detections=1))
    rewritten.add(ChangeEvent("anto", "rewritten"))
    rewritten.add(ChangeEvent("anto", "ingest", frozenset({2}), detections=1))
    assert (rewritten.kinds, rewritten.reload, rewritten.objects) == (["ingest", "rewritten"], True, set())


# ---------------------------------------------------------------------------------------------- object details
def test_an_object_comes_with_its_detections_newest_first(client: httpx.Client) -> None:
    scored = detection(scores={"bottle": 0.9, "cup": 0.1})
    client.post("/maps/anto/ingest", json=[detections_message(1, detection(), stamp=1000.0), detections_message(2, scored, stamp=1010.0)])
    details = client.get("/maps/anto/objects/1").json()
    assert details["object"]["category"] == "bottle" and details["object"]["detections"] == 2
    assert details["detections_total"] == 2
    newest, oldest = details["detections"]
    assert (newest["robot"], newest["seq"], newest["index"], newest["label"], newest["time"]) == ("r1", 2, 0, "bottle", 1010.0)
    assert newest["scores"] == {"bottle": 0.9, "cup": 0.1} and oldest["scores"] is None
    assert newest["position"]["x"] == pytest.approx(2.0) and newest["score"] == pytest.approx(0.9)
    one = client.get("/maps/anto/objects/1", params={"limit": 1}).json()
    assert one["detections_total"] == 2 and [d["seq"] for d in one["detections"]] == [2]


def test_one_detection_below_gamma_is_still_shown_in_details(client: httpx.Client) -> None:
    client.post("/maps/anto/ingest", json=detections_message(1, detection()))
    assert client.get("/maps/anto/objects").json()["count"] == 0
    assert client.get("/maps/anto/objects/1").json()["detections_total"] == 1


@pytest.mark.parametrize(
    ("path", "status"),
    [("/maps/anto/objects/9", 404), ("/maps/anto/objects/0", 422), ("/maps/anto/objects/x", 422), ("/maps/ghost/objects/1", 404),
     ("/maps/anto/objects/1?limit=-1", 422), ("/maps/anto/objects/1?limit=abc", 422)],
)
def test_object_details_refuse_what_does_not_exist(client: httpx.Client, path: str, status: int) -> None:
    client.post("/maps/anto/ingest", json=detections_message(1, detection()))
    answer = client.get(path)
    assert answer.status_code == status and answer.json()["error"]


def test_a_removed_object_has_no_details(client: httpx.Client) -> None:
    client.post("/maps/anto/ingest", json=detections_message(1, detection()))
    client.delete("/maps/anto/objects/1")
    assert client.get("/maps/anto/objects/1").status_code == 404


# ---------------------------------------------------------------------------------------------- settings
DEFAULTS = {
    "min_score": 0.8, "max_distance": 2.0, "merge_distance": 0.1, "gamma": 2, "mode": "default", "existence_threshold": 0.8,
    "fusion_min_score": 0.4, "fusion_max_distance": 4.0, "negative_evidence": True, "camera": None,
}
CAMERA = {"yaw": 0.0, "z": 1.2, "hfov": 1.0, "vfov": 0.75, "min_range": 0.3, "max_range": 4.5}


def test_settings_are_read_and_replaced(server: RunningServer, client: httpx.Client) -> None:
    assert client.get("/maps/anto/settings").json() == DEFAULTS
    new = {
        "min_score": 0.6, "max_distance": 3.0, "merge_distance": 0.25, "gamma": 1, "mode": "paper", "existence_threshold": 0.9,
        "fusion_min_score": 0.3, "fusion_max_distance": 5.0, "negative_evidence": False, "camera": CAMERA,
    }
    answer = client.put("/maps/anto/settings", json=new)
    assert answer.status_code == 200 and answer.json() == new
    assert client.get("/maps/anto/settings").json() == new
    assert client.get("/maps/anto").json()["settings"] == new
    settings_node = NamedNode(MapIris.of("anto").settings)
    gammas = server.service.kb.select(
        "SELECT ?graph ?s ?p ?g WHERE { GRAPH ?graph { ?s ?p ?g } }",
        {"graph": NamedNode(MapIris.of("anto").graph), "s": settings_node, "p": NamedNode(v.GAMMA)},
    )
    assert [row["g"] for row in gammas] == [1]  # replaced, not added to
    # PUT replaces every setting: the omitted ones, the camera included, take their defaults.
    assert client.put("/maps/anto/settings", json={"gamma": 3}).json() == {**DEFAULTS, "gamma": 3}


def test_new_settings_apply_to_the_next_detections_in_paper_mode(client: httpx.Client) -> None:
    assert client.put("/maps/anto/settings", json={"mode": "paper"}).json()["mode"] == "paper"
    weak = detections_message(1, detection(score=0.7))
    assert client.post("/maps/anto/ingest", json=weak).json()["fused"] == 0  # below the paper's 0.8
    client.put("/maps/anto/settings", json={"mode": "paper", "min_score": 0.6, "gamma": 1})
    fused = client.post("/maps/anto/ingest", json=detections_message(2, detection(score=0.7))).json()
    assert fused["fused"] == 1
    (shown,) = client.get("/maps/anto/objects").json()["objects"]  # γ = 1 shows it at once
    assert shown["shown"] is True and shown["existence"] is None and shown["categories"] is None


def test_new_settings_apply_to_the_next_detections_in_default_mode(client: httpx.Client) -> None:
    assert client.put("/maps/anto/settings", json={"mode": "default"}).json()["mode"] == "default"
    assert client.post("/maps/anto/ingest", json=detections_message(1, detection(score=0.3))).json()["fused"] == 0  # below 0.4
    assert client.post("/maps/anto/ingest", json=detections_message(2, detection(score=0.95))).json()["fused"] == 1
    assert client.get("/maps/anto/objects").json()["count"] == 0  # one detection never reaches the existence threshold
    client.put("/maps/anto/settings", json={"mode": "default", "gamma": 1})
    assert client.get("/maps/anto/objects").json()["count"] == 0  # γ is the paper's rule, not this mode's
    client.put("/maps/anto/settings", json={"mode": "default", "existence_threshold": 0.7})
    (shown,) = client.get("/maps/anto/objects").json()["objects"]  # a lower threshold shows it at once
    assert shown["shown"] is True and shown["existence"] >= 0.7 and max(shown["categories"], key=shown["categories"].get) == "bottle"
    client.put("/maps/anto/settings", json={"mode": "default", "existence_threshold": 0.7, "fusion_min_score": 0.2})
    cup = detection("cup", x=0.5, y=1.0, score=0.3)
    assert client.post("/maps/anto/ingest", json=detections_message(3, cup)).json()["fused"] == 1


@pytest.mark.parametrize(
    "body",
    [
        b'{"min_score": 1.5}',
        b'{"min_score": -0.1}',
        b'{"min_score": "high"}',
        b'{"min_score": NaN}',
        b'{"max_distance": Infinity}',
        b'{"max_distance": 0}',
        b'{"gamma": 0}',
        b'{"gamma": 1.5}',
        b'{"gamma": true}',
        b'{"gamma": "3"}',
        b'{"min_score": null}',
        b'{"gamma": 2, "colour": "red"}',
        b'{"mode": "fancy"}',
        b'{"mode": 1}',
        b'{"existence_threshold": 1.0}',
        b'{"existence_threshold": 0}',
        b'{"fusion_max_distance": -1}',
        b'{"negative_evidence": "yes"}',
        b'{"negative_evidence": 1}',
        b'{"camera": {"hfov": 0}}',
        b'{"camera": {"yaw": 0, "z": 1, "hfov": "wide", "vfov": 1, "min_range": 0.3, "max_range": 4}}',
        b'{"gamma": 2',
        b"[1, 2]",
        b'"gamma"',
    ],
)
def test_bad_settings_are_refused_and_change_nothing(server: RunningServer, client: httpx.Client, body: bytes) -> None:
    before = map_statements(server.service.kb, "anto")
    answer = client.put("/maps/anto/settings", content=body, headers={"Content-Type": "application/json"})
    assert 400 <= answer.status_code < 500 and answer.json()["error"]
    assert map_statements(server.service.kb, "anto") == before
    assert client.get("/maps/anto/settings").json() == DEFAULTS


def test_settings_of_an_unknown_map_are_not_found(client: httpx.Client) -> None:
    assert client.get("/maps/ghost/settings").status_code == 404
    assert client.put("/maps/ghost/settings", json={"gamma": 3}).status_code == 404
    assert client.get("/maps").json() == {"maps": ["anto"]}


def test_settings_need_the_token_when_one_is_set(service: object) -> None:
    uv, thread, url = start_server(service, Settings(token="s3cret"))  # type: ignore[arg-type]
    try:
        with httpx.Client(base_url=url, timeout=30) as c:
            auth = {"Authorization": "Bearer s3cret"}
            assert c.put("/maps/anto", json=TWO_ROOMS, headers=auth).status_code == 201
            refused = c.put("/maps/anto/settings", json={"gamma": 5})
            assert refused.status_code == 401 and refused.headers["www-authenticate"] == "Bearer"
            wrong = c.put("/maps/anto/settings", json={"gamma": 5}, headers={"Authorization": "Bearer nope"})
            assert wrong.status_code == 401
            assert c.get("/maps/anto/settings").json()["gamma"] == 2
            assert c.put("/maps/anto/settings", json={"gamma": 5}, headers=auth).json()["gamma"] == 5
    finally:
        uv.should_exit = True
        thread.join(10)


# ---------------------------------------------------------------------------------------------- grid picture
def png_pixels(data: bytes) -> tuple[int, int, list[bytes]]:
    """Width, height and grey-alpha rows of an unfiltered colour-type-4 PNG."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    position, chunks = 8, {}
    while position < len(data):
        (length,) = struct.unpack(">I", data[position : position + 4])
        kind = data[position + 4 : position + 8]
        chunks.setdefault(kind, b"")
        chunks[kind] += data[position + 8 : position + 8 + length]
        assert struct.unpack(">I", data[position + 8 + length : position + 12 + length])[0] == zlib.crc32(kind + data[position + 8 : position + 8 + length])
        position += 12 + length
    width, height, depth, colour = struct.unpack(">IIBB", chunks[b"IHDR"][:10])
    assert (depth, colour) == (8, 4)
    raw = zlib.decompress(chunks[b"IDAT"])
    stride = 1 + 2 * width
    return width, height, [raw[r * stride + 1 : (r + 1) * stride] for r in range(height)]


def test_the_grid_is_drawn_as_a_png_with_its_cells_classified(client: httpx.Client) -> None:
    assert client.get("/maps/anto/grid.png").status_code == 404  # no grid yet
    assert client.put("/maps/anto/grid", json=tiny_grid()).status_code == 200
    picture = client.get("/maps/anto/grid.png")
    assert picture.status_code == 200 and picture.headers["content-type"] == "image/png"
    width, height, rows = png_pixels(picture.content)
    assert (width, height) == (3, 2)
    alphas = [[row[2 * i + 1] for i in range(width)] for row in rows]
    assert alphas[0][0] > 200 and alphas[0][1] == 0 and 0 < alphas[0][2] < 200  # occupied, free, unknown
    assert alphas[1] == [0, 0, 0]
    again = client.get("/maps/anto/grid.png", headers={"If-None-Match": picture.headers["etag"]})
    assert again.status_code == 304 and not again.content
    assert client.get("/maps/ghost/grid.png").status_code == 404
    assert client.get("/maps/bad%20id/grid.png").status_code == 422
