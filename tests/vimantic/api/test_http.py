"""The HTTP API through a real uvicorn on a free loopback port, over an on-disk store."""

from __future__ import annotations

import json as json_module

import httpx
import pytest

from tests.conftest import RunningServer
from tests.helpers import TWO_ROOMS, detection, detections_message, localization, map_statements, ndjson


@pytest.fixture
def client(server: RunningServer) -> httpx.Client:
    with server.client() as c:
        assert c.put("/maps/anto", json=TWO_ROOMS).status_code == 201
        yield c  # type: ignore[misc]


def test_healthz_reports_an_on_disk_store(server: RunningServer) -> None:
    with server.client() as c:
        body = c.get("/healthz").json()
    assert body["status"] == "ok" and body["store"] == "disk" and body["maps"] == 0
    assert body["reasoning_pending"] == 0 and body["compaction"] == "idle"


def test_maps_are_created_listed_described_replaced_and_deleted(client: httpx.Client) -> None:
    assert client.get("/maps").json() == {"maps": ["anto"]}
    described = client.get("/maps/anto").json()
    assert [r["id"] for r in described["rooms"]] == ["corridor1", "kitchen1"]
    paper_settings = {k: described["settings"][k] for k in ("min_score", "max_distance", "merge_distance", "gamma")}
    assert paper_settings == {"min_score": 0.8, "max_distance": 2.0, "merge_distance": 0.1, "gamma": 2}
    assert described["settings"]["mode"] == "default"
    replaced = client.put("/maps/anto", json={**TWO_ROOMS, "settings": {"gamma": 3}})
    assert replaced.status_code == 200 and replaced.json()["created"] is False
    assert client.get("/maps/anto").json()["settings"]["gamma"] == 3
    assert client.delete("/maps/anto").json() == {"deleted": "anto"}
    assert client.get("/maps/anto").status_code == 404
    assert client.get("/maps").json() == {"maps": []}


def test_ingest_answers_the_counts_once_stored_and_objects_show_at_gamma(client: httpx.Client) -> None:
    one = client.post("/maps/anto/ingest", json=detections_message(1, detection()))
    assert one.json()["accepted"] == 1 and one.json()["objects_created"] == 1
    assert client.get("/maps/anto/objects").json()["count"] == 0  # one detection: below γ = 2
    assert client.get("/maps/anto/objects", params={"min_detections": 1}).json()["count"] == 1
    two = client.post("/maps/anto/ingest", json=[detections_message(2, detection()), localization(3, 1.5, 1.0)])
    assert two.json() == {"accepted": 2, "duplicates": 0, "rejected": [], "detections": 1, "fused": 1, "filtered": {}, "objects_created": 0}
    objects = client.get("/maps/anto/objects").json()["objects"]
    assert len(objects) == 1
    (bottle,) = objects
    assert bottle["category"] == "bottle" and bottle["detections"] == 2 and bottle["room"] == "kitchen1"
    assert bottle["position"]["x"] == pytest.approx(2.0)


def test_ndjson_bodies_and_resends_after_a_reconnect(client: httpx.Client) -> None:
    body = ndjson(detections_message(1, detection()), detections_message(2, detection()))
    first = client.post("/maps/anto/ingest", content=body, headers={"Content-Type": "application/x-ndjson"}).json()
    again = client.post("/maps/anto/ingest", content=body).json()
    assert (first["accepted"], again["accepted"], again["duplicates"]) == (2, 0, 2)


def test_objects_filter_by_category_room_and_score(client: httpx.Client) -> None:
    client.put("/maps/anto/settings", json={"mode": "paper"})  # min_score on the mean detection score, as the paper's
    client.post("/maps/anto/ingest", json=[detections_message(s, detection(), detection("chair", x=1.0, y=-0.5, score=0.85, size=(0.5, 0.5, 0.9))) for s in (1, 2)])
    assert {o["category"] for o in client.get("/maps/anto/objects").json()["objects"]} == {"bottle", "chair"}
    assert [o["category"] for o in client.get("/maps/anto/objects", params={"category": "furniture"}).json()["objects"]] == ["chair"]
    assert client.get("/maps/anto/objects", params={"room": "corridor1"}).json()["count"] == 0
    assert client.get("/maps/anto/objects", params={"room": "kitchen1"}).json()["count"] == 2
    assert [o["category"] for o in client.get("/maps/anto/objects", params={"min_score": 0.88}).json()["objects"]] == ["bottle"]
    unknown = client.get("/maps/anto/objects", params={"category": "botle"})
    assert unknown.status_code == 422 and "did you mean: bottle" in unknown.json()["error"]


def test_find_object_from_a_robot_and_from_a_point(client: httpx.Client) -> None:
    near = [detections_message(s, detection(x=0.5)) for s in (1, 2)]  # at (1.5, 1.0)
    far = [detections_message(s, detection(x=1.9), pose=(2.0, 1.0, 0.0)) for s in (3, 4)]  # at (3.9, 1.0)
    client.post("/maps/anto/ingest", json=[*near, *far, localization(5, 4.5, 1.0)])
    answer = client.post("/maps/anto/tasks/find-object", json={"category": "bottle", "robot": "r1"}).json()
    assert [round(c["position"]["x"], 2) for c in answer["candidates"]] == [3.9, 1.5]
    assert answer["start"] == {"x": 4.5, "y": 1.0}
    assert answer["candidates"][0]["distance"] == pytest.approx(0.6)
    # By path the kitchen bottle is reached through the door at (4, 1.5): |(4.5,1)-(4,1.5)| + |(4,1.5)-(3.9,1)|.
    assert answer["via"] == "rooms" and answer["candidates"][0]["path_length"] == pytest.approx(0.5**0.5 + 0.26**0.5)
    from_point = client.post("/maps/anto/tasks/find-object", json={"category": "bottle", "from": {"x": 0, "y": 1}, "limit": 1}).json()
    assert [round(c["position"]["x"], 2) for c in from_point["candidates"]] == [1.5]
    none = client.post("/maps/anto/tasks/find-object", json={"category": "cup", "robot": "r1"}).json()
    assert none["candidates"] == []


@pytest.mark.parametrize(
    ("body", "status", "message"),
    [
        ({"category": "bottle"}, 422, "exactly one of 'robot'"),
        ({"category": "bottle", "robot": "r1", "from": {"x": 0, "y": 0}}, 422, "exactly one of"),
        ({"category": "bottle", "robot": "ghost"}, 404, "no robot 'ghost'"),
        ({"category": "bottle", "from": {"x": "a", "y": 0}}, 422, "from.x"),
        ({"category": "bottle\" } ; DROP ALL #", "robot": "r1"}, 422, "unknown category"),
        ({"category": "bottle", "robot": "r1> ?p ?o } #"}, 404, "no robot"),
        ({"category": "bottle", "from": {"x": 0, "y": 0}, "limit": 0}, 422, "limit"),
    ],
)
def test_find_object_refuses_bad_requests_clearly(client: httpx.Client, body: dict, status: int, message: str) -> None:  # type: ignore[type-arg]
    client.post("/maps/anto/ingest", json=localization(1, 1, 1))
    answer = client.post("/maps/anto/tasks/find-object", json=body)
    assert answer.status_code == status and message in answer.json()["error"]


def test_sparql_select_and_ask_over_the_union_of_graphs(client: httpx.Client) -> None:
    client.post("/maps/anto/ingest", json=[detections_message(s, detection()) for s in (1, 2)])
    query = "PREFIX vm: <https://w3id.org/vimantic/ontology#> SELECT ?o ?n WHERE { ?o a vm:Bottle ; vm:nDetections ?n }"
    got = client.get("/sparql", params={"query": query})
    assert got.headers["content-type"].startswith("application/sparql-results+json")
    assert [b["n"]["value"] for b in got.json()["results"]["bindings"]] == ["2"]
    posted = client.post("/sparql", content=query, headers={"Content-Type": "application/sparql-query"}).json()
    assert posted == got.json()
    form = client.post("/sparql", data={"query": "ASK { ?c a <http://www.w3.org/2002/07/owl#Class> }"}).json()
    assert form == {"head": {}, "boolean": True}
    only_tbox = client.get("/sparql", params={"query": query, "default-graph-uri": "https://w3id.org/vimantic/ontology"}).json()
    assert only_tbox["results"]["bindings"] == []
    bad = client.get("/sparql", params={"query": "SELEC ?x"})
    assert bad.status_code == 400 and bad.json()["error"]


def test_removing_an_object_through_the_api(server: RunningServer, client: httpx.Client) -> None:
    client.post("/maps/anto/ingest", json=[detections_message(s, detection()) for s in (1, 2)])
    assert client.delete("/maps/anto/objects/1").json() == {"removed": 1, "category": "bottle"}
    assert client.get("/maps/anto/objects").json()["count"] == 0
    assert client.delete("/maps/anto/objects/1").status_code == 404
    ask = "ASK { GRAPH ?g { <https://w3id.org/vimantic/map/anto/object/1> ?p ?o } }"
    assert client.get("/sparql", params={"query": ask}).json()["boolean"] is False


BAD_BODIES = [
    pytest.param(b'{"type": "detections", "robot": "r1", "seq": 1', 422, "Invalid JSON", id="malformed-json"),
    pytest.param(b"[1, 2", 422, "not valid JSON", id="malformed-array"),
    pytest.param(b"", 422, "empty", id="empty"),
    pytest.param(ndjson(detections_message(1, detection(x=float("nan")))), 422, "finite number", id="nan"),
    pytest.param(ndjson(detections_message(1, detection(x=float("inf")))), 422, "finite number", id="infinity"),
    pytest.param(b'{"type": "detections", "robot": "r1", "seq": 1, "stamp": 1, "detections": [{"category": "bottle", "score": 0.9, "size": {"x": 1, "y": 1, "z": 1}}]}', 422, "position: Field required", id="missing-field"),
    pytest.param(ndjson(detections_message(1, detection(size=(-0.1, 0.1, 0.1)))), 422, "greater than or equal to 0", id="negative-size"),
    pytest.param(ndjson(detections_message(1, detection(score=1.01))), 422, "less than or equal to 1", id="score-above-one"),
    pytest.param(ndjson(detections_message(1, detection(score=-0.1))), 422, "greater than or equal to 0", id="score-below-zero"),
    pytest.param(b'{"type": "detections", "robot": "r1", "seq": "one", "stamp": 1}', 422, "valid integer", id="wrong-type"),
    pytest.param(b'{"type": "teleport", "robot": "r1"}', 422, "does not match any of the expected tags", id="unknown-type"),
    pytest.param(ndjson(detections_message(1, detection()), {"type": "localization"}), 422, "message 1", id="one-bad-line"),
    pytest.param(b"x" * (10 * 1024 * 1024), 413, "larger than the limit", id="ten-megabytes"),
]


@pytest.mark.parametrize(("body", "status", "message"), BAD_BODIES)
def test_bad_ingest_input_is_refused_with_a_message_and_changes_nothing(
    server: RunningServer, client: httpx.Client, body: bytes, status: int, message: str
) -> None:
    client.post("/maps/anto/ingest", json=[detections_message(100, detection())])
    before = map_statements(server.service.kb, "anto")
    answer = client.post("/maps/anto/ingest", content=body)
    assert answer.status_code == status
    assert message in answer.json()["error"] + str(answer.json().get("rejected", ""))
    assert map_statements(server.service.kb, "anto") == before
    assert client.get("/healthz").json()["status"] == "ok"


def test_ingest_into_an_unknown_map_is_404(client: httpx.Client) -> None:
    answer = client.post("/maps/nowhere/ingest", json=localization(1, 0, 0))
    assert answer.status_code == 404 and "PUT /maps/nowhere" in answer.json()["error"]


def test_partial_ingest_writes_the_valid_messages_and_reports_the_others(client: httpx.Client) -> None:
    answer = client.post("/maps/anto/ingest", params={"partial": "true"}, content=ndjson(localization(1, 0, 0), {"type": "localization"}))
    assert answer.status_code == 200
    assert answer.json()["accepted"] == 1 and [r["index"] for r in answer.json()["rejected"]] == [1]


@pytest.mark.parametrize(
    ("method", "path", "json"),
    [
        ("PUT", "/maps/-starts-with-a-dash", TWO_ROOMS),
        ("PUT", "/maps/has%20space", TWO_ROOMS),
        ("PUT", "/maps/x", {"rooms": [{"id": "a", "polygon": [[0, 0], [1, float("nan")], [1, 1]]}]}),
        ("PUT", "/maps/x", {"rooms": [{"id": "a", "polygon": "square"}]}),
        ("PUT", "/maps/x", {"rooms": [], "settings": {"gamma": 0}}),
        ("PUT", "/maps/x", {"rooms": [], "settings": {"min_score": 2}}),
    ],
)
def test_bad_layouts_are_refused(client: httpx.Client, method: str, path: str, json: object) -> None:
    answer = client.request(method, path, content=json_module.dumps(json).encode())
    assert 400 <= answer.status_code < 500 and answer.json()["error"]
    assert client.get("/maps").json() == {"maps": ["anto"]}
