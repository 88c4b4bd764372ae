"""The object managers, alone and through ingestion into a store, under arbitrary detection streams.

Properties of the paper's manager: a fused object's box holds the centre of every detection fused into it and is
exactly as large as the union of their boxes (in the object's own yaw frame), never larger; its score is their
mean and its count their number. Through `Ingestion` (batches, resends of the same (robot, seq), removals by a
person), in both fusion modes ("paper" and "default"): every object's `vm:nDetections` equals the `vm:isPartOf`
links to it in the store and every message is stored exactly once; in "paper" mode the stored boxes also keep
the containment above (the default fusion estimates extents rather than taking unions, so it need not).
"""

from __future__ import annotations

import math
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st
from pyoxigraph import NamedNode

from ingest import parse_body
from ingest.geometry import footprint_corners
from ingest.object_manager import PaperObjectManager
from ingest.observation import Observation
from ingest.rooms import RoomLocator
from kb import maps
from kb import vocabulary as v
from kb.iris import MapIris
from kb.mapping import unpack_box
from kb.records import Box, LayoutRecord, MapSettings, ObjectRecord
from tests.durability.store_checks import exact_problems, link_count_problems, read_map
from tests.helpers import TWO_ROOMS, layout, ndjson
from vimantic.service import Service

pytestmark = pytest.mark.fuzz  # quick here, long under `make fuzz` (see tests.fuzz.profiles)

CLASSES = ["vm:Bottle", "vm:Cup", None]
NEAR = st.floats(min_value=0.0, max_value=1.5, allow_nan=False)
SIZE = st.floats(min_value=0.01, max_value=0.5, allow_nan=False)
YAW = st.floats(min_value=-math.pi, max_value=math.pi, allow_nan=False)
OBSERVATIONS = st.builds(
    lambda cls, score, x, y, z, yaw, sx, sy, sz, distance, stamp: Observation(
        "label", cls, score, Box(x, y, z, yaw, sx, sy, sz), distance, stamp, "r1"
    ),
    st.sampled_from(CLASSES),
    st.floats(min_value=0.5, max_value=1.0),
    NEAR,
    NEAR,
    st.floats(min_value=0.0, max_value=1.0),
    YAW,
    SIZE,
    SIZE,
    SIZE,
    st.none() | st.floats(min_value=0.0, max_value=3.0),
    st.floats(min_value=0.0, max_value=1e9),
)


def _extent_in_frame(frame: Box, boxes: list[Box]) -> tuple[float, float, float, float, float, float]:
    """(u_low, u_high, v_low, v_high, z_low, z_high) of the boxes' corners in `frame`'s axes about its centre."""
    c, s = math.cos(frame.yaw), math.sin(frame.yaw)
    us, vs = [], []
    for box in boxes:
        for x, y in footprint_corners(box):
            dx, dy = x - frame.x, y - frame.y
            us.append(c * dx + s * dy)
            vs.append(-s * dx + c * dy)
    return min(us), max(us), min(vs), max(vs), min(b.z - b.sz / 2 for b in boxes), max(b.z + b.sz / 2 for b in boxes)


def assert_object_holds_its_detections(obj: ObjectRecord, boxes: list[Box], tolerance: float) -> None:
    """The object's box holds every detection centre and is no larger than the union of the detection boxes."""
    box = obj.box
    c, s = math.cos(box.yaw), math.sin(box.yaw)
    for d in boxes:
        dx, dy = d.x - box.x, d.y - box.y
        assert abs(c * dx + s * dy) <= box.sx / 2 + tolerance and abs(-s * dx + c * dy) <= box.sy / 2 + tolerance, (obj, d)
        assert abs(d.z - box.z) <= box.sz / 2 + tolerance, (obj, d)
    u_low, u_high, v_low, v_high, z_low, z_high = _extent_in_frame(box, boxes)
    assert box.sx <= u_high - u_low + tolerance and box.sy <= v_high - v_low + tolerance and box.sz <= z_high - z_low + tolerance, obj


@given(st.lists(OBSERVATIONS, max_size=40))
def test_a_fused_object_is_the_union_of_its_detections(observations: list[Observation]) -> None:
    manager = PaperObjectManager(MapSettings(), [], 1, RoomLocator(LayoutRecord()))
    fused: dict[int, list[Observation]] = {}
    for obs in observations:
        outcome = manager.fuse(obs)
        if outcome.object_number is None:
            assert outcome.filtered is not None
            continue
        assert obs.class_iri is not None and obs.score >= 0.8
        fused.setdefault(outcome.object_number, []).append(obs)
    assert set(manager.objects) == set(fused)
    for number, members in fused.items():
        obj = manager.objects[number]
        assert obj.detections == len(members)
        assert {m.class_iri for m in members} == {obj.class_iri}
        assert math.isclose(obj.score, sum(m.score for m in members) / len(members), rel_tol=1e-9)
        assert obj.box.yaw == members[0].box.yaw
        boxes = [m.box for m in members]
        assert_object_holds_its_detections(obj, boxes, 1e-9)
        u_low, u_high, v_low, v_high, z_low, z_high = _extent_in_frame(obj.box, boxes)
        assert math.isclose(obj.box.sx, u_high - u_low, abs_tol=1e-9) and math.isclose(obj.box.sy, v_high - v_low, abs_tol=1e-9)
        assert math.isclose(obj.box.sz, z_high - z_low, abs_tol=1e-9)


def _detection(category: str, x: float, y: float, yaw: float, size: float, score: float) -> dict[str, Any]:
    return {"category": category, "score": score, "position": {"x": x, "y": y, "z": 0.7}, "yaw": yaw, "size": {"x": size, "y": size * 0.7, "z": size}}


DETECTIONS = st.lists(
    st.builds(_detection, st.sampled_from(["bottle", "cup", "unicorn"]), NEAR, NEAR, YAW, SIZE, st.floats(min_value=0.7, max_value=1.0)),
    max_size=4,
)


@st.composite
def sessions(draw: st.DrawFn) -> list[tuple[str, Any]]:
    """Steps of a session: ("ingest", messages) with resends of earlier messages, or ("remove", k)."""
    steps: list[tuple[str, Any]] = []
    sent: list[dict[str, Any]] = []
    seq = {"r1": 0, "r2": 0}
    for _ in range(draw(st.integers(1, 6))):
        if sent and draw(st.integers(0, 4)) == 0:
            steps.append(("remove", draw(st.integers(1, 8))))
            continue
        batch = []
        for _ in range(draw(st.integers(1, 5))):
            if sent and draw(st.integers(0, 3)) == 0:
                batch.append(draw(st.sampled_from(sent)))  # a resend: acknowledged as a duplicate
                continue
            robot = draw(st.sampled_from(["r1", "r2"]))
            seq[robot] += 1
            frame = draw(st.sampled_from(["robot", "map"]))
            message = {"type": "detections", "robot": robot, "seq": seq[robot], "stamp": 1000.0 + seq[robot], "frame": frame,
                       "detections": draw(DETECTIONS)}
            if frame == "robot" or draw(st.booleans()):
                message["robot_pose"] = {"x": draw(NEAR), "y": draw(NEAR), "yaw": draw(YAW)}
            batch.append(message)
            sent.append(message)
        steps.append(("ingest", batch))
    return steps


@pytest.mark.parametrize("mode", ["paper", "default"])
@given(steps=sessions())
def test_object_counts_equal_their_part_of_links_in_the_store(mode: str, steps: list[tuple[str, Any]]) -> None:
    with Service.open(None) as service:
        service.ingestion.put_map("fz", layout({**TWO_ROOMS, "settings": {"mode": mode}})).result()
        expected: dict[tuple[str, int], int] = {}
        for kind, payload in steps:
            if kind == "remove":
                if payload in {o.number for o in maps.read_objects(service.kb, MapIris.of("fz"))}:
                    service.ingestion.delete_object("fz", payload).result()
                continue
            messages, rejected = parse_body(ndjson(*payload))
            assert not rejected
            service.ingestion.ingest("fz", messages).result()
            for m in payload:
                expected[(m["robot"], m["seq"])] = len(m["detections"])
        contents = read_map(service.kb.store, "fz")
        assert not exact_problems(contents, "fz", expected)
        assert not link_count_problems(contents)
        if mode == "paper":
            # The paper's merge is the union of boxes. The default fusion estimates an object's extent from its
            # detections instead, and its box need not hold every detection's centre (an outlier's); see the report.
            _assert_stored_objects_hold_their_detections(service)


def _assert_stored_objects_hold_their_detections(service: Service) -> None:
    iris = MapIris.of("fz")
    graph = NamedNode(iris.graph)
    members: dict[str, list[Box]] = {}
    for link in service.kb.store.quads_for_pattern(None, NamedNode(v.IS_PART_OF), None, graph):
        box = next(service.kb.store.quads_for_pattern(link.subject, NamedNode(v.BOX), None, graph)).object.value
        members.setdefault(link.object.value, []).append(unpack_box(box))
    for obj in maps.read_objects(service.kb, iris):
        # Detection boxes are stored at 0.1 mm and 0.1 mrad (kb.mapping.pack_numbers): allow for that rounding.
        assert_object_holds_its_detections(obj, members[iris.object(obj.number)], 1e-3)
