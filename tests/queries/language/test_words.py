"""Tokens, stopwords and the rule-based stemmer: inflections meet their base form, and labels meet requests."""

from __future__ import annotations

import pytest

from queries.language.words import content_words, stem, tokens


@pytest.mark.parametrize(
    "forms",
    [
        ("heat", "heats", "heated", "heating"),
        ("store", "stores", "stored", "storing"),
        ("sit", "sits", "sitting", "sat"),
        ("dry", "dries", "dried", "drying"),
        ("dish", "dishes"),
        ("glass", "glasses"),
        ("knife", "knives"),
        ("tooth", "teeth"),
        ("berry", "berries"),
        ("leftover", "leftovers"),
        ("bake", "baking", "baked"),
        ("write", "writing", "wrote", "written"),
        ("use", "used", "using"),
        ("drink", "drinking", "drank"),
        ("sleep", "sleeping", "slept"),
        ("couch", "couches"),
        ("tomato", "tomatoes"),
    ],
)
def test_inflections_share_one_stem(forms: tuple[str, ...]) -> None:
    assert len({stem(f) for f in forms}) == 1, {f: stem(f) for f in forms}


@pytest.mark.parametrize("word", ["bed", "bring", "thing", "glass", "bus", "dress", "need", "tv"])
def test_words_that_only_look_inflected_are_left_whole(word: str) -> None:
    assert stem(word) == word


def test_tokens_drop_clitics_and_punctuation() -> None:
    assert tokens("I'm sure it’s Sam's cup, isn't it?!") == ["i", "sure", "it", "sam", "cup", "is", "it"]
    assert tokens("' } UNION { ?x a ?class } #") == ["union", "x", "a", "class"]
    assert tokens("\u202e\u0000") == []


def test_content_words_leave_out_how_something_is_asked() -> None:
    assert [w.text for w in content_words("Could you please bring me something to drink from?")] == ["drink", "from"]
    assert [w.position for w in content_words("where can I sit")] == [3]


@pytest.mark.parametrize("name", ["queries.language.words"])
def test_docstring_examples(name: str) -> None:
    import doctest
    import importlib

    result = doctest.testmod(importlib.import_module(name))
    assert result.attempted > 0 and result.failed == 0
