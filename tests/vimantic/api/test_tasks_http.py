"""The task endpoints through a real uvicorn over an on-disk store: answers, explain, grids, dispatch, bad input."""

from __future__ import annotations

import asyncio
import base64
import json
from typing import Any

import httpx
import pytest
from websockets.asyncio.client import connect

from tests.conftest import RunningServer, upstream_file
from tests.helpers import localization, map_statements
from tests.queries.houses import BATHS_AND_BEDS, BEHIND_A_WALL, House


@pytest.fixture
def client(server: RunningServer) -> httpx.Client:
    house = House(server.service, "flat", BATHS_AND_BEDS)
    house.place("sink", 8.5, 1.5, 0.8, size=(0.5, 0.4, 0.2))
    house.place("bottle", 7.0, 10.5)  # in bath_far
    house.place("cup", 7.2, 10.5, n=2, score=0.5)  # filtered low-score cups on top of nothing much
    house.robot("r1", 5.0, 11.0)
    house.robot("r2", 2.0, 1.0)
    with server.client() as c:
        yield c  # type: ignore[misc]


def test_find_object_over_http_with_its_sparql(client: httpx.Client) -> None:
    answer = client.post("/maps/flat/tasks/find-object", json={"category": "bottle", "robot": "r2", "explain": True})
    assert answer.status_code == 200
    body = answer.json()
    (bottle,) = body["candidates"]
    assert bottle["room"] == "bath_far" and body["via"] == "rooms"
    assert bottle["path_length"] > bottle["distance"] and bottle["expected_cost"] > bottle["path_length"]
    names = {run["name"] for run in body["explain"]}
    assert {"queries/closest_objects", "queries/robots", "kb/map_rooms", "kb/map_doors"} <= names
    plain = client.post("/maps/flat/tasks/find-object", json={"category": "bottle", "robot": "r2"}).json()
    assert plain["explain"] is None
    none = client.post("/maps/flat/tasks/find-object", json={"category": "toothbrush", "robot": "r2"}).json()
    # No toothbrush: priors.ttl puts toothbrushes in bathrooms and by sinks; nearest first from r2 in bed_a.
    assert none["candidates"] == []
    places = {(p["kind"], p["category"], p["room"]) for p in none["places"]}
    assert {("surface", "sink", "bath_near"), ("room", "bathroom", "bath_near"), ("room", "bathroom", "bath_far")} <= places
    lengths = [p["path_length"] for p in none["places"]]
    assert lengths == sorted(lengths) and none["places"][0]["room"] == "bath_near"


def test_a_grid_is_attached_shown_used_and_detached(server: RunningServer, client: httpx.Client) -> None:
    yaml_text = upstream_file("ViMantic_House20.yaml").read_text()
    pgm = base64.b64encode(upstream_file("ViMantic_House20.pgm").read_bytes()).decode()
    assert client.put("/maps/h20", json={"rooms": [], "doors": []}).status_code == 201
    put = client.put("/maps/h20/grid", json={"yaml": yaml_text, "pgm_base64": pgm, "robot_radius": 0.25})
    assert put.status_code == 200 and put.json()["free_cells"] == 8506
    assert client.get("/maps/h20/grid").json()["sha256"] == put.json()["sha256"]
    route = {"from": {"x": -4.475, "y": 0.075}, "to": {"x": -0.725, "y": 0.875}}
    near = client.post("/maps/h20/tasks/path", json=route).json()
    assert near["via"] == "grid" and near["reachable"] and near["length"] > 3.8
    wide = client.post("/maps/h20/tasks/path", json={**route, "robot_radius": 0.3}).json()
    assert wide == {**wide, "reachable": False, "length": None}
    assert client.delete("/maps/h20/grid").json() == {"deleted": "grid", "map": "h20"}
    assert client.get("/maps/h20/grid").status_code == 404
    straight = client.post("/maps/h20/tasks/path", json=route).json()
    assert straight["via"] == "straight-line"
    before = map_statements(server.service.kb, "h20")
    for bad, status, message in [
        ({"yaml": yaml_text, "pgm_base64": "not base64!"}, 422, "base64"),
        ({"yaml": "image: [", "pgm_base64": pgm}, 422, "does not parse"),
        ({"yaml": yaml_text, "pgm_base64": base64.b64encode(b"GIF89a").decode()}, 422, "PGM"),
        ({"yaml": yaml_text, "pgm_base64": pgm, "robot_radius": -1}, 422, "robot_radius"),
    ]:
        answer = client.put("/maps/h20/grid", json=bad)
        assert answer.status_code == status and message in answer.json()["error"], answer.json()
    assert client.put("/maps/nomap/grid", json={"yaml": yaml_text, "pgm_base64": pgm}).status_code == 404
    assert map_statements(server.service.kb, "h20") == before


def test_choose_robot_over_http(client: httpx.Client) -> None:
    body = {"category": "sink", "room_category": "bathroom", "near_room_category": "bedroom", "dispatch": False}
    answer = client.post("/maps/flat/tasks/choose-robot", json=body)
    assert answer.status_code == 200
    result = answer.json()
    assert result["room"] == "bath_near" and result["target"]["object"]["category"] == "sink"
    assert result["chosen"] == "r2" and result["dispatch"] is None
    assert {r["name"] for r in result["robots"]} == {"mapper", "r1", "r2"}


def test_dispatch_to_a_robot_that_is_not_connected_is_a_clear_409(client: httpx.Client) -> None:
    body = {"category": "sink", "room_category": "bathroom", "near_room_category": "bedroom", "dispatch": True}
    answer = client.post("/maps/flat/tasks/choose-robot", json=body)
    assert answer.status_code == 409
    result = answer.json()
    assert "never connected" in result["error"] and result["dispatch"] == {"robot": "r2", "sent": False, "error": result["error"]}
    assert result["chosen"] == "r2" and result["target"]["goal"]  # the analysis is still in the answer
    assert client.get("/healthz").status_code == 200


def test_dispatch_sends_the_goal_to_a_connected_websocket_robot(server: RunningServer, client: httpx.Client) -> None:
    url = f"{server.url.replace('http://', 'ws://')}/maps/flat/robots/r2"
    received: dict[str, Any] = {}

    async def run() -> None:
        async with connect(url) as ws:
            assert json.loads(await ws.recv())["type"] == "hello"
            await ws.send(json.dumps(localization(50, 2.0, 1.0, robot="r2")))
            assert json.loads(await ws.recv()) == {"ack": 50}
            body = {"category": "sink", "room_category": "bathroom", "near_room_category": "bedroom", "dispatch": True}
            answer = await asyncio.to_thread(client.post, "/maps/flat/tasks/choose-robot", json=body)
            received["answer"] = answer.json()
            received["status"] = answer.status_code
            received["goal"] = json.loads(await ws.recv())

    asyncio.run(run())
    assert received["status"] == 200 and received["answer"]["dispatch"] == {"robot": "r2", "sent": True, "error": None}
    goal = received["answer"]["target"]["goal"]
    assert received["goal"] == {"type": "goal", "pose": {"x": goal["x"], "y": goal["y"], "yaw": goal["yaw"]}, "frame": "map"}


def test_review_and_report_over_http(server: RunningServer, client: httpx.Client) -> None:
    review = client.get("/maps/flat/review", params={"max_score": 0.95, "explain": "true"}).json()
    assert {i["object"]["category"] for i in review["items"]} == {"sink", "bottle"}
    assert all(i["look_from"] is not None for i in review["items"]) and review["explain"]
    truth = {"objects": [{"id": "sink_0", "category": "sink", "position": {"x": 8.5, "y": 1.55, "z": 0.8}, "size": {"x": 0.5, "y": 0.4, "z": 0.2}}],
             "rooms": [{"id": "bath_near", "category": "bathroom"}]}
    report = client.post("/maps/flat/report", json=truth, params={"plot": "true"}).json()
    assert report["distance"]["right"] == 1 and report["distance"]["wrong"] == 1 and report["room_accuracy"] == 1.0
    assert report["svg"].startswith("<svg")
    House(server.service, "other", BATHS_AND_BEDS).place("sink", 8.5, 1.5, 0.8, size=(0.5, 0.4, 0.2))
    compared = client.get("/maps/flat/report", params={"against": "other"}).json()
    assert compared["reference"] == "map other" and compared["distance"]["right"] == 1 and compared["reference_objects"] == 1
    unknown = client.post("/maps/flat/report", json={"objects": [{**truth["objects"][0], "category": "unicorn"}]})
    assert unknown.status_code == 422 and "unknown category 'unicorn'" in unknown.json()["error"]
    assert client.get("/maps/flat/report", params={"against": "nomap"}).status_code == 404


INJECTIONS = [
    'bottle" } ; DROP ALL ; #',
    "bottle> } INSERT DATA { <urn:x> <urn:y> <urn:z> } #",
    "' OR 1=1 --",
    "x\\u0000y",
    "*",
]


def _requests(payload: str) -> list[tuple[str, str, dict[str, Any]]]:
    """Every string parameter of every task endpoint, carrying `payload`."""
    find = {"category": "bottle", "robot": "r2"}
    choose = {"category": "sink", "room_category": "bathroom", "near_room_category": "bedroom"}
    return [
        ("POST", "/maps/flat/tasks/find-object", {"json": {**find, "category": payload}}),
        ("POST", "/maps/flat/tasks/find-object", {"json": {**find, "robot": payload}}),
        ("POST", "/maps/flat/tasks/find-object", {"json": {**find, "room": payload}}),
        ("POST", "/maps/flat/tasks/choose-robot", {"json": {**choose, "category": payload}}),
        ("POST", "/maps/flat/tasks/choose-robot", {"json": {**choose, "room_category": payload}}),
        ("POST", "/maps/flat/tasks/choose-robot", {"json": {**choose, "near_room_category": payload}}),
        ("POST", "/maps/flat/tasks/choose-robot", {"json": {**choose, "robots": [payload]}}),
        ("POST", "/maps/flat/tasks/path", {"json": {"robot": payload, "to": {"x": 1, "y": 1}}}),
        ("GET", "/maps/flat/review", {"params": {"category": payload}}),
        ("GET", "/maps/flat/review", {"params": {"room": payload}}),
        ("GET", "/maps/flat/report", {"params": {"against": payload}}),
        ("POST", "/maps/flat/report", {"json": {"objects": [{"id": payload, "category": payload, "position": {"x": 0, "y": 0}, "size": {"x": 1, "y": 1, "z": 1}}]}}),
    ]


@pytest.mark.parametrize("payload", INJECTIONS)
def test_injection_in_every_string_parameter_is_refused_or_harmless(server: RunningServer, client: httpx.Client, payload: str) -> None:
    server.settle()  # the map's inferred graph is written by then, not while the payloads are sent
    before = map_statements(server.service.kb, "flat")
    graphs = server.service.kb.graph_names()
    for method, path, options in _requests(payload):
        answer = client.request(method, path, **options)
        assert answer.status_code in (404, 422), (path, options, answer.status_code, answer.text)
        assert answer.json()["error"], (path, options)
    assert map_statements(server.service.kb, "flat") == before
    assert server.service.kb.graph_names() == graphs
    assert client.get("/healthz").status_code == 200


def test_every_task_endpoint_has_typed_models_and_examples(client: httpx.Client) -> None:
    spec = client.get("/openapi.json").json()
    schemas = spec["components"]["schemas"]
    endpoints = {
        ("post", "/maps/{map_id}/tasks/find-object"): ("FindObjectIn", "FindObjectOut"),
        ("post", "/maps/{map_id}/tasks/choose-robot"): ("ChooseRobotIn", "ChooseRobotOut"),
        ("post", "/maps/{map_id}/tasks/path"): ("PathIn", "PathOut"),
        ("put", "/maps/{map_id}/grid"): ("GridIn", "GridOut"),
        ("get", "/maps/{map_id}/grid"): (None, "GridOut"),
        ("get", "/maps/{map_id}/review"): (None, "ReviewOut"),
        ("post", "/maps/{map_id}/report"): ("GroundTruthIn", "ReportOut"),
        ("get", "/maps/{map_id}/report"): (None, "ReportOut"),
        ("get", "/plugins"): (None, "PluginsOut"),
    }
    for (method, path), (request, response) in endpoints.items():
        operation = spec["paths"][path][method]
        ok = operation["responses"]["200"]["content"]["application/json"]["schema"]
        assert ok["$ref"].endswith("/" + response), (path, ok)
        assert schemas[response].get("examples"), response
        if request is not None:
            body = operation["requestBody"]["content"]["application/json"]
            assert body["schema"]["$ref"].endswith("/" + request)
            assert schemas[request].get("examples") or body.get("example"), request
    assert "409" in spec["paths"]["/maps/{map_id}/tasks/choose-robot"]["post"]["responses"]
