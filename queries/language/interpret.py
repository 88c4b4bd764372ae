"""A request in words -> the classes, functions and rooms it names, each with a score, how it matched and its role.

Matching, strongest evidence first (`Match.how`):
1. `exact` (1.0) / `lemma` (0.9): a run of the request's content words equals a label or alt label, as written or
   once both are stemmed; longer phrases first, so "dining table" wins over "table" and "keep food fresh" over "keep";
2. `gapped` (0.85 / 0.8): a phrase of two or more words with one other word inside ("keep the milk cold");
3. `comment` (0.5 down to 0.35, +0.05 a further word): left-over words are in the one-line comment of at most four
   terms (alone, a single comment word is only a hint: it decides nothing);
4. `semantic` (the cosine similarity; only with the optional model): a run of left-over words, or the whole request
   when nothing above matched, is near a term's label, alt label or description.
Label matches (1–3) are *strong*. When there are strong matches, they decide what is looked for, and weaker ones
only add detail; otherwise the best weak match does (with any within 0.02 of it).

Roles (`Match.role`):
- `target`: what to look for. A class's instances, or a function's affording objects.
- `narrowed`: a function that a target class affords ("a cup to drink from": look for cups, not every cup, glass and bottle).
- `patient`: what a function is done to (`vm:actsOn`: in "heat the pizza" the pizza is heated, it is not what to
  find), or what is put somewhere ("put the apple in the fridge": go to the fridge).
- `room`: a room category named, where to look.
- `related`: weak evidence that agrees with the targets; `unused`: weak evidence that does not bear on them.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from kb.errors import InvalidInput
from queries.language.lexicon import Lexicon, Phrase
from queries.language.semantic import SemanticIndex
from queries.language.words import LOCATIVES, PARTICLES, PLACING_VERBS, STOPWORDS, Word, words

if TYPE_CHECKING:  # queries.functions stems names with queries.language.words: imported for types only
    from queries.functions import Functions

LEXICAL = frozenset({"exact", "lemma", "gapped"})
"""The strong kinds of match: they decide what is looked for (a cosine is not on the same scale, whatever its value)."""
SPAN_THRESHOLD = 0.6
"""Cosine similarity a run of left-over words needs to a term. all-MiniLM-L6-v2 scores nonsense up to ~0.5 against
the T-box's labels ("flibbertigibbet" 0.47 to teddy bear, "weather nice" 0.56 to heating food), true synonyms 0.6–0.85
("beverage" 0.81 to drinking)."""
SENTENCE_THRESHOLD = 0.6
"""Cosine similarity the whole request needs to a term when no word matched a label ("turn off the lights" reaches
0.54 to changing the channel)."""
TIE = 0.02
COMMENT_SCORES = {1: 0.5, 2: 0.45, 3: 0.4, 4: 0.35}
"""A comment word shared by k terms; words in more comments than this say too little."""
ROLE_ORDER = {"target": 0, "narrowed": 1, "patient": 2, "room": 3, "related": 4, "unused": 5}


@dataclass(frozen=True)
class Match:
    term: str
    kind: str
    """'class', 'function' or 'room'."""
    label: str
    score: float
    how: str
    """'exact', 'lemma', 'gapped', 'comment' or 'semantic'."""
    words: tuple[str, ...]
    """The request's words it covers."""
    positions: tuple[int, ...]
    matched: str
    """The label or alt label it matched, the comment, or (semantic) the text of the term it was nearest to."""
    role: str = "unused"


@dataclass(frozen=True)
class Interpretation:
    text: str
    matches: tuple[Match, ...]
    """Every match, targets first."""
    unmatched: tuple[str, ...]
    """Content words of the request that matched nothing."""
    semantic: bool
    """Whether semantic similarity was used."""

    def with_role(self, *roles: str, kind: str | None = None) -> list[Match]:
        return [m for m in self.matches if m.role in roles and (kind is None or m.kind == kind)]

    @property
    def targets(self) -> list[Match]:
        return self.with_role("target")


class NotUnderstood(InvalidInput):
    """No word of a request names a class, a function or a room; carries the nearest labels."""

    def __init__(self, text: str, unmatched: list[str], nearest: list[str], semantic: bool) -> None:
        said = ", ".join(repr(w) for w in unmatched) if unmatched else "no word that names anything (only function words)"
        hint = f"; nearest labels: {', '.join(nearest)}" if nearest else ""
        how = "labels, alt labels, comments and semantic similarity" if semantic else "labels, alt labels and comments"
        super().__init__(f"not understood: {said} matched no class, function or room by {how}{hint}")
        self.text = text
        self.unmatched = unmatched
        self.nearest = nearest
        self.semantic = semantic


def interpret(text: str, lexicon: Lexicon, functions: Functions, semantic: SemanticIndex | None = None) -> Interpretation:
    """What `text` asks for.

    Raises:
        NotUnderstood: nothing in it matched.
    """
    tokens = words(text)
    content = [w for w in tokens if w.text not in STOPWORDS]
    found = _lexical(content, lexicon)
    consumed = {p for m in found for p in m.positions}
    leftover = [w for w in content if w.position not in consumed and w.text not in PARTICLES]
    found += _comments(leftover, lexicon)
    if semantic is not None:
        for run in _runs(leftover, content):
            found += _semantic(semantic, lexicon, " ".join(w.text for w in run), run, SPAN_THRESHOLD)
    covered = {p for m in found for p in m.positions}
    if semantic is not None and content and not any(m.how in LEXICAL and m.kind != "room" for m in found):
        found += _semantic(semantic, lexicon, text, content, SENTENCE_THRESHOLD)
    unmatched = tuple(w.text for w in content if w.position not in covered and w.text not in PARTICLES)
    best: dict[str, Match] = {}
    for m in found:
        known = best.get(m.term)
        if known is None or (m.score, len(m.words)) > (known.score, len(known.words)):
            best[m.term] = m
    matches = _roles(list(best.values()), tokens, functions)
    if not any(m.role == "target" for m in matches):
        hints = [m.label for m in sorted(matches, key=lambda m: -m.score)]
        raise NotUnderstood(text, [w.text for w in content], list(dict.fromkeys(hints + _nearest(content, lexicon, semantic)))[:5], semantic is not None)
    return Interpretation(text, tuple(matches), unmatched, semantic is not None)


# ------------------------------------------------------------------------------------------------ matching


def _lexical(content: list[Word], lexicon: Lexicon) -> list[Match]:
    found: list[Match] = []
    used: set[int] = set()
    gapped = [(stems, entries) for stems, entries in lexicon.phrases.items() if len(stems) >= 2]
    for length in range(min(lexicon.longest, len(content)), 0, -1):
        for start in range(len(content) - length + 1):
            run = content[start : start + length]
            if any(i in used for i in range(start, start + length)):
                continue
            entries = lexicon.phrases.get(tuple(w.stem for w in run))
            if entries:
                found += _matches(lexicon, entries, run, gap=False)
                used.update(range(start, start + length))
        if length < 2:
            continue
        for stems, entries in gapped:
            if len(stems) != length:
                continue
            for start in range(len(content) - length):
                window = range(start, start + length + 1)
                for skip in window[1:-1]:
                    picked = [i for i in window if i != skip]
                    if any(i in used for i in picked) or tuple(content[i].stem for i in picked) != stems:
                        continue
                    run = [content[i] for i in picked]
                    found += _matches(lexicon, entries, run, gap=True)
                    used.update(picked)
    return found


def _matches(lexicon: Lexicon, entries: tuple[tuple[str, Phrase], ...], run: list[Word], *, gap: bool) -> list[Match]:
    """One match per term of `entries`, by its phrase written as the request writes it when it has one."""
    said = tuple(w.text for w in run)
    by_term: dict[str, Phrase] = {}
    for term, phrase in entries:
        if term not in by_term or (phrase.words == said and by_term[term].words != said):
            by_term[term] = phrase
    return [_match(lexicon, term, phrase, run, gap=gap) for term, phrase in by_term.items()]


def _match(lexicon: Lexicon, term: str, phrase: Phrase, run: list[Word], *, gap: bool) -> Match:
    exact = tuple(w.text for w in run) == phrase.words
    score = (0.85 if exact else 0.8) if gap else (1.0 if exact else 0.9)
    how = "gapped" if gap else "exact" if exact else "lemma"
    t = lexicon.terms[term]
    return Match(term, t.kind, t.label, score, how, tuple(w.text for w in run), tuple(w.position for w in run), phrase.text)


def _comments(leftover: list[Word], lexicon: Lexicon) -> list[Match]:
    """One match per term whose comment holds left-over words: the best single word's score, +0.05 a further word."""
    hits: dict[str, list[tuple[float, Word]]] = {}
    for w in leftover:
        terms = lexicon.comment_index.get(w.stem, frozenset())
        score = COMMENT_SCORES.get(len(terms))
        if score is not None:
            for term in terms:
                hits.setdefault(term, []).append((score, w))
    found = []
    for term, scored in sorted(hits.items()):
        t = lexicon.terms[term]
        ws = sorted({w.position: w for _, w in scored}.values(), key=lambda w: w.position)
        score = min(0.6, max(s for s, _ in scored) + 0.05 * (len(ws) - 1))
        found.append(Match(term, t.kind, t.label, score, "comment", tuple(w.text for w in ws), tuple(w.position for w in ws), t.comment or ""))
    return found


def _runs(leftover: list[Word], content: list[Word]) -> list[list[Word]]:
    """Left-over words in runs that are adjacent among the content words."""
    index = {w.position: i for i, w in enumerate(content)}
    runs: list[list[Word]] = []
    for w in leftover:
        if runs and index[w.position] == index[runs[-1][-1].position] + 1:
            runs[-1].append(w)
        else:
            runs.append([w])
    return runs


def _semantic(index: SemanticIndex, lexicon: Lexicon, text: str, run: list[Word], threshold: float) -> list[Match]:
    nearest = index.nearest(text, n=3)
    if not nearest or nearest[0].score < threshold:
        return []
    top = nearest[0].score
    found = []
    for n in nearest:
        if n.score >= top - TIE:
            t = lexicon.terms[n.term]
            found.append(Match(n.term, t.kind, t.label, round(n.score, 4), "semantic", tuple(w.text for w in run), tuple(w.position for w in run), n.text))
    return found


# ------------------------------------------------------------------------------------------------ roles


def _roles(matches: list[Match], tokens: list[Word], functions: Functions) -> list[Match]:
    strong = [m for m in matches if m.how in LEXICAL]
    pool = [m for m in strong if m.kind != "room"]
    if not pool:
        # One comment word alone is too little to act on ("open the garage door" is not about the bowl, "a round open
        # dish"): a comment decides only with two words of the request in it; a semantic match decides alone.
        weak = sorted((m for m in matches if m.kind != "room" and (m.how == "semantic" or len(m.words) >= 2)), key=lambda m: -m.score)
        pool = [m for m in weak if m.score >= weak[0].score - TIE] if weak else []
    if not pool:  # "go to the kitchen": the room is what is asked for
        pool = [m for m in strong if m.kind == "room"]
    in_pool = {m.term for m in pool}
    wanted = {m.term for m in pool if m.kind == "function"}
    patients, destinations = _placement([m for m in pool if m.kind == "class"], tokens)
    roles: dict[str, str] = {}
    narrowed: set[str] = set()
    for m in pool:
        if m.kind != "class":
            continue
        affords = wanted & set(functions.afforded(m.term))
        if m.term in patients:
            roles[m.term] = "patient"
        elif affords:
            roles[m.term] = "target"
            narrowed |= affords
        elif m.term not in destinations and wanted & functions.acted_on_by(m.term):
            roles[m.term] = "patient"
        else:
            roles[m.term] = "target"
    for f in wanted:
        roles[f] = "narrowed" if f in narrowed else "target"
    for m in pool:
        if m.kind == "room":
            roles[m.term] = "target"
    target_classes = {t for t, r in roles.items() if r == "target" and t not in wanted}
    target_functions = {t for t, r in roles.items() if r in ("target", "narrowed") and t in wanted}
    for m in matches:
        if m.term in in_pool:
            continue
        if m.kind == "room":
            roles[m.term] = "room" if m.how in LEXICAL else "unused"
        elif m.kind == "function" and any(m.term in functions.afforded(c) for c in target_classes):
            roles[m.term] = "related"
        elif m.kind == "class" and set(functions.afforded(m.term)) & target_functions:
            roles[m.term] = "related"
        elif m.kind == "class" and functions.acted_on_by(m.term) & target_functions:
            roles[m.term] = "patient"
        else:
            roles[m.term] = "unused"
    placed = [replace(m, role=roles[m.term]) for m in matches]
    return sorted(placed, key=lambda m: (ROLE_ORDER[m.role], -m.score, -len(m.words), min(m.positions, default=0), m.term))


def _placement(classes: list[Match], tokens: list[Word]) -> tuple[set[str], set[str]]:
    """In "put the apple in the fridge": the things put (patients) and where they go (destinations)."""
    verbs = [w.position for w in tokens if w.text in PLACING_VERBS]
    if not verbs or len(classes) < 2:
        return set(), set()
    places = [w.position for w in tokens if w.text in LOCATIVES and w.position > verbs[0]]
    if not places:
        return set(), set()
    after = {m.term for m in classes if min(m.positions) > places[0]}
    before = {m.term for m in classes if verbs[0] < max(m.positions) < places[0]}
    return (before, after) if before and after else (set(), set())


def _nearest(content: list[Word], lexicon: Lexicon, semantic: SemanticIndex | None) -> list[str]:
    labels = lexicon.label_texts
    nearest: list[str] = []
    for w in content:
        if len(w.text) >= 3:
            nearest += [labels[m] for m in difflib.get_close_matches(w.text, list(labels), n=3, cutoff=0.6)]
    if semantic is not None and content:
        nearest += [lexicon.terms[n.term].label for n in semantic.nearest(" ".join(w.text for w in content), n=3)]
    return list(dict.fromkeys(nearest))[:5]
