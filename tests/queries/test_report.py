"""The report manager on a hand-made map and ground truth whose numbers are worked out by hand."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import pytest

from kb.records import Box
from queries.navigation import read_layout
from queries.explain import Trace
from kb.iris import MapIris
from queries.report import ReferenceObject, ReferenceRoom, build_report, map_as_reference, report_svg
from tests.queries.houses import BEHIND_A_WALL, House
from vimantic.service import Service

VM = "https://w3id.org/vimantic/ontology#"
# Ground truth: five objects (x, y, z, sizes), rooms west = kitchen, east = bedroom.
TRUTH = [
    ("bed_0", "Bed", "bed", (2.0, 2.0, 0.3), (2.0, 1.6, 0.6)),
    ("chair_0", "Chair", "chair", (5.0, 1.0, 0.45), (0.5, 0.5, 0.9)),
    ("chair_1", "Chair", "chair", (6.0, 1.0, 0.45), (0.5, 0.5, 0.9)),
    ("bottle_0", "Bottle", "bottle", (3.0, 4.0, 0.8), (0.08, 0.08, 0.25)),
    ("tv_0", "Tv", "tv", (7.0, 4.0, 1.0), (0.1, 1.0, 0.6)),
]


def _truth() -> list[ReferenceObject]:
    return [ReferenceObject(i, VM + c, label, Box(*p, 0.0, *s)) for i, c, label, p, s in TRUTH]


@pytest.fixture
def house(service: Service) -> House:
    house = House(service, "made", BEHIND_A_WALL)
    house.place("bed", 2.1, 2.0, 0.3, size=(2.0, 1.6, 0.6))  # 1: overlaps bed_0 (distance 0; IoU 1.9·1.6 / (2·3.2 − 3.04) = 0.905)
    house.place("chair", 5.1, 1.0, 0.45, size=(0.5, 0.5, 0.9))  # 2: overlaps chair_0 (0; IoU 0.2 / 0.3 = 0.667)
    house.place("chair", 5.0, 1.6, 0.45, size=(0.5, 0.5, 0.9))  # 3: 0.10 m from chair_0, which object 2 takes: a duplicate
    house.place("chair", 6.15, 1.0, 0.45, size=(0.5, 0.5, 0.9))  # 4: overlaps chair_1 (0; IoU 0.175 / 0.325 = 0.538)
    house.place("bottle", 3.15, 4.0, 0.8)  # 5: 3.11 − 3.04 = 0.07 m from bottle_0: right by distance, IoU 0
    house.place("cup", 7.0, 4.0, 1.0)  # 6: no cup in the truth: wrong
    house.place("vase", 1.0, 5.0, n=1)  # 7: one detection, below γ = 2: not the map's
    house.place("tv", 7.5, 2.0, 1.0, size=(0.1, 1.0, 0.6))  # 8: 1.077 m from tv_0: wrong, and tv_0 undetected
    return house


def _report(house: House, **options):  # type: ignore[no-untyped-def]
    s = house.service
    return build_report(s.kb, s.objects, s.ingestion.room_categories, "made", options.pop("references", _truth()), **options)


def test_report_numbers_on_a_hand_made_map(house: House) -> None:
    rooms = [ReferenceRoom("west", VM + "Kitchen", "kitchen"), ReferenceRoom("east", VM + "Bedroom", "bedroom")]
    report = _report(house, reference_rooms=rooms)
    assert report.detections == 7 * 2 + 1  # seven objects of two detections, the vase of one
    assert report.map_objects == 7 and report.reference_objects == 5  # objects 1-6 and 8 (γ = 2); five true ones
    d = report.distance
    # right: 1 (bed), 2 (chair_0), 4 (chair_1), 5 (bottle) = 4; wrong: 3 (duplicate), 6 (cup), 8 (tv) = 3
    assert (d.right, d.wrong, d.duplicates, d.detected, d.undetected) == (4, 3, 1, 4, 1)
    assert d.precision == pytest.approx(4 / 7) and d.recall == pytest.approx(4 / 5)
    assert d.f1 == pytest.approx(2 * (4 / 7) * (4 / 5) / (4 / 7 + 4 / 5))  # = 6.4 / 9.6 = 0.667
    i = report.iou
    # IoU ≥ 0.25: bed (0.905), chair 2 (0.667), chair 4 (0.538) = 3 right; the bottle's footprints do not overlap
    assert (i.right, i.wrong, i.duplicates, i.detected, i.undetected) == (3, 4, 0, 3, 2)
    assert i.precision == pytest.approx(3 / 7) and i.recall == pytest.approx(3 / 5) and i.f1 == pytest.approx(0.5)
    by_id = {e.object.id: e for e in report.objects}
    assert by_id[1].match_distance == "bed_0" and by_id[1].iou == pytest.approx(1.9 * 1.6 / (2 * 3.2 - 1.9 * 1.6))
    assert by_id[3].match_distance is None and by_id[3].nearest_reference == "chair_0" and by_id[3].nearest_distance == pytest.approx(0.10)
    assert by_id[5].nearest_distance == pytest.approx(0.07) and by_id[5].match_iou is None
    assert by_id[6].nearest_reference is None  # no cup in the truth
    assert by_id[8].nearest_distance == pytest.approx(math.hypot(0.4, 1.0))
    tv = next(e for e in report.references if e.reference.id == "tv_0")
    assert tv.match_distance is None and tv.nearest_object == 8
    assert [(r.id, r.mapped, r.right) for r in report.rooms] == [("west", "kitchen", True), ("east", "living room", False)]  # type: ignore[union-attr]
    assert report.room_accuracy == 0.5


def test_thresholds_and_the_objects_counted_are_configurable(house: House) -> None:
    loose = _report(house, max_distance=1.2)
    # Within 1.2 m the tv (1.077 m) is right too; the duplicate chair still has no free reference: 5 of 7.
    assert (loose.distance.right, loose.distance.undetected) == (5, 0)
    every = _report(house, min_detections=1)
    assert every.map_objects == 8 and every.distance.right == 4 and every.distance.precision == pytest.approx(4 / 8)


def test_matching_is_one_to_one_and_maximal() -> None:
    from queries.report.matching import Pair, match

    # Object 0 is nearest to reference 0 but also eligible for reference 1; object 1 only for reference 0.
    # Greedy nearest-first would give 1 pair; the maximum matching gives 2 (0 -> 1, 1 -> 0).
    pairs = [Pair(0, 0, 0.01), Pair(0, 1, 0.15), Pair(1, 0, 0.05)]
    chosen = match(pairs, lambda d: (0.2 - d) / 0.2)
    assert {i: p.reference_index for i, p in chosen.items()} == {0: 1, 1: 0}


def test_comparing_two_saved_maps(house: House) -> None:
    truth = House(house.service, "truth", BEHIND_A_WALL)
    for _, _, label, position, size in TRUTH:
        truth.place(label, *position, size=size)
    trace = Trace()
    references = map_as_reference(house.service.kb, house.service.objects, "truth", None, trace)
    assert len(references) == 5
    report = _report(house, references=references, reference_name="map truth", trace=trace)
    assert (report.distance.right, report.distance.wrong, report.distance.undetected) == (4, 3, 1)
    assert report.reference == "map truth" and report.rooms is None


def test_the_svg_plot_shows_rooms_boxes_and_matches(house: House) -> None:
    report = _report(house)
    svg = report_svg(report, read_layout(house.service.kb, MapIris.of("made"), Trace()))
    root = ET.fromstring(svg)
    ns = "{http://www.w3.org/2000/svg}"
    assert len(root.findall(f"{ns}polygon")) == 2 + 5 + 7  # rooms, reference boxes, map boxes
    assert len(root.findall(f"{ns}line")) == 4  # one per match under the distance criterion
    assert "4 right, 3 wrong, 1 undetected" in root.find(f"{ns}title").text  # type: ignore[union-attr, operator]
