"""The review list: low score, few detections, conflicting labels; each with a free pose to look from."""

from __future__ import annotations

import math

import pytest
from shapely import Point, Polygon

from queries.evidence import p_real
from queries.review import review
from tests.queries.houses import BEHIND_A_WALL, House
from vimantic.service import Service


@pytest.fixture
def house(service: Service) -> House:
    house = House(service, "rev", BEHIND_A_WALL)
    house.place("vase", 1.0, 1.0, n=5, score=0.95)  # sure: not listed
    house.place("cup", 2.0, 4.0, n=3, score=0.82)  # low score
    house.place("bowl", 6.0, 1.0, n=1, score=0.95)  # seen once: not shown (γ = 2)
    house.place("bottle", 3.0, 2.0, n=3, score=0.95)  # sure, but ...
    house.place("cup", 3.02, 2.0, n=2, score=0.5)  # ... two low-score cup detections (filtered out) overlap it
    house.place("vase", 3.03, 2.0, n=1, score=0.95)  # ... and a vase seen once
    house.place("dining table", 6.0, 4.5, 0.4, size=(1.6, 0.9, 0.8), n=4, score=0.95)  # furniture a pose must avoid
    return house


def test_uncertain_objects_are_listed_least_believed_first_with_their_reasons(house: House) -> None:
    result = review(house.service.kb, house.service.objects, "rev")
    listed = [(i.object.category, i.object.box.x) for i in result.items]
    assert listed == [("vase", 3.03), ("bottle", 3.0), ("bowl", 6.0), ("cup", 2.0)]
    vase, bottle, bowl, cup = result.items
    assert bottle.conflicts[0].label == "cup" and bottle.conflicts[0].detections == 2 and bottle.conflicts[0].objects == ()
    assert bottle.conflicts[1].label == "vase" and bottle.conflicts[1].objects == (vase.object.id,)
    assert bottle.p_category == pytest.approx(3 / (3 + 2 + 1)) and bottle.belief == pytest.approx(p_real(0.95, 3) * 0.5)
    assert "conflicting detections: cup ×2, vase ×1" in bottle.reasons
    assert not bowl.shown and bowl.reasons == ["few detections: 1 ≤ 2 (not shown: below γ = 2)"]
    assert cup.reasons == ["low score 0.82 < 0.90"] and cup.shown
    assert {c.label for c in vase.conflicts} == {"bottle", "cup"}


def test_each_item_has_a_free_pose_inside_its_room_facing_it(house: House) -> None:
    result = review(house.service.kb, house.service.objects, "rev", view_distance=1.0)
    rooms = {r["id"]: Polygon(r["polygon"]) for r in BEHIND_A_WALL["rooms"]}
    table = Polygon([(5.2, 4.05), (6.8, 4.05), (6.8, 4.95), (5.2, 4.95)])
    for item in result.items:
        pose = item.look_from
        assert pose is not None, item.object
        here = Point(pose.x, pose.y)
        assert rooms[item.object.room].buffer(-0.2 + 1e-9).contains(here)  # type: ignore[index]
        assert table.distance(here) >= 0.2 - 1e-9
        assert math.cos(pose.yaw - math.atan2(item.object.box.y - pose.y, item.object.box.x - pose.x)) == pytest.approx(1.0)
        assert pose.distance in (1.0, 0.75, 1.25, 0.5, 1.5)


def test_filters_and_thresholds(house: House) -> None:
    kb, objects = house.service.kb, house.service.objects
    east = review(kb, objects, "rev", room="east")
    assert [i.object.category for i in east.items] == ["bowl"]
    cups = review(kb, objects, "rev", category="cup")
    assert [i.object.box.x for i in cups.items] == [2.0]
    strict = review(kb, objects, "rev", max_score=0.5, max_detections=0)
    assert [i.object.category for i in strict.items] == ["vase", "bottle"]  # only the conflicts are left


def test_in_the_default_mode_an_object_below_the_existence_threshold_is_listed_for_it_not_for_gamma(service: Service) -> None:
    house = House(service, "fresh", BEHIND_A_WALL, settings={"mode": "default"})
    house.place("bowl", 6.0, 1.0, n=1, score=0.95)  # seen once: its existence is below the threshold
    (item,) = review(house.service.kb, house.service.objects, "fresh").items
    assert not item.shown and item.object.existence is not None and item.object.existence < 0.8
    assert "few detections: 1 ≤ 2" in item.reasons  # no word of γ: the default mode does not show by it
    assert f"uncertain existence {item.object.existence:.2f} < 0.80 (not shown)" in item.reasons
