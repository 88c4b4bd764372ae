"""The terms a request can name, with the words that name them: object classes, room categories and functions.

Every term's phrases are its `rdfs:label` and `skos:altLabel`s, reduced to their content words and stems
(`queries.language.words`); its `rdfs:comment`'s content words are kept too, as weaker evidence. All of it is read
from the T-box (`class_texts.rq`, `function_texts.rq`), never written in Python.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from functools import lru_cache

from pyoxigraph import NamedNode

from kb import vocabulary as v
from kb.store import KnowledgeBase
from queries.explain import Trace
from queries.language.words import PARTICLES, content_words

FUNCTION = v.VM + "Function"
KINDS = ("class", "function", "room")


@dataclass(frozen=True)
class Phrase:
    """A label or alt label: its text, its content words and their stems."""

    text: str
    words: tuple[str, ...]
    stems: tuple[str, ...]


@dataclass(frozen=True)
class Term:
    """A class, a room category or a function, and how people name it."""

    iri: str
    kind: str
    """'class' (an object class), 'room' (a room category) or 'function'."""
    label: str
    phrases: tuple[Phrase, ...]
    comment: str | None
    comment_stems: frozenset[str] = frozenset()

    @property
    def document(self) -> str:
        """What the term is, in one line: its label and comment (what a sentence embedding compares with)."""
        return f"{self.label}: {self.comment}" if self.comment else self.label


@dataclass(frozen=True)
class Lexicon:
    """Every term, with indexes from stems to the terms whose phrases or comments hold them."""

    terms: dict[str, Term]
    phrases: dict[tuple[str, ...], tuple[tuple[str, Phrase], ...]] = field(default_factory=dict)
    """Phrase stems -> (term IRI, phrase) pairs (a term may have several phrases of the same stems)."""
    comment_index: dict[str, frozenset[str]] = field(default_factory=dict)
    """A comment word's stem -> the terms (classes and functions) whose comment holds it."""
    longest: int = 1

    @classmethod
    def of(cls, terms: list[Term]) -> Lexicon:
        phrases: dict[tuple[str, ...], list[tuple[str, Phrase]]] = defaultdict(list)
        comments: dict[str, set[str]] = defaultdict(set)
        for term in terms:
            for phrase in term.phrases:
                phrases[phrase.stems].append((term.iri, phrase))
            if term.kind != "room":
                for s in term.comment_stems:
                    comments[s].add(term.iri)
        return cls(
            terms={t.iri: t for t in terms},
            phrases={k: tuple(vs) for k, vs in phrases.items()},
            comment_index={k: frozenset(vs) for k, vs in comments.items()},
            longest=max((len(k) for k in phrases), default=1),
        )

    def of_kind(self, kind: str) -> list[Term]:
        return [t for t in self.terms.values() if t.kind == kind]

    @property
    def label_texts(self) -> dict[str, str]:
        """Every label and alt label (lower case) -> the preferred label of its term."""
        return {p.text.lower(): t.label for t in self.terms.values() for p in t.phrases}


def phrase(text: str) -> Phrase | None:
    """A label as matching sees it; None when it has no content word."""
    found = content_words(text)
    if not found:
        return None
    return Phrase(text, tuple(w.text for w in found), tuple(w.stem for w in found))


def load_lexicon(kb: KnowledgeBase, trace: Trace | None = None) -> Lexicon:
    """Read every object class (under vm:Object), room category (under vm:Room) and function with its words.

    The queries run every time (a few milliseconds); the lexicon built from their rows is kept for the same rows.
    """
    trace = trace or Trace()
    rows: list[tuple[str, str, str, str]] = []
    for kind, root in (("class", v.OBJECT), ("room", v.ROOM)):
        rows += [(kind, str(r["term"]), str(r["kind"]), str(r["text"])) for r in trace.select(kb, "queries", "class_texts", {"root": NamedNode(root)})]
    rows += [("function", str(r["term"]), str(r["kind"]), str(r["text"])) for r in trace.select(kb, "queries", "function_texts", {})]
    return _lexicon(tuple(rows))


@lru_cache(maxsize=8)
def _lexicon(rows: tuple[tuple[str, str, str, str], ...]) -> Lexicon:
    grouped: dict[tuple[str, str], dict[str, list[str]]] = {}
    for kind, term, text_kind, text in rows:
        grouped.setdefault((kind, term), {}).setdefault(text_kind, []).append(text)
    terms = []
    for (kind, iri), texts in sorted(grouped.items()):
        labels = sorted(texts.get("label", [])) or [iri.rsplit("#", 1)[-1]]
        phrases = [p for text in (*labels, *sorted(texts.get("altLabel", []))) if (p := phrase(text)) is not None]
        comment = (texts.get("comment") or [None])[0]
        stems = frozenset(w.stem for w in content_words(comment) if w.text not in PARTICLES) if comment else frozenset()
        terms.append(Term(iri, kind, labels[0], tuple(phrases), comment, stems))
    return Lexicon.of(terms)
