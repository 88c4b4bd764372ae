"""Fusion modes over HTTP: the settings, `POST /maps/{map}/refuse`, objects `as_of`, shown flags and evidence."""

from __future__ import annotations

import httpx
import pytest

from tests.conftest import RunningServer
from tests.helpers import TWO_ROOMS, detection, ndjson

CAMERA = {"yaw": 0.0, "z": 1.0, "hfov": 1.01, "vfov": 0.79, "min_range": 0.45, "max_range": 4.5}


def look(seq: int, *dets: dict, stamp: float, robot: str = "r1") -> dict:  # type: ignore[type-arg]
    return {"type": "detections", "robot": robot, "seq": seq, "stamp": stamp, "robot_pose": {"x": 0.5, "y": 1.5, "yaw": 0.0},
            "camera": CAMERA, "detections": list(dets)}


@pytest.fixture
def client(server: RunningServer) -> httpx.Client:
    with server.client() as c:
        assert c.put("/maps/anto", json=TWO_ROOMS).status_code == 201
        yield c  # type: ignore[misc]


def test_a_new_map_fuses_in_the_default_mode_and_its_settings_say_so(client: httpx.Client) -> None:
    settings = client.get("/maps/anto/settings").json()
    assert settings["mode"] == "default" and settings["existence_threshold"] == 0.8 and settings["camera"] is None
    assert {k: settings[k] for k in ("min_score", "max_distance", "merge_distance", "gamma")} == {
        "min_score": 0.8, "max_distance": 2.0, "merge_distance": 0.1, "gamma": 2}
    put = client.put("/maps/anto/settings", json={"mode": "paper", "gamma": 3, "camera": CAMERA})
    assert put.status_code == 200 and put.json()["mode"] == "paper" and put.json()["camera"] == CAMERA
    assert client.get("/maps/anto").json()["settings"] == put.json()


@pytest.mark.parametrize(
    "body",
    [{"mode": "best"}, {"existence_threshold": 1.0}, {"existence_threshold": "0.9"}, {"negative_evidence": "yes"},
     {"camera": {"hfov": 0.0}}, {"camera": {"max_range": -1}}, {"fusion_min_score": 2}, {"fusion": 1}],
)
def test_bad_fusion_settings_are_refused_and_change_nothing(client: httpx.Client, body: dict) -> None:  # type: ignore[type-arg]
    before = client.get("/maps/anto/settings").json()
    answer = client.put("/maps/anto/settings", json=body)
    assert answer.status_code == 422, answer.text
    assert client.get("/maps/anto/settings").json() == before


def test_objects_carry_their_evidence_and_only_shown_ones_are_listed_by_default(client: httpx.Client) -> None:
    chair = detection("chair", 1.5, 0.0, 0.45, size=(0.5, 0.5, 0.9))
    once = detection("bottle", 1.0, 0.8, 0.7, score=0.99)
    body = ndjson(look(1, chair, once, stamp=10.0), look(2, chair, stamp=10.5), look(3, chair, stamp=11.0))
    assert client.post("/maps/anto/ingest", content=body, headers={"Content-Type": "application/x-ndjson"}).status_code == 200
    (shown,) = client.get("/maps/anto/objects").json()["objects"]
    assert shown["category"] == "chair" and shown["shown"] and shown["existence"] > 0.8 and shown["categories"]["chair"] > 0.9
    every = client.get("/maps/anto/objects", params={"min_detections": 1}).json()["objects"]
    assert sorted((o["category"], o["shown"]) for o in every) == [("bottle", False), ("chair", True)]


def test_refuse_rebuilds_the_map_and_as_of_answers_from_the_stored_frames(client: httpx.Client) -> None:
    chair = detection("chair", 2.5, 0.0, 0.45, size=(0.5, 0.5, 0.9))  # 2.5 m ahead: wholly in the camera's view
    body = ndjson(*(look(i, chair, stamp=10.0 + i) for i in range(1, 4)), *(look(i, stamp=10.0 + i) for i in range(4, 8)))
    client.post("/maps/anto/ingest", content=body, headers={"Content-Type": "application/x-ndjson"}).raise_for_status()
    assert client.get("/maps/anto/objects").json()["count"] == 0  # looked at four times more and not seen: gone
    then = client.get("/maps/anto/objects", params={"as_of": 13.5}).json()
    assert then["count"] == 1 and then["objects"][0]["category"] == "chair"
    assert client.get("/maps/anto/objects", params={"as_of": 13.5, "category": "bottle"}).json()["count"] == 0
    report = client.post("/maps/anto/refuse", json={"mode": "paper"})
    assert report.status_code == 200, report.text
    # The paper's rules drop detections beyond 2 m: re-fused by them, the chair's three detections are filtered.
    assert report.json() == {"map": "anto", "mode": "paper", "frames": 7, "detections": 3, "fused": 0,
                             "filtered": {"too-far": 3}, "objects": 0, "shown": 0, "relinked": 3}
    assert client.get("/maps/anto/settings").json()["mode"] == "paper"
    assert client.get("/maps/anto/objects", params={"min_detections": 1}).json()["count"] == 0
    assert client.post("/maps/anto/refuse").json()["mode"] == "paper"  # no body: the map's mode
    back = client.post("/maps/anto/refuse", json={"mode": "default"}).json()
    assert (back["objects"], back["shown"], back["fused"], back["relinked"]) == (1, 0, 3, 3)


@pytest.mark.parametrize("params", [{"as_of": "nan"}, {"as_of": "-1"}, {"as_of": "inf"}, {"as_of": "soon"}])
def test_bad_as_of_values_are_refused(client: httpx.Client, params: dict) -> None:  # type: ignore[type-arg]
    assert client.get("/maps/anto/objects", params=params).status_code == 422


@pytest.mark.parametrize("body", [{"mode": "magic"}, {"mode": "paper", "extra": 1}, [1, 2], "paper"])
def test_bad_refuse_bodies_are_refused_and_change_nothing(client: httpx.Client, body: object) -> None:
    before = client.get("/maps/anto/settings").json()
    assert client.post("/maps/anto/refuse", json=body).status_code == 422
    assert client.get("/maps/anto/settings").json() == before


def test_refusing_an_unknown_map_is_404(client: httpx.Client) -> None:
    assert client.post("/maps/nowhere/refuse").status_code == 404
    assert client.get("/maps/nowhere/objects", params={"as_of": 5}).status_code == 404
