"""choose-robot: the bathroom near the bedrooms, its sink, each robot's path, the chosen robot and its ties."""

from __future__ import annotations

import math

import pytest

from kb.errors import InvalidInput, NotFound
from queries.choose_robot import choose_robot
from tests.queries.houses import BATHS_AND_BEDS, House
from vimantic.service import Service


@pytest.fixture
def house(service: Service) -> House:
    house = House(service, "flat", BATHS_AND_BEDS)
    house.place("sink", 8.5, 1.5, 0.8, size=(0.5, 0.4, 0.2))  # in bath_near, against its east wall
    house.place("sink", 8.5, 10.5, 0.8, size=(0.5, 0.4, 0.2))  # in bath_far
    return house


def _choose(house: House, **options):  # type: ignore[no-untyped-def]
    s = house.service
    return choose_robot(s.kb, s.objects, s.ingestion.room_categories, "flat", options.pop("room_category", "bathroom"), **options)


def test_the_bathroom_nearest_the_bedrooms_its_sink_and_the_closest_robot(house: House) -> None:
    house.robot("r1", 5.0, 11.5)  # in the corridor by bath_far
    house.robot("r2", 2.0, 1.0)  # in bed_a
    result = _choose(house, category="sink", near_room_category="bedroom")
    # bath_w has no asserted category and no inference: it is not a bathroom for the map.
    assert [o.room for o in result.rooms] == ["bath_far", "bath_near"]
    distances = {o.room: o.distance_to_near for o in result.rooms}
    assert distances["bath_near"] == pytest.approx(1.5 + math.hypot(2, 0.5) + 2)  # to bed_a: 5.5616 m
    assert distances["bath_far"] == pytest.approx(1.5 + math.hypot(2, 4.5) + 2)  # to bed_b (a master room is a bedroom)
    assert result.room == "bath_near" and result.near_rooms == ["bed_a", "bed_b"]
    target = result.target
    assert target is not None and target.object is not None and target.object.category == "sink"
    assert target.position == pytest.approx((8.5, 1.5))
    # The goal: 0.8 m in front of the sink's footprint (which spans x 8.25..8.75), inside the room, facing it.
    gx, gy, gyaw = target.goal
    assert 6.2 <= gx <= 8.8 and 0.2 <= gy <= 2.8 and math.dist((gx, gy), (8.5, 1.5)) == pytest.approx(0.25 + 0.8, abs=0.25)
    assert math.cos(gyaw - math.atan2(1.5 - gy, 8.5 - gx)) == pytest.approx(1.0)
    lengths = {r.name: r.path_length for r in result.robots}
    assert lengths["r2"] < lengths["r1"]  # type: ignore[operator]
    assert result.chosen == "r2" and "shortest path" in result.reason


def test_an_inferred_bathroom_counts(house: House) -> None:
    house.insert_scores("bath_w", {"Bathroom": 0.8, "Kitchen": 0.2})
    house.robot("r1", 5.0, 6.0)
    result = _choose(house, near_room_category="bedroom")
    options = {o.room: o for o in result.rooms}
    assert set(options) == {"bath_far", "bath_near", "bath_w"} and options["bath_w"].source == "score"
    assert options["bath_w"].distance_to_near == pytest.approx(2 + 4.5 + 2)  # to bed_b
    assert result.room == "bath_near"


def test_ties_go_to_the_higher_battery_then_the_lower_workload(house: House) -> None:
    house.robot("r1", 5.0, 1.0)
    house.robot("r2", 5.0, 2.6)  # 0.37 m farther from the door (6, 1.5) than r1: tied within 1 m, not within 0
    status = {"r1": (0.3, None), "r2": (0.9, None)}
    result = _choose(house, category="sink", near_room_category="bedroom", robot_status=status, tie_tolerance=1.0)
    assert result.chosen == "r2" and "highest battery" in result.reason
    equal = _choose(house, category="sink", near_room_category="bedroom", robot_status={"r1": (0.5, 3), "r2": (0.5, 1)}, tie_tolerance=1.0)
    assert equal.chosen == "r2" and "lowest workload" in equal.reason
    strict = _choose(house, category="sink", near_room_category="bedroom", robot_status=status, tie_tolerance=0.0)
    lengths = {r.name: r.path_length for r in strict.robots if r.path_length is not None}  # 'mapper' never localized: no pose
    assert strict.chosen == min(lengths, key=lambda n: lengths[n]) and {r.note for r in strict.robots if r.name == 'mapper'} == {'no known pose'}


def test_no_room_of_the_category_is_a_negative_answer_not_an_error(house: House) -> None:
    house.robot("r1", 5.0, 1.0)
    result = _choose(house, room_category="kitchen")
    assert result.room is None and result.chosen is None and "no room of category 'kitchen'" in result.reason


def test_unknown_names_are_refused(house: House) -> None:
    with pytest.raises(InvalidInput, match="unknown room category"):
        _choose(house, room_category="bathroom' } ; DROP ALL #")
    with pytest.raises(InvalidInput, match="unknown category"):
        _choose(house, category="sink> ?p ?o")
    with pytest.raises(NotFound, match="no robot 'ghost'"):
        _choose(house, robots=["ghost"])
