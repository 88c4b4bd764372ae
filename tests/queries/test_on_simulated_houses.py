"""The task queries on a simulated house (`vimantic.simulator.generate`), whose ground truth gives the answers."""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from ingest import parse_body
from queries import find_object
from queries.choose_robot import choose_robot
from queries.navigation import RoomGraph, read_layout
from queries.explain import Trace
from queries.report import build_report
from kb.iris import MapIris
from kb.records import Box
from queries.boxes import box_distance
from tests.helpers import layout
from tests.queries.houses import House
from vimantic.api.report import GroundTruthIn, ground_truth_references
from vimantic.service import Service
from vimantic.simulator import generate

SEED = 5  # a small house whose bathroom has a sink, with three bottles in different rooms


def _box(o: dict[str, Any]) -> Box:
    p, s = o["position"], o["size"]
    return Box(p["x"], p["y"], p["z"], o["yaw"], s["x"], s["y"], s["z"])


@pytest.fixture(scope="module")
def simulation():  # type: ignore[no-untyped-def]
    return generate(SEED, robots=1, duration=60.0)


@pytest.fixture
def perfect(simulation, tmp_path: Path) -> Iterator[tuple[Service, dict[str, Any]]]:  # type: ignore[no-untyped-def]
    """The simulated house mapped perfectly: its layout with the true room categories, each true object placed exactly."""
    truth = dict(simulation.ground_truth)
    # Same-class objects whose boxes touch would be fused into one by the object manager: keep the first of each.
    kept: list[dict[str, Any]] = []
    for o in truth["objects"]:
        if not any(k["category"] == o["category"] and box_distance(_box(k), _box(o)) <= 0.1 for k in kept):
            kept.append(o)
    truth["objects"] = kept
    categories = {r["id"]: r["category"] for r in truth["rooms"]}
    plan = {**simulation.layout, "rooms": [{**r, "category": categories.get(r["id"])} for r in simulation.layout["rooms"]]}
    with Service.open(tmp_path / "store") as service:
        house = House(service, "sim", plan)
        for o in truth["objects"]:
            p, s = o["position"], o["size"]
            house.place(o["category"], p["x"], p["y"], p["z"], size=(s["x"], s["y"], s["z"]), yaw=o["yaw"], score=0.95)
        yield service, truth


def test_a_perfect_map_of_a_simulated_house_scores_one(perfect) -> None:  # type: ignore[no-untyped-def]
    service, truth = perfect
    references, rooms = ground_truth_references(GroundTruthIn.model_validate(truth), service.objects, service.ingestion.room_categories)
    report = build_report(service.kb, service.objects, service.ingestion.room_categories, "sim", references, reference_rooms=rooms)
    n = len(truth["objects"])
    assert report.map_objects == report.reference_objects == n
    for score in (report.distance, report.iou):
        assert (score.right, score.wrong, score.undetected, score.precision, score.recall, score.f1) == (n, 0, 0, 1.0, 1.0, 1.0)
    assert report.room_accuracy == 1.0
    assert all(e.nearest_distance == 0.0 for e in report.objects)


def test_bottles_of_a_simulated_house_come_in_path_order(perfect) -> None:  # type: ignore[no-untyped-def]
    service, truth = perfect
    graph = RoomGraph(read_layout(service.kb, MapIris.of("sim"), Trace()))
    for room in graph.rooms:
        start = graph.representative_point(room)
        result = find_object(service.kb, service.objects, "sim", "bottle", start=start, limit=10)
        assert len(result.candidates) == sum(o["category"] == "bottle" for o in truth["objects"])
        # Each length, measured again on its own, is the candidate's shortest path, and costs come in order.
        for c in result.candidates:
            alone = graph.route(start, (c.object.box.x, c.object.box.y))
            assert alone is not None and c.path_length == pytest.approx(alone.length)
            assert c.path_length >= c.distance - 1e-9  # type: ignore[operator]
        costs = [c.expected_cost for c in result.candidates]
        assert costs == sorted(costs)  # type: ignore[type-var]


def test_the_sink_of_the_simulated_bathroom_and_the_robot_to_check_it(perfect) -> None:  # type: ignore[no-untyped-def]
    service, truth = perfect
    house = House.existing(service, "sim")
    rooms = {r["id"]: r["category"] for r in truth["rooms"]}
    bedroom = next(r for r, c in rooms.items() if c == "bedroom")
    far = next(r for r, c in rooms.items() if c == "living room")
    graph = RoomGraph(read_layout(service.kb, MapIris.of("sim"), Trace()))
    house.robot("near", *graph.representative_point(bedroom))
    house.robot("far", *graph.representative_point(far))
    result = choose_robot(service.kb, service.objects, service.ingestion.room_categories, "sim", "bathroom", category="sink", near_room_category="bedroom")
    sink = next(o for o in truth["objects"] if o["category"] == "sink" and rooms[o["room"]] == "bathroom")
    assert result.room == sink["room"] and result.target is not None and result.target.object is not None
    assert math.dist(result.target.position, (sink["position"]["x"], sink["position"]["y"])) < 1e-6
    lengths = {r.name: r.path_length for r in result.robots if r.path_length is not None}
    assert result.chosen == min(lengths, key=lambda n: lengths[n])


def test_the_noisy_stream_of_a_simulated_house_is_reported_consistently(simulation, service: Service) -> None:  # type: ignore[no-untyped-def]
    service.ingestion.put_map("sim", layout(simulation.layout)).result()
    parsed, rejected = parse_body("\n".join(json.dumps(m) for m in simulation.messages).encode())
    service.ingestion.ingest("sim", parsed, rejected=rejected, partial=True).result()
    references, _ = ground_truth_references(GroundTruthIn.model_validate(simulation.ground_truth), service.objects, service.ingestion.room_categories)
    report = build_report(service.kb, service.objects, service.ingestion.room_categories, "sim", references)
    d = report.distance
    assert report.detections == sum(len(m.get("detections", [])) for m in simulation.messages)
    assert d.right + d.wrong == report.map_objects and d.detected + d.undetected == len(references) and d.right == d.detected
    assert d.precision is not None and d.precision > 0.5 and d.recall is not None and d.recall > 0.3
    assert report.iou.right <= report.map_objects
