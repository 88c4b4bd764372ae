"""Functions as knowledge (`ontologies/functions.ttl`) and find-for: the T-box, OWL 2 RL, the priors and the ranking."""

from __future__ import annotations

import pytest
from pyoxigraph import NamedNode

from kb import KnowledgeBase
from kb.errors import InvalidInput
from kb.vocabulary import VM
from queries import find_object
from queries.functions import AFFORDS, candidate_order, find_for, load_functions
from reasoning import reason_map
from reasoning.engine import Materialization
from reasoning.reference import owlrl_entailments
from reasoning.tbox import load_tbox
from tests.queries.function_houses import Flat
from vimantic.service import Service

TYPE = "http://www.w3.org/1999/02/22-rdf-syntax-ns#type"

# Where the things that afford each function are typically found, by common sense; the priors of the classes that
# afford it (priors.ttl, averaged over those classes) must put the most weight on one of these room categories.
TYPICAL_ROOMS: dict[str, set[str]] = {
    "HeatingFood": {"Kitchen"}, "Cooking": {"Kitchen"}, "Toasting": {"Kitchen"}, "KeepingFoodFresh": {"Kitchen"},
    "Storing": {"Kitchen", "Bedroom"}, "Carrying": {"Bedroom", "Hall"}, "Washing": {"Kitchen", "Bathroom"},
    "BrushingTeeth": {"Bathroom"}, "DryingHair": {"Bathroom"}, "UsingTheToilet": {"Bathroom"}, "Sitting": {"LivingRoom"},
    "Sleeping": {"Bedroom"}, "Relaxing": {"LivingRoom", "Bedroom"}, "Watching": {"LivingRoom"}, "ChangingTheChannel": {"LivingRoom"},
    "Reading": {"LivingRoom", "Bedroom"}, "Writing": {"LivingRoom", "Bedroom"}, "Working": {"LivingRoom", "Bedroom"},
    "Calling": {"LivingRoom", "Bedroom"}, "TellingTheTime": {"LivingRoom"}, "Drinking": {"Kitchen"}, "Pouring": {"Kitchen"},
    "Eating": {"Kitchen"}, "EatingWithCutlery": {"Kitchen"}, "Serving": {"Kitchen"}, "Dining": {"Kitchen", "LivingRoom"},
    "PuttingThingsDown": {"Kitchen", "LivingRoom"}, "Cutting": {"Kitchen"}, "DisplayingFlowers": {"LivingRoom"},
    "Decorating": {"LivingRoom"}, "Playing": {"Bedroom"},
}


def local(iri: str) -> str:
    return iri.rsplit("#", 1)[-1]


# ----------------------------------------------------------------------------------------------- the T-box


def test_every_function_has_a_label_alt_labels_a_comment_and_a_class_that_affords_it(kb: KnowledgeBase) -> None:
    functions = load_functions(kb).by_iri
    assert len(functions) >= 25
    for f in functions.values():
        assert f.label and f.alt_labels and f.comment and "\n" not in f.comment, f.iri
        assert f.afforded_by, f"nothing affords {f.label}"
    assert {"HeatingFood", "KeepingFoodFresh", "Washing", "Sitting", "Sleeping", "Storing", "Watching", "Reading", "Drinking",
            "Eating", "Cooking", "Cutting", "Writing", "Working", "Relaxing"} <= {local(i) for i in functions}


def test_every_named_class_and_function_of_the_tbox_has_a_label_and_a_comment(kb: KnowledgeBase) -> None:
    rows = kb.select(
        """PREFIX owl: <http://www.w3.org/2002/07/owl#> PREFIX rdfs: <http://www.w3.org/2000/01/rdf-schema#>
        PREFIX vm: <https://w3id.org/vimantic/ontology#>
        SELECT ?term WHERE { GRAPH <https://w3id.org/vimantic/ontology> {
          { ?term a owl:Class } UNION { ?term a vm:Function }
          FILTER(isIRI(?term))
          FILTER NOT EXISTS { ?term rdfs:label ?label . ?term rdfs:comment ?comment }
        } }""",
        {},
    )
    assert [r["term"] for r in rows] == []


def test_no_phrase_names_two_functions(kb: KnowledgeBase) -> None:
    functions = load_functions(kb)
    for f in functions.by_iri.values():
        for name in (f.label, *f.alt_labels):
            assert functions.resolve(name) == f.iri, (name, f.iri)


def test_the_things_that_afford_a_function_are_typically_where_the_priors_say(kb: KnowledgeBase) -> None:
    functions = load_functions(kb).by_iri
    assert set(TYPICAL_ROOMS) == {local(i) for i in functions}
    for iri, f in functions.items():
        weight: dict[str, float] = {}
        for c in f.afforded_by:
            for row in kb.select_named("queries", "room_priors", {"class": NamedNode(c)}):
                weight[local(str(row["category"]))] = weight.get(local(str(row["category"])), 0.0) + float(row["likelihood"]) / len(f.afforded_by)
        assert weight, f"no priors for the classes that afford {f.label}"
        assert max(weight, key=weight.__getitem__) in TYPICAL_ROOMS[local(iri)], (f.label, weight)


def test_functions_reach_subclasses_through_the_hierarchy(kb: KnowledgeBase) -> None:
    functions = load_functions(kb)
    assert functions.afforded(VM + "Apple") == {VM + "Eating": VM + "Food"}  # the restriction is on vm:Food
    assert functions.path(VM + "Apple", VM + "Food") == (VM + "Apple", VM + "Food")
    assert set(functions.afforded(VM + "Oven")) == {VM + "HeatingFood", VM + "Cooking"}
    assert functions.acted_on_by(VM + "Pizza") >= {VM + "HeatingFood", VM + "Cooking", VM + "Cutting"}


# ----------------------------------------------------------------------------------------------- OWL 2 RL


def test_the_compiled_rules_derive_every_affordance_exactly_as_owlrl(kb: KnowledgeBase) -> None:
    tbox = load_tbox(kb)
    o = "<https://w3id.org/vimantic/map/f/object/{}>"
    abox = [(o.format(1), f"<{TYPE}>", f"<{VM}Microwave>"), (o.format(2), f"<{TYPE}>", f"<{VM}Apple>"), (o.format(3), f"<{TYPE}>", f"<{VM}Couch>")]
    m = Materialization(tbox.schema, tbox.closure)
    m.load(abox)
    expected, _ = owlrl_entailments(tbox, abox)
    assert m.output() == expected
    affords = {(s, local(obj[1:-1])) for s, p, obj in expected if p == f"<{AFFORDS}>"}
    assert affords == {(o.format(1), "HeatingFood"), (o.format(2), "Eating"), (o.format(3), "Sitting"), (o.format(3), "Relaxing")}


def test_find_for_finds_what_reasoning_says_affords_the_function(service: Service) -> None:
    flat = Flat(service, "fr")
    flat.put("couch", 2.0, 2.0, size=(2.0, 0.9, 0.8))
    flat.put("banana", 3.0, 5.0, size=(0.2, 0.05, 0.05))
    inferred = reason_map(service.kb, "fr").materialization.output()
    for function in ("eating", "sitting", "washing", "drinking", "sleeping", "relaxing"):
        iri = load_functions(service.kb).resolve(function)
        reasoned = {s[1:-1] for s, p, o in inferred if p == f"<{AFFORDS}>" and o == f"<{iri}>"}
        answer = find_for(service.kb, service.objects, "fr", function, robot="r1", limit=1000, min_detections=1)
        assert {c.candidate.object.iri for c in answer.candidates} == reasoned and reasoned, function


# ----------------------------------------------------------------------------------------------- find-for


@pytest.fixture
def flat(service: Service) -> Service:
    Flat(service)
    return service


def test_find_for_ranks_candidates_as_find_object_ranks_them(flat: Service) -> None:
    answer = find_for(flat.kb, flat.objects, "flat", "drinking", robot="r2", limit=10)
    assert answer.function == "drinking" and {local(c) for c in answer.classes} == {"Bottle", "Cup", "WineGlass"}
    merged = [c for category in ("bottle", "cup", "wine glass") for c in find_object(flat.kb, flat.objects, "flat", category, robot="r2", limit=10).candidates]
    assert [c.candidate.object.category for c in answer.candidates] == ["cup", "bottle"]  # bed_b, then bath_far across the corridor
    assert [c.candidate.object.id for c in answer.candidates] == [c.object.id for c in sorted(merged, key=candidate_order)]
    assert [c.candidate.expected_cost for c in answer.candidates] == sorted(c.candidate.expected_cost for c in answer.candidates)  # type: ignore[type-var]
    assert answer.via == "rooms" and answer.robot == "r2" and answer.places == []


def test_each_candidate_carries_its_reasoning_chain(flat: Service) -> None:
    (apple,) = find_for(flat.kb, flat.objects, "flat", "eating", robot="r2").candidates
    assert [(link.relation, link.label) for link in apple.chain] == [
        ("instance", f"apple {apple.candidate.object.id}"), ("rdf:type", "apple"), ("rdfs:subClassOf", "food"), ("vm:affords", "eating"),
    ]
    assert apple.chain[0].term == apple.candidate.object.iri and apple.chain[-1].term == VM + "Eating"
    assert apple.explanation == (
        f"apple {apple.candidate.object.id} is an apple (rdf:type); an apple is a food (rdfs:subClassOf); a food affords eating "
        f"(owl:hasValue restriction on vm:affords); so apple {apple.candidate.object.id} affords eating (OWL 2 RL cax-sco, cls-hv1)"
    )


def test_nothing_known_gives_likely_places_from_the_priors_of_what_affords_it(flat: Service) -> None:
    answer = find_for(flat.kb, flat.objects, "flat", "drying hair", robot="r2")
    assert answer.candidates == [] and answer.places
    # priors.ttl: a hair drier is on a sink (0.6), a chair or a bed, in a bathroom (0.7), a dressing room or a bedroom.
    assert {p.for_label for p in answer.places} == {"hair drier"}
    assert ("surface", "sink", "bath_near") in {(p.place.kind, p.place.category, p.place.room) for p in answer.places}
    lengths = [p.place.path_length for p in answer.places]
    assert lengths == sorted(lengths)  # type: ignore[type-var]


def test_a_function_is_named_by_any_of_its_labels_in_any_inflection(flat: Service) -> None:
    for name in ("washing", "wash", "Wash up", "washed", "do the dishes", "WASHING"):
        answer = find_for(flat.kb, flat.objects, "flat", name, robot="r2")
        assert answer.function_iri == VM + "Washing" and [c.candidate.object.category for c in answer.candidates] == ["sink", "sink"], name


def test_an_unknown_function_is_refused_with_the_nearest_functions(flat: Service) -> None:
    with pytest.raises(InvalidInput, match=r"unknown function 'heeting food'; did you mean: heating food"):
        find_for(flat.kb, flat.objects, "flat", "heeting food", robot="r2")
    with pytest.raises(InvalidInput, match="exactly one of 'robot'"):
        find_for(flat.kb, flat.objects, "flat", "washing")


# ----------------------------------------------------------------------------------------------- the .rq files


def test_the_function_queries_answer_their_rows(kb: KnowledgeBase) -> None:
    affordances = {(local(str(r["function"])), str(r["relation"]), local(str(r["class"]))) for r in kb.select_named("queries", "affordances", {})}
    assert {("HeatingFood", "affordedBy", "Microwave"), ("HeatingFood", "affordedBy", "Oven"), ("HeatingFood", "actsOn", "Food"),
            ("Eating", "affordedBy", "Food")} <= affordances
    assert not {row for row in affordances if row[1] == "affordedBy" and row[2] == "Apple"}  # stated on vm:Food, reached by subclassing
    parents = {(local(str(r["class"])), local(str(r["parent"]))) for r in kb.select_named("queries", "class_parents", {})}
    assert {("Apple", "Food"), ("Food", "Object"), ("Microwave", "Appliance")} <= parents and ("Apple", "Object") not in parents
    texts = {(local(str(r["term"])), str(r["kind"]), str(r["text"])) for r in kb.select_named("queries", "function_texts", {})}
    assert {("Drinking", "label", "drinking"), ("Drinking", "altLabel", "drink from")} <= texts
    rooms = kb.select_named("queries", "class_texts", {"root": NamedNode(VM + "Room")})
    assert {"root": VM + "Room", "term": VM + "Kitchen", "kind": "label", "text": "kitchen"} in rooms
    assert not any(str(r["term"]).endswith("#Cup") for r in rooms)


def test_docstring_examples() -> None:
    import doctest

    import queries.functions

    result = doctest.testmod(queries.functions)
    assert result.attempted > 0 and result.failed == 0
