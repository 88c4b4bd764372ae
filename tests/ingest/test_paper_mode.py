"""The paper mode through ingestion: exactly the paper's rules (`PaperObjectManager`), with its shown flag at γ."""

from __future__ import annotations

import json
import math

import pytest

from ingest import Ingestion, SettingsIn, parse_body
from ingest.frames import compose
from ingest.object_manager import PaperObjectManager
from ingest.observation import Observation
from ingest.rooms import RoomLocator
from kb import KnowledgeBase, maps, mapping
from kb.iris import MapIris
from kb.ontology import load_vocabulary
from kb import vocabulary as v
from kb.records import Box, MapSettings, Pose
from tests.helpers import layout
from vimantic.simulator import generate


def test_the_paper_mode_fuses_a_stream_exactly_as_the_papers_object_manager(kb: KnowledgeBase) -> None:
    simulation = generate(2, duration=90.0)
    ingestion = Ingestion(kb)
    ingestion.put_map("paper", layout({**simulation.layout, "settings": {"mode": "paper"}})).result()
    parsed, rejected = parse_body("\n".join(json.dumps(m) for m in simulation.messages).encode())
    ingestion.ingest("paper", parsed, rejected=rejected, partial=True).result(60)
    stored = {o.number: o for o in maps.read_objects(kb, MapIris.of("paper"))}

    # The same detections, placed as the pipeline places them, fed to the paper's manager directly.
    vocabulary = load_vocabulary(kb, v.OBJECT)
    manager = PaperObjectManager(MapSettings(mode="paper"), [], 1, RoomLocator(maps.read_layout(kb, MapIris.of("paper"))))
    for message in simulation.messages:
        if message["type"] != "detections":
            continue
        p = message["robot_pose"]
        pose = mapping.quantise_pose(Pose(p["x"], p["y"], p["z"], p["yaw"]))
        for d in message["detections"]:
            local = Box(d["position"]["x"], d["position"]["y"], d["position"]["z"], d["yaw"], d["size"]["x"], d["size"]["y"], d["size"]["z"])
            box = mapping.quantise_box(compose(pose, local))
            distance = math.hypot(box.x - pose.x, box.y - pose.y)
            stamp = mapping.quantise_stamp(message["stamp"])
            manager.fuse(Observation(d["category"], vocabulary.resolve(d["category"]), d["score"], box, distance, stamp, message["robot"]))
    manager.locate_touched()
    assert stored.keys() == manager.objects.keys() and len(stored) > 5
    for number, expected in manager.objects.items():
        got = stored[number]
        assert (got.class_iri, got.detections, got.room, got.shown) == (expected.class_iri, expected.detections, expected.room, expected.detections >= 2)
        assert (got.score, got.box, got.first_seen, got.last_seen) == (expected.score, expected.box, expected.first_seen, expected.last_seen)
        assert got.existence is None and got.categories is None and got.state is None


def test_a_new_gamma_changes_at_once_which_objects_show(kb: KnowledgeBase) -> None:
    ingestion = Ingestion(kb)
    ingestion.put_map("paper", layout({"rooms": [], "settings": {"mode": "paper"}})).result()
    message = {"type": "detections", "robot": "r", "seq": 1, "stamp": 1.0, "frame": "map",
               "detections": [{"category": "cup", "score": 0.9, "position": {"x": 1.0, "y": 0.0, "z": 0.7}, "size": {"x": 0.1, "y": 0.1, "z": 0.1}}]}
    parsed, _ = parse_body(json.dumps([message, {**message, "seq": 2}, {**message, "seq": 3}]).encode())
    ingestion.ingest("paper", parsed).result()
    (obj,) = maps.read_objects(kb, MapIris.of("paper"))
    assert obj.detections == 3 and obj.shown
    ingestion.put_settings("paper", SettingsIn(mode="paper", gamma=4)).result()
    assert not maps.read_objects(kb, MapIris.of("paper"))[0].shown
    ingestion.put_settings("paper", SettingsIn(mode="paper", gamma=3)).result()
    assert maps.read_objects(kb, MapIris.of("paper"))[0].shown
