"""Tasks in words answered on a simulated house (`vimantic.simulator.generate(0)`), reasoned, against its ground truth."""

from __future__ import annotations

import math
from typing import Any

import pytest

from ingest import LayoutIn, parse_body
from kb.vocabulary import VM
from queries.ask import AskResult, ask
from queries.language import NotUnderstood
from reasoning import reason_map, replace_inferred
from tests.helpers import ndjson
from tests.queries.language.commands import COMMANDS
from vimantic.service import Service
from vimantic.simulator import generate


@pytest.fixture(scope="module")
def house(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    simulation = generate(0)
    service = Service.open(tmp_path_factory.mktemp("ask") / "store")
    map_id = simulation.layout["map"]
    service.ingestion.put_map(map_id, LayoutIn.model_validate(simulation.layout)).result()
    messages, rejected = parse_body(ndjson(*simulation.messages))
    assert rejected == []
    service.ingestion.ingest(map_id, messages).result()
    # The layout names no room categories: reasoning infers them (kitchen1 is a kitchen: it holds an oven and a fridge).
    replace_inferred(service.kb, map_id, reason_map(service.kb, map_id).materialization.output()).result()
    yield service, simulation
    service.close()


def answer(house, text: str, **options: Any) -> AskResult:  # type: ignore[no-untyped-def]
    service, simulation = house
    return ask(service.kb, service.objects, simulation.layout["map"], text, robot=simulation.messages[-1]["robot"],
               room_vocabulary=service.ingestion.room_categories, **options)


def near_real(simulation, category: str, x: float, y: float, within: float = 0.5) -> bool:  # type: ignore[no-untyped-def]
    return any(o["category"] == category and math.hypot(o["position"]["x"] - x, o["position"]["y"] - y) <= within
               for o in simulation.ground_truth["objects"])


@pytest.mark.parametrize(("text", "expected"), COMMANDS, ids=[t for t, _ in COMMANDS])
def test_every_command_gets_a_plan_on_the_simulated_house(house, text: str, expected: str) -> None:  # type: ignore[no-untyped-def]
    result = answer(house, text)
    assert result.plan[0].action == "find" and result.plan[1].action in ("go_to", "report")
    if result.candidates:
        top = result.candidates[0]
        assert result.plan[1].detail["target"]["id"] == top.candidate.object.id
        assert top.chain[0].term == top.candidate.object.iri and top.chain[1].relation == "rdf:type"
        costs = [c.candidate.expected_cost for c in result.candidates]
        assert costs == sorted(costs)  # type: ignore[type-var]
    else:
        assert result.places or result.plan[1].action == "report"


def test_heat_the_meal_goes_to_a_real_oven_by_the_reasoning_chain(house) -> None:  # type: ignore[no-untyped-def]
    service, simulation = house
    result = answer(house, "heat the meal")
    assert [m.term for m in result.interpretation.targets] == [VM + "HeatingFood"]
    assert set(result.looked_for) == {"microwave", "oven"} and result.candidates  # the house has an oven, no microwave
    for c in result.candidates:
        assert c.candidate.object.category == "oven" and [link.label for link in c.chain][1:] == ["oven", "heating food"]
    top = result.candidates[0].candidate.object
    assert near_real(simulation, "oven", top.box.x, top.box.y) and top.room == "kitchen1"
    assert [s.action for s in result.plan] == ["find", "go_to"]  # nothing to bring back


def test_bring_me_something_to_drink_from_plans_to_bring_a_real_vessel(house) -> None:  # type: ignore[no-untyped-def]
    service, simulation = house
    result = answer(house, "bring me something to drink from")
    assert {c.candidate.object.category for c in result.candidates} <= {"cup", "wine glass", "bottle"} and len(result.candidates) == 5
    top = result.candidates[0].candidate.object
    assert near_real(simulation, top.category, top.box.x, top.box.y)
    find, go, bring = result.plan
    assert find.detail["what"] == ["drinking"] and set(find.detail["classes"]) == {"bottle", "cup", "wine glass"}
    assert go.detail["target"]["id"] == top.id and go.detail["robot"] == simulation.messages[-1]["robot"]
    assert bring.action == "bring" and bring.detail["target"]["id"] == top.id


def test_store_the_leftover_salad_goes_to_the_fridge(house) -> None:  # type: ignore[no-untyped-def]
    service, simulation = house
    result = answer(house, "store the leftover salad")
    (fridge,) = result.candidates
    assert fridge.candidate.object.category == "refrigerator" and fridge.chain[-1].term == VM + "KeepingFoodFresh"
    assert near_real(simulation, "refrigerator", fridge.candidate.object.box.x, fridge.candidate.object.box.y)


def test_a_function_nothing_in_the_map_affords_goes_to_the_likely_place(house) -> None:  # type: ignore[no-untyped-def]
    result = answer(house, "dry my hair")  # the simulated house has no hair drier
    assert result.candidates == [] and result.places
    assert {p.for_label for p in result.places} == {"hair drier"}
    go = result.plan[1]
    assert go.action == "go_to" and go.detail["target"]["room"] == result.places[0].place.room and "priors" in go.detail["because"]


def test_a_room_category_narrows_the_candidates_or_is_where_to_go(house) -> None:  # type: ignore[no-untyped-def]
    in_kitchen = answer(house, "a cup in the kitchen")
    assert in_kitchen.candidates and {c.candidate.object.room for c in in_kitchen.candidates} == {"kitchen1"}
    kitchen = answer(house, "go to the kitchen")
    assert kitchen.candidates == [] and [(p.place.kind, p.place.room) for p in kitchen.places] == [("room", "kitchen1")]
    assert kitchen.plan[1].detail["target"]["room"] == "kitchen1"
    nowhere = answer(house, "bring me a cup from the bathroom")
    assert nowhere.candidates == [] and nowhere.plan[1].action == "report" and nowhere.plan[1].detail["elsewhere"] > 0


def test_a_request_not_understood_changes_nothing_and_says_so(house) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(NotUnderstood, match="not understood"):
        answer(house, "fetch the xylophone")


def test_a_list_of_many_things_is_looked_for_up_to_a_bound(house) -> None:  # type: ignore[no-untyped-def]
    result = answer(house, "bring me a cup, a fork, a spoon, a knife, a bowl, a book, a clock, a remote, a vase and a mouse")
    assert len(result.interpretation.targets) == 10 and len(result.looked_for) == 8
    assert result.notes == ["the request names 10 things to look for; only the first 8 were looked for."]
    assert len(result.plan[0].detail["what"]) == 8 and len(result.candidates) == 5
