"""What things are for: the functions of the T-box (`ontologies/functions.ttl`) and the objects that afford them.

A class affords a function when it is stated a subclass of a hasValue restriction on `vm:affords`; its subclasses
afford it too. `find_for` answers "what can I heat food with" from that class hierarchy in the T-box (so it never
waits for reasoning): for each class that affords the function it runs the object finder (`find_object`, which
takes subclasses in), merges the candidates in the finder's own order (expected cost, unreachable last) and gives
each the reasoning chain instance → class → superclass → function, the chain by which OWL 2 RL (cax-sco, cls-hv1)
puts `?object vm:affords ?function` into the map's inferred graph. When no instance is known, the likely places
are those the priors give for each class that affords the function.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from functools import lru_cache

from kb.errors import InvalidInput
from kb.ontology import Vocabulary, normalise_label
from kb.store import KnowledgeBase
from queries.evidence import DEFAULT_INDEPENDENCE, DEFAULT_MISS_PENALTY
from queries.explain import Trace
from queries.find_object import XY, Candidate, FindResult, Place, find_object
from queries.language.words import content_words, stem

AFFORDS = "https://w3id.org/vimantic/ontology#affords"


@dataclass(frozen=True)
class Function:
    """One function of the T-box."""

    iri: str
    label: str
    alt_labels: tuple[str, ...]
    comment: str | None
    afforded_by: tuple[str, ...]
    """The classes stated to afford it (their subclasses afford it too)."""
    acts_on: tuple[str, ...]
    """The classes of things it is done to."""


@dataclass(frozen=True)
class Functions:
    """The functions of a T-box, and the named class hierarchy under vm:Object that carries them to instances."""

    by_iri: dict[str, Function]
    parents: dict[str, frozenset[str]]
    """Each object class's stated named superclasses."""

    def resolve(self, name: str) -> str | None:
        """The function a label or alt label names, in any inflection ("heat food", "heated food"), or None.

        >>> kb = KnowledgeBase.open(None)
        >>> load_functions(kb).resolve("Keep food fresh")
        'https://w3id.org/vimantic/ontology#KeepingFoodFresh'
        >>> kb.close()
        """
        key = normalise_label(name)
        stems = _stems(name)
        for function in self.by_iri.values():
            if any(normalise_label(label) == key for label in (function.label, *function.alt_labels)):
                return function.iri
        for function in self.by_iri.values():
            if stems and any(_stems(label) == stems for label in (function.label, *function.alt_labels)):
                return function.iri
        return None

    def suggest(self, name: str, n: int = 5) -> list[str]:
        """The function labels closest in spelling to an unknown name."""
        names = {normalise_label(label): f.label for f in self.by_iri.values() for label in (f.label, *f.alt_labels)}
        return list(dict.fromkeys(names[m] for m in difflib.get_close_matches(normalise_label(name), list(names), n=n * 2, cutoff=0.5)))[:n]

    def ancestors(self, class_iri: str) -> frozenset[str]:
        """The class and all its named superclasses under vm:Object."""
        seen, frontier = {class_iri}, [class_iri]
        while frontier:
            for parent in self.parents.get(frontier.pop(), ()):
                if parent not in seen:
                    seen.add(parent)
                    frontier.append(parent)
        return frozenset(seen)

    def path(self, class_iri: str, ancestor: str) -> tuple[str, ...] | None:
        """The shortest chain of stated subclass steps from a class up to an ancestor (both included), or None."""
        paths = {class_iri: (class_iri,)}
        frontier = [class_iri]
        while frontier:
            nxt = []
            for c in frontier:
                if c == ancestor:
                    return paths[c]
                for parent in sorted(self.parents.get(c, ())):
                    if parent not in paths:
                        paths[parent] = (*paths[c], parent)
                        nxt.append(parent)
            frontier = nxt
        return None

    def afforded(self, class_iri: str) -> dict[str, str]:
        """The functions a class affords, each with the (most specific) class the restriction is on."""
        found: dict[str, tuple[int, str]] = {}
        for function in self.by_iri.values():
            for via in function.afforded_by:
                chain = self.path(class_iri, via)
                if chain is not None and (function.iri not in found or len(chain) < found[function.iri][0]):
                    found[function.iri] = (len(chain), via)
        return {f: via for f, (_, via) in found.items()}

    def acted_on_by(self, class_iri: str) -> set[str]:
        """The functions done to things of a class (its class or a superclass is what they act on)."""
        ancestors = self.ancestors(class_iri)
        return {f.iri for f in self.by_iri.values() if ancestors & set(f.acts_on)}


def load_functions(kb: KnowledgeBase, trace: Trace | None = None) -> Functions:
    """Read the functions, what affords them and what they act on, and the object class hierarchy from the T-box."""
    trace = trace or Trace()
    texts = tuple((str(r["term"]), str(r["kind"]), str(r["text"])) for r in trace.select(kb, "queries", "function_texts", {}))
    relations = tuple((str(r["function"]), str(r["relation"]), str(r["class"])) for r in trace.select(kb, "queries", "affordances", {}))
    parents = tuple((str(r["class"]), str(r["parent"])) for r in trace.select(kb, "queries", "class_parents", {}))
    return _functions(texts, relations, parents)


@lru_cache(maxsize=8)
def _functions(
    text_rows: tuple[tuple[str, str, str], ...], relation_rows: tuple[tuple[str, str, str], ...], parent_rows: tuple[tuple[str, str], ...]
) -> Functions:
    """The functions built from the rows of the three queries (kept for the same rows: the T-box changes only at start-up)."""
    texts: dict[str, dict[str, list[str]]] = {}
    for term, kind, text in text_rows:
        texts.setdefault(term, {}).setdefault(kind, []).append(text)
    relations: dict[tuple[str, str], list[str]] = {}
    for function, relation, class_iri in relation_rows:
        relations.setdefault((function, relation), []).append(class_iri)
    parents: dict[str, set[str]] = {}
    for class_iri, parent in parent_rows:
        parents.setdefault(class_iri, set()).add(parent)
    functions = {}
    for iri, kinds in sorted(texts.items()):
        labels = kinds.get("label") or [iri.rsplit("#", 1)[-1]]
        functions[iri] = Function(
            iri=iri,
            label=sorted(labels)[0],
            alt_labels=tuple(sorted(kinds.get("altLabel", []))),
            comment=(kinds.get("comment") or [None])[0],
            afforded_by=tuple(relations.get((iri, "affordedBy"), [])),
            acts_on=tuple(relations.get((iri, "actsOn"), [])),
        )
    return Functions(functions, {c: frozenset(ps) for c, ps in parents.items()})


# ----------------------------------------------------------------------------------------------- find-for


@dataclass(frozen=True)
class Link:
    """One step of a reasoning chain: a term and the statement that leads to it from the step before."""

    term: str
    label: str
    relation: str
    """'instance' (the first step), 'rdf:type', 'rdfs:subClassOf' or 'vm:affords'."""


@dataclass(frozen=True)
class FunctionCandidate:
    candidate: Candidate
    function: str
    chain: tuple[Link, ...]

    @property
    def explanation(self) -> str:
        """The chain in words, with the OWL 2 RL rules that draw the conclusion."""
        o = self.chain[0]
        classes = [link for link in self.chain[1:] if link.relation != "vm:affords"]
        steps = [f"{o.label} is {article(classes[0].label)} (rdf:type)"]
        steps += [f"{article(a.label)} is {article(b.label)} (rdfs:subClassOf)" for a, b in zip(classes, classes[1:])]
        steps.append(f"{article(classes[-1].label)} affords {self.chain[-1].label} (owl:hasValue restriction on vm:affords)")
        return "; ".join(steps) + f"; so {o.label} affords {self.chain[-1].label} (OWL 2 RL cax-sco, cls-hv1)"


@dataclass(frozen=True)
class FunctionPlace:
    """A likely place for an object that affords the function, from the priors of the class it is for."""

    place: Place
    for_class: str
    for_label: str


@dataclass(frozen=True)
class FindForResult:
    function: str
    function_iri: str
    classes: tuple[str, ...]
    """The classes stated to afford the function, whose objects (subclasses included) were looked for."""
    start: XY
    robot: str | None
    candidates: list[FunctionCandidate]
    places: list[FunctionPlace] = field(default_factory=list)
    via: str = "straight-line"
    miss_penalty: float = DEFAULT_MISS_PENALTY
    trace: Trace = field(default_factory=Trace)


def resolve_function(functions: Functions, name: str) -> str:
    """The function IRI a name gives, or InvalidInput with the nearest function labels."""
    iri = functions.resolve(name)
    if iri is None:
        hint = ", ".join(functions.suggest(name)) or ", ".join(sorted(f.label for f in functions.by_iri.values())[:8]) + ", …"
        raise InvalidInput(f"unknown function {name!r}; did you mean: {hint}")
    return iri


def find_for(
    kb: KnowledgeBase,
    vocabulary: Vocabulary,
    map_id: str,
    function: str,
    *,
    robot: str | None = None,
    start: XY | None = None,
    limit: int = 5,
    min_detections: int | None = None,
    min_score: float = 0.0,
    room: str | None = None,
    miss_penalty: float = DEFAULT_MISS_PENALTY,
    independence: float = DEFAULT_INDEPENDENCE,
    robot_radius: float | None = None,
    room_vocabulary: Vocabulary | None = None,
    functions: Functions | None = None,
    audit: bool = False,
) -> FindForResult:
    """The objects that afford `function` (a label or alt label), ranked as `find_object` ranks; likely places when none is known.

    `audit`: as in `find_object` (the trace's queries re-run to the same rows).

    Raises:
        InvalidInput: an unknown function, or what `find_object` refuses (neither or both of robot and start, …).
        NotFound: no such map, robot or room.
    """
    trace = Trace()
    functions = functions or load_functions(kb, trace)
    iri = resolve_function(functions, function)
    return find_for_iri(
        kb, vocabulary, functions, map_id, iri, trace=trace, robot=robot, start=start, limit=limit, min_detections=min_detections,
        min_score=min_score, room=room, miss_penalty=miss_penalty, independence=independence, robot_radius=robot_radius,
        room_vocabulary=room_vocabulary, audit=audit,
    )


def find_for_iri(
    kb: KnowledgeBase,
    vocabulary: Vocabulary,
    functions: Functions,
    map_id: str,
    function_iri: str,
    *,
    trace: Trace | None = None,
    classes: tuple[str, ...] | None = None,
    **options,  # type: ignore[no-untyped-def]
) -> FindForResult:
    """`find_for` for a known function IRI; `classes` narrows the classes looked for (default: all that afford it)."""
    trace = trace or Trace()
    function = functions.by_iri[function_iri]
    looked_for = classes if classes is not None else function.afforded_by
    results: list[tuple[str, FindResult]] = []
    for via in looked_for:
        result = find_object(kb, vocabulary, map_id, vocabulary.label(via), **options)
        trace.entries.extend(result.trace.entries)
        results.append((via, result))
    if not results:
        # A function nothing affords (none in vimantic's T-box): still check the map, the robot and the start point.
        probe = find_object(kb, vocabulary, map_id, "object", **{**options, "limit": 1})
        return FindForResult(function.label, function_iri, (), probe.start, probe.robot, [], [], probe.via, probe.miss_penalty, trace)
    limit = int(options.get("limit", 5))
    chosen: dict[str, FunctionCandidate] = {}
    for via, result in results:
        for candidate in result.candidates:
            chain = _chain(functions, vocabulary, candidate, via, function)
            known = chosen.get(candidate.object.iri)
            if known is None or len(chain) < len(known.chain):
                chosen[candidate.object.iri] = FunctionCandidate(candidate, function_iri, chain)
    candidates = sorted(chosen.values(), key=lambda c: candidate_order(c.candidate))[:limit]
    places: list[FunctionPlace] = []
    if not candidates:
        seen: dict[tuple[str, str | None, int | None, str], FunctionPlace] = {}
        for via, result in results:
            for place in result.places:
                key = (place.kind, place.room, None if place.surface is None else place.surface.id, place.class_iri)
                if key not in seen or place.likelihood > seen[key].place.likelihood:
                    seen[key] = FunctionPlace(place, via, vocabulary.label(via))
        places = sorted(seen.values(), key=lambda p: place_order(p.place))[:limit]
    first = results[0][1]
    return FindForResult(function.label, function_iri, tuple(looked_for), first.start, first.robot, candidates, places, first.via, first.miss_penalty, trace)


def _chain(functions: Functions, vocabulary: Vocabulary, candidate: Candidate, via: str, function: Function) -> tuple[Link, ...]:
    o = candidate.object
    steps = functions.path(o.class_iri, via) or (o.class_iri, via)
    links = [Link(o.iri, f"{o.category} {o.id}", "instance"), Link(steps[0], vocabulary.label(steps[0]), "rdf:type")]
    links += [Link(c, vocabulary.label(c), "rdfs:subClassOf") for c in steps[1:]]
    links.append(Link(function.iri, function.label, "vm:affords"))
    return tuple(links)


def candidate_order(c: Candidate) -> tuple[int, float, int]:
    """find_object's order: reachable first by expected cost, then unreachable ones by straight-line distance."""
    if c.path_length is None or c.expected_cost is None:
        return (1, c.distance, c.object.id)
    return (0, c.expected_cost, c.object.id)


def place_order(p: Place) -> tuple[bool, float, float, str, str]:
    """find_object's order of likely places: nearest by path first, then the likelier."""
    return (p.path_length is None, p.path_length if p.path_length is not None else p.distance, -p.likelihood, p.kind, p.room or "")


def article(label: str) -> str:
    """'an oven', 'a cup'."""
    return f"{'an' if label[:1].lower() in 'aeiou' else 'a'} {label}"


def _stems(text: str) -> tuple[str, ...]:
    return tuple(w.stem for w in content_words(text)) or tuple(stem(t) for t in normalise_label(text).split())
