"""find-object grown up: ranking by path and belief, likely places from the priors, the SPARQL it ran."""

from __future__ import annotations

import math

import pytest

from kb.errors import InvalidInput, NotFound
from queries import find_object
from queries.evidence import expected_cost, p_real
from queries.navigation import put_grid
from tests.queries.houses import BEHIND_A_WALL, House
from vimantic.service import Service


@pytest.fixture
def house(service: Service) -> House:
    return House(service, "wall", BEHIND_A_WALL)


def test_the_nearest_bottle_by_path_not_by_straight_line_behind_a_wall(house: House) -> None:
    house.place("bottle", 4.6, 0.5)  # east, behind the wall: 1.1 m straight, 10.06 m by path
    house.place("bottle", 0.5, 3.5)  # west: 4.24 m straight and by path
    house.robot("r1", 3.5, 0.5)
    result = find_object(house.service.kb, house.service.objects, "wall", "bottle", robot="r1")
    assert result.via == "rooms"
    assert [(c.object.box.x, c.object.room) for c in result.candidates] == [(0.5, "west"), (4.6, "east")]
    near, far = result.candidates
    assert near.path_length == pytest.approx(math.hypot(3.0, 3.0))
    assert far.path_length == pytest.approx(math.sqrt(25.25) + math.sqrt(25.36))
    assert far.distance == pytest.approx(1.1) and near.distance > far.distance  # by straight line the order is the other
    assert far.expected_cost == pytest.approx(expected_cost(far.path_length, p_real(0.9, 2)))  # type: ignore[arg-type]


def test_the_same_bottle_by_path_on_an_occupancy_grid(house: House) -> None:
    # A 8 × 6 m grid at 0.1 m/cell: the layout's wall at x = 4 with a gap at y 5.2..5.8 (the door).
    width, height = 80, 60
    pixels = bytearray([254] * (width * height))
    for row in range(height):  # image rows run from the top (y = 6) down
        y = 6.0 - (row + 0.5) * 0.1
        if not 5.2 <= y <= 5.8:
            for col in (39, 40):
                pixels[row * width + col] = 0
    pgm = f"P5\n{width} {height}\n255\n".encode() + bytes(pixels)
    put_grid(house.service.kb, "wall", "image: w.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n", pgm, robot_radius=0.1).result()
    house.place("bottle", 4.6, 0.5)
    house.place("bottle", 0.5, 3.5)
    house.robot("r1", 3.5, 0.5)
    result = find_object(house.service.kb, house.service.objects, "wall", "bottle", robot="r1")
    assert result.via == "grid"
    near, far = result.candidates
    assert (near.object.box.x, far.object.box.x) == (0.5, 4.6)
    assert far.path_length > 9.0 and near.path_length == pytest.approx(math.hypot(3, 3), abs=0.25)  # type: ignore[operator]


def test_a_surer_object_a_little_farther_beats_a_doubtful_near_one(house: House) -> None:
    house.place("cup", 1.0, 1.0, n=1, score=0.85)  # seen once: P(real) = 0.85
    house.place("cup", 2.5, 1.0, n=6, score=0.95)  # seen six times: P(real) = 1 - 0.05^3.5
    house.robot("r1", 0.5, 1.0)
    shown = find_object(house.service.kb, house.service.objects, "wall", "cup", robot="r1")
    assert [c.object.box.x for c in shown.candidates] == [2.5]  # the doubtful one is not shown (1 < γ = 2)
    every = find_object(house.service.kb, house.service.objects, "wall", "cup", robot="r1", min_detections=1)
    # costs: 0.5 + 0.15 * 10 = 2.0 against 2.0 + (0.05 ** 3.5) * 10 = 2.0003 -> nearly tied; with a 20 m penalty the sure one wins
    assert [c.object.box.x for c in every.candidates] == [1.0, 2.5]
    careful = find_object(house.service.kb, house.service.objects, "wall", "cup", robot="r1", min_detections=1, miss_penalty=20.0)
    assert [c.object.box.x for c in careful.candidates] == [2.5, 1.0]
    assert careful.candidates[1].p_real == pytest.approx(0.85)


def test_likely_places_from_the_priors_when_no_bottle_exists(house: House) -> None:
    house.insert_priors([("room", "Bottle", "Kitchen", 0.55), ("room", "Bottle", "LivingRoom", 0.2), ("surface", "Bottle", "DiningTable", 0.4)])
    house.place("dining table", 6.0, 4.0, 0.4, size=(1.6, 0.9, 0.8))  # in east
    house.robot("r1", 1.0, 1.0)
    result = find_object(house.service.kb, house.service.objects, "wall", "bottle", robot="r1")
    assert result.candidates == []
    kinds = [(p.kind, p.category, p.room) for p in result.places]
    assert ("room", "kitchen", "west") in kinds and ("room", "living room", "east") in kinds and ("surface", "dining table", "east") in kinds
    lengths = [p.path_length for p in result.places]
    assert lengths == sorted(lengths)  # nearest first: the robot is in west (the kitchen)
    assert result.places[0].room == "west" and result.places[0].path_length == pytest.approx(math.dist((1, 1), (2, 3)))
    table = next(p for p in result.places if p.kind == "surface")
    assert table.likelihood >= 0.4 and table.surface is not None and table.surface.category == "dining table"
    # |(1,1)-(4,5.5)| + |(4,5.5)-(6,4)|: through the door
    assert table.path_length == pytest.approx(math.hypot(3, 4.5) + math.hypot(2, 1.5))


def test_likely_rooms_follow_inferred_category_scores(service: Service) -> None:
    plan = {"rooms": [{"id": "a", "polygon": [[0, 0], [3, 0], [3, 3], [0, 3]]}, {"id": "b", "polygon": [[3, 0], [6, 0], [6, 3], [3, 3]]}],
            "doors": [{"rooms": ["a", "b"], "at": [3, 1.5]}]}
    house = House(service, "scored", plan)
    house.insert_priors([("room", "Toothbrush", "Bathroom", 0.8), ("room", "Toothbrush", "Kitchen", 0.1)])
    house.insert_scores("a", {"Kitchen": 0.9, "Bathroom": 0.1})
    house.insert_scores("b", {"Bathroom": 0.7, "Bedroom": 0.3})
    result = find_object(service.kb, service.objects, "scored", "toothbrush", start=(1.0, 1.0))
    by_room = {p.room: p for p in result.places if p.kind == "room"}
    # Σ P(c | room) · P(c | toothbrush), taking the largest prior when priors.ttl gives one too: at least these sums.
    assert by_room["a"].likelihood >= 0.9 * 0.1 + 0.1 * 0.8 - 1e-9
    assert by_room["b"].likelihood >= 0.7 * 0.8 - 1e-9 and by_room["b"].category == "bathroom"
    assert [p.room for p in result.places if p.kind == "room"][:2] == ["a", "b"]  # nearest first


def test_the_answer_records_the_sparql_it_ran_with_bindings(house: House) -> None:
    house.place("bottle", 1.0, 1.0)
    result = find_object(house.service.kb, house.service.objects, "wall", "bottle", start=(0.0, 0.0), audit=True)
    names = [e.name for e in result.trace.entries]
    assert "queries/closest_objects" in names and "kb/map_rooms" in names
    run = next(e for e in result.trace.entries if e.name == "queries/closest_objects")
    assert run.bindings["class"] == "<https://w3id.org/vimantic/ontology#Bottle>" and run.rows == 1
    assert "SELECT" in run.query and "?class" in run.query
    # Re-running the recorded query with its recorded bindings gives the same rows: the record is auditable.
    from pyoxigraph import Literal, NamedNode

    def term(text: str):  # type: ignore[no-untyped-def]
        if text.startswith("<"):
            return NamedNode(text[1:-1])
        lexical, _, datatype = text.rpartition("^^")
        return Literal(lexical.strip('"'), datatype=NamedNode(datatype[1:-1]))

    rows = house.service.kb.select(run.query, {k: term(v) for k, v in run.bindings.items()})
    assert len(rows) == run.rows


def test_bad_finds_are_refused(house: House) -> None:
    with pytest.raises(InvalidInput, match="exactly one"):
        find_object(house.service.kb, house.service.objects, "wall", "bottle")
    with pytest.raises(InvalidInput, match="unknown category"):
        find_object(house.service.kb, house.service.objects, "wall", "unicorn", start=(0, 0))
    with pytest.raises(NotFound, match="no room 'attic'"):
        find_object(house.service.kb, house.service.objects, "wall", "bottle", start=(0, 0), room="attic")
    with pytest.raises(NotFound, match="no robot"):
        find_object(house.service.kb, house.service.objects, "wall", "bottle", robot="ghost")

