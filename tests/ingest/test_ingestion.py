"""Ingestion of batches into an on-disk store: placement, deduplication, atomic refusal, removal."""

from __future__ import annotations

import math

import pytest

from ingest import BatchRejected, Ingestion, parse_body
from kb import KnowledgeBase, maps
from kb.errors import InvalidInput, NotFound
from kb.iris import MapIris
from tests.helpers import detection, detections_message, layout, localization, map_statements, ndjson


@pytest.fixture
def ingestion(kb: KnowledgeBase) -> Ingestion:
    ing = Ingestion(kb)
    ing.put_map("anto", layout()).result()
    return ing


def send(ingestion: Ingestion, *messages: dict, partial: bool = False):  # type: ignore[no-untyped-def]
    parsed, rejected = parse_body(ndjson(*messages))
    return ingestion.ingest("anto", parsed, rejected=rejected, partial=partial).result(10)


def objects(kb: KnowledgeBase):  # type: ignore[no-untyped-def]
    return maps.read_objects(kb, MapIris.of("anto"))


def test_robot_frame_detections_are_placed_with_the_robot_pose(kb: KnowledgeBase, ingestion: Ingestion) -> None:
    send(ingestion, detections_message(1, detection(x=1.0, y=0.5), pose=(2.0, 1.0, math.pi / 2)))
    (obj,) = objects(kb)
    assert (obj.box.x, obj.box.y) == pytest.approx((1.5, 2.0))
    assert obj.box.yaw == pytest.approx(math.pi / 2, abs=1e-4)  # stored at 0.1 mrad


def test_map_frame_detections_are_not_transformed(kb: KnowledgeBase, ingestion: Ingestion) -> None:
    send(ingestion, detections_message(1, detection(x=3.0, y=2.0, yaw=0.3), pose=(2.5, 1.5, 2.0), frame="map"))
    (obj,) = objects(kb)
    assert (obj.box.x, obj.box.y, obj.box.yaw) == pytest.approx((3.0, 2.0, 0.3))


def test_without_robot_pose_the_latest_localization_places_the_detections(kb: KnowledgeBase, ingestion: Ingestion) -> None:
    send(ingestion, localization(1, 1.0, 1.0, math.pi), detections_message(2, detection(x=0.5, y=0.0), pose=None))
    (obj,) = objects(kb)
    assert (obj.box.x, obj.box.y) == pytest.approx((0.5, 1.0))


def test_robot_frame_detections_of_a_robot_never_localized_are_refused(kb: KnowledgeBase, ingestion: Ingestion) -> None:
    before = map_statements(kb, "anto")
    with pytest.raises(BatchRejected, match="robot_pose or an earlier localization"):
        send(ingestion, detections_message(1, detection(), pose=None))
    assert map_statements(kb, "anto") == before


def test_a_resent_batch_is_acknowledged_as_duplicates_and_changes_nothing(kb: KnowledgeBase, ingestion: Ingestion) -> None:
    batch = [localization(1, 1, 1), detections_message(2, detection()), detections_message(3, detection())]
    first = send(ingestion, *batch)
    after_first = map_statements(kb, "anto")
    again = send(ingestion, *batch)
    assert (first.accepted, first.duplicates) == (3, 0)
    assert (again.accepted, again.duplicates) == (0, 3)
    assert map_statements(kb, "anto") == after_first
    assert objects(kb)[0].detections == 2


def test_a_repeated_seq_inside_one_batch_is_a_duplicate(ingestion: Ingestion) -> None:
    report = send(ingestion, detections_message(1, detection()), detections_message(1, detection()))
    assert (report.accepted, report.duplicates) == (1, 1)


def test_one_invalid_message_refuses_the_whole_batch_unless_partial(kb: KnowledgeBase, ingestion: Ingestion) -> None:
    good = detections_message(1, detection())
    bad = detections_message(2, detection(score=1.5))
    before = map_statements(kb, "anto")
    with pytest.raises(BatchRejected) as refused:
        send(ingestion, good, bad)
    assert [r.index for r in refused.value.rejected] == [1]
    assert map_statements(kb, "anto") == before
    report = send(ingestion, good, bad, partial=True)
    assert report.accepted == 1 and [r.index for r in report.rejected] == [1]


def test_every_detection_is_recorded_also_the_filtered_ones(kb: KnowledgeBase, ingestion: Ingestion) -> None:
    report = send(ingestion, detections_message(1, detection(), detection(score=0.3), detection("umbrella"), detection(x=5.0)))
    assert report.detections == 4 and report.fused == 1
    assert report.filtered == {"low-score": 1, "unknown-category": 1, "too-far": 1}
    rows = kb.select(
        "SELECT ?d ?why WHERE { GRAPH ?g { ?d a <https://w3id.org/vimantic/ontology#Detection> "
        "OPTIONAL { ?d <https://w3id.org/vimantic/ontology#filteredOut> ?why } } }"
    )
    assert sorted(str(r["why"]) for r in rows) == ["None", "low-score", "too-far", "unknown-category"]
    links = kb.select("SELECT (COUNT(*) AS ?n) WHERE { GRAPH ?g { ?d <https://w3id.org/vimantic/ontology#isPartOf> ?o } }")
    assert links[0]["n"] == objects(kb)[0].detections == 1


def test_synonyms_of_one_class_fuse_into_one_object(kb: KnowledgeBase, ingestion: Ingestion) -> None:
    send(ingestion, detections_message(1, detection("sofa", size=(2, 1, 1))), detections_message(2, detection("couch", size=(2, 1, 1))))
    (obj,) = objects(kb)
    assert obj.class_iri.endswith("#Couch") and obj.detections == 2


def test_removing_an_object_keeps_its_detections_marked_removed(kb: KnowledgeBase, ingestion: Ingestion) -> None:
    send(ingestion, detections_message(1, detection()), detections_message(2, detection()))
    ingestion.delete_object("anto", 1).result()
    assert objects(kb) == []
    reasons = kb.select("SELECT ?why WHERE { GRAPH ?g { ?d <https://w3id.org/vimantic/ontology#filteredOut> ?why } }")
    assert [r["why"] for r in reasons] == ["removed", "removed"]
    # a new object never reuses the removed one's number
    send(ingestion, detections_message(3, detection()))
    assert [o.number for o in objects(kb)] == [2]
    with pytest.raises(NotFound):
        ingestion.delete_object("anto", 1).result()


def test_a_new_layout_reassigns_the_rooms_of_existing_objects(kb: KnowledgeBase, ingestion: Ingestion) -> None:
    send(ingestion, detections_message(1, detection(x=1.0)))  # lands at (2, 1): kitchen1
    assert objects(kb)[0].room == "kitchen1"
    ingestion.put_map("anto", layout({"rooms": [{"id": "studio", "polygon": [[1, 0], [3, 0], [3, 2], [1, 2]]}]})).result()
    assert objects(kb)[0].room == "studio"
    assert [r.id for r in maps.read_layout(kb, MapIris.of("anto")).rooms] == ["studio"]


def test_settings_from_the_layout_apply_to_the_next_batch(kb: KnowledgeBase, ingestion: Ingestion) -> None:
    ingestion.put_map("anto", layout({"rooms": [], "settings": {"min_score": 0.5}})).result()
    report = send(ingestion, detections_message(1, detection(score=0.6)))
    assert report.fused == 1


def test_unknown_maps_and_invalid_layouts_are_refused(ingestion: Ingestion) -> None:
    with pytest.raises(NotFound):
        ingestion.ingest("nowhere", []).result()
    with pytest.raises(InvalidInput, match="self-intersecting"):
        ingestion.put_map("bowtie", layout({"rooms": [{"id": "a", "polygon": [[0, 0], [1, 1], [1, 0], [0, 1]]}]}))
    with pytest.raises(InvalidInput, match="unknown room category 'kitchn'; did you mean: kitchen"):
        ingestion.put_map("x", layout({"rooms": [{"id": "a", "polygon": [[0, 0], [1, 0], [1, 1]], "category": "kitchn"}]}))
    with pytest.raises(InvalidInput, match="does not have"):
        ingestion.put_map("x", layout({"rooms": [], "doors": [{"rooms": ["a", "b"], "at": [0, 0]}]}))
    with pytest.raises(InvalidInput, match="map id"):
        ingestion.put_map("../etc", layout())
