"""Requests in words -> classes, functions and rooms, on label matching alone (the optional model is tested beside).

The table of 30 commands (`tests.queries.language.commands.COMMANDS`) must each be understood as its expected
class or function: the first target, or a function a first-target class narrows.
"""

from __future__ import annotations

import pytest

from kb import KnowledgeBase
from kb.vocabulary import VM
from queries.functions import Functions, load_functions
from queries.language import Interpretation, Lexicon, NotUnderstood, interpret, load_lexicon
from tests.queries.language.commands import COMMANDS, MORE, NONSENSE, understood_as


@pytest.fixture(scope="module")
def knowledge() -> tuple[Lexicon, Functions]:
    kb = KnowledgeBase.open(None)
    try:
        return load_lexicon(kb), load_functions(kb)
    finally:
        kb.close()


def read(knowledge: tuple[Lexicon, Functions], text: str) -> Interpretation:
    return interpret(text, *knowledge)


def roles(meaning: Interpretation) -> dict[str, str]:
    return {m.term.rsplit("#", 1)[-1]: m.role for m in meaning.matches}


@pytest.mark.parametrize(("text", "expected"), COMMANDS + MORE, ids=[t for t, _ in COMMANDS + MORE])
def test_each_command_is_understood_as_its_class_or_function(knowledge, text: str, expected: str) -> None:  # type: ignore[no-untyped-def]
    meaning = read(knowledge, text)
    assert understood_as(meaning, expected), [(m.label, m.role, m.how, m.score) for m in meaning.matches]
    assert meaning.semantic is False


def test_all_thirty_commands_are_in_the_table() -> None:
    assert len(COMMANDS) == 30 and len({t for t, _ in COMMANDS}) == 30


def test_a_match_says_how_it_matched_with_which_words_and_label(knowledge) -> None:  # type: ignore[no-untyped-def]
    (top, *_) = read(knowledge, "bring me something to drink from").matches
    assert (top.term, top.how, top.score, top.words, top.matched, top.role) == (VM + "Drinking", "exact", 1.0, ("drink", "from"), "drink from", "target")
    lemma = read(knowledge, "where are the sofas").targets[0]
    assert (lemma.term, lemma.how, lemma.score, lemma.matched) == (VM + "Couch", "lemma", 0.9, "sofa")  # matched once stemmed
    gapped = read(knowledge, "keep the milk cold").targets[0]
    assert (gapped.how, gapped.words, gapped.matched) == ("gapped", ("keep", "cold"), "keep cold")


def test_longer_phrases_win_over_their_words(knowledge) -> None:  # type: ignore[no-untyped-def]
    assert roles(read(knowledge, "store the leftover salad")) == {"KeepingFoodFresh": "target"}  # not vm:Storing for "store"
    assert [(m.term, m.words) for m in read(knowledge, "take me to the dining table").matches] == [(VM + "DiningTable", ("dining", "table"))]
    assert [m.term for m in read(knowledge, "something to eat with").targets] == [VM + "EatingWithCutlery"]
    assert [m.term for m in read(knowledge, "something to eat").targets] == [VM + "Eating"]


def test_what_a_function_acts_on_is_not_what_to_look_for(knowledge) -> None:  # type: ignore[no-untyped-def]
    assert roles(read(knowledge, "heat the pizza")) == {"HeatingFood": "target", "Pizza": "patient"}
    assert roles(read(knowledge, "rinse the cup")) == {"Washing": "target", "Cup": "patient"}
    assert roles(read(knowledge, "chop the carrots")) == {"Cutting": "target", "Carrot": "patient"}


def test_a_class_that_affords_the_function_narrows_it(knowledge) -> None:  # type: ignore[no-untyped-def]
    assert roles(read(knowledge, "bring me a cup to drink from")) == {"Cup": "target", "Drinking": "narrowed"}
    assert roles(read(knowledge, "eat the apple")) == {"Apple": "target", "Eating": "narrowed"}  # through vm:Food


def test_what_is_put_somewhere_is_carried_there(knowledge) -> None:  # type: ignore[no-untyped-def]
    meaning = read(knowledge, "put the apple in the fridge")
    assert roles(meaning)["Refrigerator"] == "target" and roles(meaning)["Apple"] == "patient"
    assert [m.term for m in meaning.targets] == [VM + "Refrigerator"]


def test_a_room_category_narrows_or_is_the_target(knowledge) -> None:  # type: ignore[no-untyped-def]
    assert roles(read(knowledge, "the cup in the kitchen")) == {"Cup": "target", "Kitchen": "room"}
    assert roles(read(knowledge, "go to the bathroom")) == {"Bathroom": "target"}


def test_words_that_matched_nothing_are_listed(knowledge) -> None:  # type: ignore[no-untyped-def]
    meaning = read(knowledge, "heat the flibbertigibbet")
    assert [m.term for m in meaning.targets] == [VM + "HeatingFood"] and meaning.unmatched == ("flibbertigibbet",)


def test_an_unknown_word_is_not_understood_with_the_nearest_labels(knowledge) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(NotUnderstood) as caught:
        read(knowledge, "fetch the sofaa")
    error = caught.value
    assert error.unmatched == ["sofaa"] and "couch" in error.nearest
    assert str(error).startswith("not understood: 'sofaa' matched no class, function or room") and "nearest labels: couch" in str(error)
    with pytest.raises(NotUnderstood, match="only function words"):
        read(knowledge, "could you please")


@pytest.mark.parametrize("text", NONSENSE)
def test_requests_that_name_nothing_are_not_understood(knowledge, text: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(NotUnderstood):
        read(knowledge, text)


def test_one_comment_word_is_a_hint_not_a_meaning(knowledge) -> None:  # type: ignore[no-untyped-def]
    # "open" is in the bowl's comment ("A round open dish for food."): alone it proposes, it does not decide.
    with pytest.raises(NotUnderstood) as caught:
        read(knowledge, "open the garage door")
    assert caught.value.nearest[0] == "bowl"
    # two words of one comment decide: "Drying wet hair with a hair drier, ..."
    assert read(knowledge, "my hair is wet").targets[0].term == VM + "DryingHair"


@pytest.mark.parametrize(
    "payload",
    ['" . } UNION { GRAPH ?g { ?s ?p ?o } } #', "' } UNION { ?x a ?class } #", "\" ; DELETE WHERE { ?s ?p ?o } #", "<https://w3id.org/vimantic/map/other>",
     "?category", "%22%7D%23", "\u202e\u0000", ") || true || ("],
)
def test_injection_payloads_are_words_like_any_other(knowledge, payload: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(NotUnderstood):
        read(knowledge, payload)
    # after a valid request they add nothing to what is looked for
    assert [m.term for m in read(knowledge, "bring me something to drink from" + payload).targets] == [VM + "Drinking"]
