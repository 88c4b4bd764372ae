"""Where a report's errors come from, on hand-built detection sequences where each cause occurs (tests.queries.error_houses)."""

from __future__ import annotations

import itertools

import pytest
from pyoxigraph import NamedNode

from kb.iris import MapIris
from kb.records import Box
from queries.objects import list_objects
from queries.report import Errors, ReferenceObject, build_report
from tests.helpers import detection, detections_message
from tests.queries.error_houses import TRUTH, furnish
from tests.queries.houses import BEHIND_A_WALL, House
from vimantic.api.report import GroundTruthIn, ground_truth_references
from vimantic.service import Service

VM = "https://w3id.org/vimantic/ontology#"


@pytest.fixture(scope="module")
def errors(tmp_path_factory: pytest.TempPathFactory) -> Errors:
    """The report's errors on the map of tests.queries.error_houses (built once: every test here only reads it)."""
    with Service.open(tmp_path_factory.mktemp("errors") / "store") as service:
        furnish(service)
        references, _ = ground_truth_references(GroundTruthIn.model_validate(TRUTH), service.objects, service.ingestion.room_categories)
        report = build_report(service.kb, service.objects, service.ingestion.room_categories, "errs", references)
        objects = [(o.id, o.category) for o in list_objects(service.kb, service.objects, "errs", min_detections=1)]
    # right: the bed, a chair, the bottle on the table, a remote; wrong: the couch, the other chair, the vase, the book
    assert (report.distance.right, report.distance.wrong, report.distance.undetected) == (4, 4, 8)
    assert objects == [(1, "bed"), (2, "couch"), (3, "chair"), (4, "chair"), (5, "vase"), (6, "cup"), (7, "bottle"), (9, "book"), (10, "remote")]
    return report.errors


def test_the_summary_counts_errors_by_cause(errors: Errors) -> None:
    assert errors.false_positive_causes == {"confusion": 1, "duplicate": 1, "misplaced": 1, "phantom": 1}
    assert errors.false_negative_causes == {
        "never-seen": 2, "below-threshold": 1, "confusion": 1, "filtered": 1, "merged": 1, "misplaced": 1, "removed": 1,
    }


def test_a_phantom_seen_by_one_robot_is_named_with_what_built_it(errors: Errors) -> None:
    vase = next(e for e in errors.false_positives if e.object == 5)
    assert (vase.cause, vase.explanation, vase.reference) == ("phantom", "a phantom: seen by one robot only (r1), 3 times", None)
    assert [(s.name, s.detections, s.mean_score, s.first_seen, s.last_seen) for s in vase.robots] == [("r1", 3, pytest.approx(0.9), 1010.0, 1012.0)]
    assert (vase.detections, vase.first_seen, vase.last_seen) == (3, 1010.0, 1012.0)


def test_a_label_confusion_names_what_its_detections_say_and_the_reference_there(errors: Errors) -> None:
    couch = next(e for e in errors.false_positives if e.object == 2)
    assert couch.cause == "confusion" and couch.reference == "chair_0"
    assert couch.explanation == "a label confusion: most of its detections say couch (3 of 3), the reference object there is chair_0, a chair"
    assert [(s.name, s.detections, round(s.mean_score, 3)) for s in couch.robots] == [("r1", 2, 0.85), ("r2", 1, 0.95)]
    assert [(s.name, s.detections, round(s.mean_score, 3)) for s in couch.labels] == [("couch", 3, 0.883)]
    chair = next(e for e in errors.false_negatives if e.reference == "chair_0")
    assert (chair.cause, chair.explanation, chair.detections) == ("confusion", "fused into #2, a couch", 3)
    assert [(f.object, f.category, f.detections, f.shown, f.matched) for f in chair.fused] == [(2, "couch", 3, True, None)]


def test_duplicates_and_misplaced_objects_point_at_their_reference(errors: Errors) -> None:
    duplicate = next(e for e in errors.false_positives if e.object == 4)
    assert (duplicate.cause, duplicate.duplicate_of, duplicate.explanation) == ("duplicate", 3, "a duplicate of object #3 (both at chair_1)")
    book = next(e for e in errors.false_positives if e.object == 9)
    assert (book.cause, book.explanation) == ("misplaced", "misplaced: 0.27 m from book_0 (the criterion is 0.2 m)")
    missed = next(e for e in errors.false_negatives if e.reference == "book_0")
    assert (missed.cause, missed.detections, missed.explanation) == ("misplaced", 0, "#9, a book, is 0.27 m away (the criterion is 0.2 m)")
    merged = next(e for e in errors.false_negatives if e.cause == "merged")
    other = {"remote_0": "remote_1", "remote_1": "remote_0"}[merged.reference]
    assert merged.explanation == f"fused into #10, which matched {other}" and merged.detections == 2


def test_filtered_removed_and_below_gamma_detections_are_counted_by_reason(errors: Errors) -> None:
    by_ref = {e.reference: e for e in errors.false_negatives}
    bottle = by_ref["bottle_0"]
    assert (bottle.cause, bottle.explanation) == ("filtered", "seen 4 times but filtered: low score (3), too far (1)")
    assert bottle.filtered == {"low-score": 3, "too-far": 1} and bottle.fused == []
    assert [(s.name, s.detections, s.mean_score) for s in bottle.robots] == [("r1", 3, 0.5), ("r3", 1, 0.9)]
    assert (bottle.first_seen, bottle.last_seen) == (1013.0, 1016.0)
    assert (by_ref["bowl_0"].cause, by_ref["bowl_0"].filtered) == ("removed", {"removed": 2})
    cup = by_ref["cup_0"]
    assert (cup.cause, cup.explanation) == ("below-threshold", "seen once but below γ (#6 has 1 of 2 detections)")
    assert [(f.object, f.shown, f.counted) for f in cup.fused] == [(6, False, False)]


def test_a_never_seen_object_is_not_given_the_detections_of_what_stands_on_it(errors: Errors) -> None:
    by_ref = {e.reference: e for e in errors.false_negatives}
    assert (by_ref["tv_0"].cause, by_ref["tv_0"].explanation, by_ref["tv_0"].detections) == ("never-seen", "never seen", 0)
    table = by_ref["dining_table_0"]
    assert (table.cause, table.detections, table.other_detections) == ("never-seen", 0, 2)  # the bottle on it


def test_below_the_existence_threshold_in_the_default_mode(service: Service) -> None:
    house = House(service, "d", BEHIND_A_WALL, settings={"mode": "default"})
    seq = itertools.count(1)
    house.ingest(
        detections_message(next(seq), detection("cup", 1.0, 1.0, 0.8), robot="r1", frame="map", pose=None),
        *(detections_message(next(seq), detection("chair", 5.0, 1.0, 0.45, size=(0.5, 0.5, 0.9)), robot="r1", frame="map", pose=None) for _ in range(4)),
    )
    references = [ReferenceObject("cup_0", VM + "Cup", "cup", Box(1.0, 1.0, 0.8, 0.0, 0.08, 0.08, 0.25)),
                  ReferenceObject("chair_0", VM + "Chair", "chair", Box(5.0, 1.0, 0.45, 0.0, 0.5, 0.5, 0.9))]
    report = build_report(service.kb, service.objects, service.ingestion.room_categories, "d", references)
    assert report.distance.right == 1 and report.errors.false_positives == []
    (cup,) = report.errors.false_negatives
    existence = list_objects(service.kb, service.objects, "d", min_detections=1)[0].existence
    assert cup.cause == "below-threshold" and existence is not None and existence < 0.8
    assert cup.explanation == f"seen once but below the existence threshold (#1: {existence:.2f} < 0.8)"
    counted = build_report(service.kb, service.objects, service.ingestion.room_categories, "d", references, min_detections=2)
    assert counted.errors.false_negatives[0].explanation == "seen once but below min_detections (#1 has 1 of 2 detections)"


def test_report_rqs_give_the_sources_of_an_object_and_every_detection_with_its_fate(service: Service) -> None:
    house = House(service, "q", BEHIND_A_WALL)
    house.ingest(
        detections_message(1, detection("couch", 5.0, 1.0, score=0.8), robot="r1", frame="map", pose=None),
        detections_message(2, detection("chair", 5.0, 1.0, score=0.9), robot="r1", frame="map", pose=None),
        detections_message(3, detection("couch", 5.0, 1.0, score=0.9), robot="r2", frame="map", pose=None),
        detections_message(4, detection("couch", 1.0, 1.0, score=0.3), robot="r2", frame="map", pose=None),
    )
    iris = MapIris.of("q")
    graph = NamedNode(iris.graph)
    sources = service.kb.select_named("queries", "report_object_sources", {"graph": graph, "object": NamedNode(iris.object(1))})
    assert [(r["robot"], r["label"], r["detections"], r["meanScore"], r["firstSeen"], r["lastSeen"]) for r in sources] == [
        (iris.robot("r1"), "couch", 1, 0.8, "1970-01-01T00:16:41Z", "1970-01-01T00:16:41Z"),
        (iris.robot("r2"), "couch", 1, 0.9, "1970-01-01T00:16:43Z", "1970-01-01T00:16:43Z"),
    ]  # the chair is a second object: the paper's rules merge only the same class
    rows = service.kb.select_named("queries", "report_detections", {"graph": graph})
    got = sorted((r["robot"].rsplit("/", 1)[-1], r["label"], r["score"], r["box"].split()[0], r["time"], r["object"], r["reason"]) for r in rows)
    assert got == [
        ("r1", "chair", 0.9, "5.0000", "1970-01-01T00:16:42Z", iris.object(2), None),
        ("r1", "couch", 0.8, "5.0000", "1970-01-01T00:16:41Z", iris.object(1), None),
        ("r2", "couch", 0.3, "1.0000", "1970-01-01T00:16:44Z", None, "low-score"),
        ("r2", "couch", 0.9, "5.0000", "1970-01-01T00:16:43Z", iris.object(1), None),
    ]


def test_docstring_examples_of_the_error_accounts() -> None:
    import doctest

    import queries.report.errors

    result = doctest.testmod(queries.report.errors)
    assert result.attempted > 0 and result.failed == 0
