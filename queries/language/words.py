"""Words of an English request: tokens, the function words left out of matching, and a small rule-based stemmer.

The stemmer folds plurals and verb forms onto one stem, so that a request and a label meet whatever their form:
"heating", "heated", "heats" and "heat" all give "heat"; "dishes" gives "dish", "berries" and "berry" give "berri",
"storing" and "store" give "stor". Stems are compared with stems, never shown, so they need not be words. Irregular
forms people use in requests ("ate", "slept", "knives", "teeth") are listed.

>>> [w.stem for w in content_words("I'm tired, I need to sleep")]
['tir', 'sleep']
>>> stem("dishes"), stem("sitting"), stem("drying"), stem("knives")
('dish', 'sit', 'dri', 'knif')
"""

from __future__ import annotations

import re
from dataclasses import dataclass

_TOKEN = re.compile(r"[a-z0-9]+(?:'[a-z]+)?")
_APOSTROPHES = str.maketrans({"\u2019": "'", "\u2018": "'", "`": "'"})
_VOWELS = frozenset("aeiouy")

STOPWORDS: frozenset[str] = frozenset(
    """
    a an the this that these those some any something anything everything nothing someone somebody somewhere anywhere
    thing things stuff one ones place spot
    i me my mine myself we us our you your yours he him his she her it its they them their
    am is are was were be been being do does did doing done have has had having go goes going
    can could would should will shall may might must need needs needed want wants wanted like liked wish
    please kindly thanks thank let lets help
    get gets got getting bring brings brought fetch find show give gives grab take takes took
    where what which who whom whose when why how here there
    to for of without in into on onto at by about as over under near next beside inside
    and or but so if then than too also just only very really quite bit little lot
    now today tonight yesterday tomorrow soon later again still already while
    ok okay hey hi hello robot
    """.split()
)
"""Function words and request words ("bring me", "where is"): they say how something is asked, not what."""

PARTICLES: frozenset[str] = frozenset({"with", "from", "up", "down", "away", "out", "off", "back"})
"""Small words that change what a phrase means ("something to eat" / "something to eat with", "sit" / "sit down"):
kept for matching phrases, but never matched, nor reported unmatched, on their own."""

PLACING_VERBS: frozenset[str] = frozenset({"put", "place", "store", "stow", "keep", "leave", "move", "hang", "drop", "return", "stick", "set", "lay"})
"""Verbs whose object goes somewhere: in "put the apple in the fridge" the fridge is where to go."""

LOCATIVES: frozenset[str] = frozenset({"in", "into", "on", "onto", "inside", "under", "beside", "next", "by", "at"})

IRREGULAR: dict[str, str] = {
    "ate": "eat", "eaten": "eat", "drank": "drink", "drunk": "drink", "slept": "sleep", "sat": "sit", "brought": "bring",
    "kept": "keep", "went": "go", "gone": "go", "made": "make", "took": "take", "taken": "take", "wrote": "write",
    "written": "write", "lying": "lie", "lain": "lie", "lies": "lie", "lied": "lie", "knives": "knife", "teeth": "tooth",
    "feet": "foot", "mice": "mouse", "children": "child", "men": "man", "women": "woman", "people": "person",
    "leaves": "leaf", "loaves": "loaf", "shelves": "shelf", "halves": "half", "fed": "feed", "felt": "feel", "got": "get",
    "ran": "run", "saw": "see", "seen": "see", "told": "tell", "froze": "freeze", "frozen": "freeze", "hung": "hang",
    "tv": "tv", "tvs": "tv", "news": "news", "dishes": "dish", "clothes": "cloth", "glasses": "glass",
}
"""Irregular forms, to their base word (which is then stemmed like any other)."""

_UNDOUBLE_KEEP = frozenset("lsfz")


@dataclass(frozen=True)
class Word:
    """One token of a request, where it stands among all the tokens, and its stem."""

    text: str
    stem: str
    position: int


def tokens(text: str) -> list[str]:
    """Lower-case word tokens; clitics dropped ("I'm" -> "i", "yesterday's" -> "yesterday").

    >>> tokens("Bring me the cup, please! It's Sam's.")
    ['bring', 'me', 'the', 'cup', 'please', 'it', 'sam']
    """
    found = []
    for token in _TOKEN.findall(text.translate(_APOSTROPHES).lower()):
        head = token.split("'", 1)[0]
        if head.endswith("n") and token.endswith("n't"):  # "don't" -> "do", "can't" -> "ca" (a stopword either way)
            head = head[:-1]
        if head:
            found.append(head)
    return found


def stem(word: str) -> str:
    """The stem of one lower-case word (see the module docstring)."""
    word = IRREGULAR.get(word, word)
    if len(word) <= 2 or not word.isalpha():
        return word
    base = word
    if word.endswith(("ies", "ied")) and len(word) > 4:
        base = word[:-3] + "i"
    elif word.endswith("ing") and _has_vowel(word[:-3]) and len(word) > 4:
        base = _undouble(word[:-3])
    elif word.endswith("ed") and not word.endswith("eed") and _has_vowel(word[:-2]) and len(word) > 3:
        base = _undouble(word[:-2])
    elif word.endswith("es") and word[:-2].endswith(("s", "x", "z", "ch", "sh")) and len(word) > 4:
        base = word[:-2]
    elif word.endswith("s") and not word.endswith(("ss", "us", "is")) and len(word) > 3:
        base = word[:-1]
    if len(base) > 2 and base.endswith("y") and base[-2] not in _VOWELS:
        base = base[:-1] + "i"
    if len(base) >= 3 and base.endswith("e"):
        base = base[:-1]
    return base


def words(text: str) -> list[Word]:
    """Every token of `text` with its stem and position."""
    return [Word(t, stem(t), i) for i, t in enumerate(tokens(text))]


def content_words(text: str) -> list[Word]:
    """The tokens that say what is asked for: all but the stopwords."""
    return [w for w in words(text) if w.text not in STOPWORDS]


def _has_vowel(text: str) -> bool:
    return any(c in _VOWELS for c in text)


def _undouble(base: str) -> str:
    if len(base) >= 3 and base[-1] == base[-2] and base[-1] not in _VOWELS and base[-1] not in _UNDOUBLE_KEEP:
        return base[:-1]
    return base
