"""A task in words on one map: "bring me something to drink from" -> what it means, a plan, and the candidates.

The request is interpreted (`queries.language.interpret`) into target classes, functions and rooms; the targets are
looked for as the object finder looks for them (`find_object` for a class, `find_for` for a function), room
categories named narrow the candidates to rooms of that category, and the answer's plan says what to find, where the
robot should go (the best candidate, else the nearest likely place from the priors) and, when the request asked for
it, that the object is to be brought back. The text never reaches SPARQL: words are matched in Python against the
T-box's labels, and only class and function IRIs taken from the T-box are bound into queries.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from kb.errors import InvalidInput
from kb.ontology import Vocabulary
from kb.store import KnowledgeBase
from queries.evidence import DEFAULT_INDEPENDENCE, DEFAULT_MISS_PENALTY
from queries.explain import Trace
from queries.find_object import XY, Candidate, Place, find_object
from queries.functions import FindForResult, Function, Functions, Link, candidate_order, find_for_iri, load_functions, place_order
from queries.language.interpret import Interpretation, Match, interpret
from queries.language.lexicon import Lexicon, load_lexicon
from queries.language.semantic import SemanticIndex
from queries.language.words import tokens
from queries.map_facts import require_map, robot_state
from queries.navigation import Navigator
from queries.room_categories import class_ancestors, read_room_categories

BRING_VERBS = frozenset({"bring", "fetch", "get", "grab", "give", "hand", "pass", "deliver"})
MAX_TARGETS = 8
"""At most this many targets are looked for (the best first): a request naming more is a list, not a task."""


@dataclass(frozen=True)
class AskCandidate:
    candidate: Candidate
    target: str
    """The target term (a class or function IRI) it answers."""
    target_label: str
    chain: tuple[Link, ...]
    """instance → class (→ superclasses) (→ function): why it answers the target."""


@dataclass(frozen=True)
class AskPlace:
    place: Place
    target: str
    target_label: str
    for_label: str
    """The class whose priors give the place (or the room category asked for)."""


@dataclass(frozen=True)
class Step:
    action: str
    """'find', 'go_to', 'bring' or 'report'."""
    detail: dict[str, Any]


@dataclass
class AskResult:
    text: str
    interpretation: Interpretation
    robot: str | None
    start: XY
    via: str
    candidates: list[AskCandidate]
    places: list[AskPlace]
    plan: list[Step]
    looked_for: list[str] = field(default_factory=list)
    """Labels of the classes whose objects were looked for."""
    miss_penalty: float = DEFAULT_MISS_PENALTY
    notes: list[str] = field(default_factory=list)
    """What the answer could not do as asked (a room category no room of the map is known to be)."""
    trace: Trace = field(default_factory=Trace)


def ask(
    kb: KnowledgeBase,
    vocabulary: Vocabulary,
    map_id: str,
    text: str,
    *,
    robot: str | None = None,
    start: XY | None = None,
    limit: int = 5,
    min_detections: int | None = None,
    min_score: float = 0.0,
    miss_penalty: float = DEFAULT_MISS_PENALTY,
    independence: float = DEFAULT_INDEPENDENCE,
    robot_radius: float | None = None,
    room_vocabulary: Vocabulary | None = None,
    semantic: SemanticIndex | None = None,
    lexicon: Lexicon | None = None,
    functions: Functions | None = None,
    audit: bool = False,
) -> AskResult:
    """Interpret `text` and answer it on map `map_id`, from `robot` or `start`.

    Raises:
        NotUnderstood: no word of the text names a class, a function or a room (with the nearest labels).
        InvalidInput: what `find_object` refuses (neither or both of robot and start, a bad limit, …).
        NotFound: no such map or robot.
    """
    if (robot is None) == (start is None):
        raise InvalidInput("give exactly one of 'robot' (a robot's name) or 'from' (a point {x, y})")
    trace = Trace()
    lexicon = lexicon or load_lexicon(kb, trace)
    functions = functions or load_functions(kb, trace)
    meaning = interpret(text, lexicon, functions, semantic)
    iris = require_map(kb, map_id, trace)
    begin = robot_state(kb, iris, trace, robot).position if robot is not None else start
    assert begin is not None
    options: dict[str, Any] = dict(
        robot=robot, start=start, limit=limit, min_detections=min_detections, min_score=min_score, miss_penalty=miss_penalty,
        independence=independence, robot_radius=robot_radius, room_vocabulary=room_vocabulary, audit=audit,
    )
    rooms_wanted = [m.term for m in meaning.with_role("room")]
    room_targets = [m for m in meaning.targets[:MAX_TARGETS] if m.kind == "room"]
    allowed_rooms = _rooms_of(kb, iris, trace, rooms_wanted) if rooms_wanted else None
    notes: list[str] = []
    if allowed_rooms is not None and not allowed_rooms:
        named = " or ".join(m.label for m in meaning.with_role("room"))
        notes.append(f"no room of map {map_id!r} is known to be a {named} (room categories come from the layout or from reasoning): candidates in every room are given.")
        allowed_rooms = None
    if allowed_rooms is not None:
        options["limit"] = 1000  # the rooms are filtered afterwards: rank every candidate, then keep `limit`
    found: dict[str, AskCandidate] = {}
    elsewhere: set[str] = set()
    places: list[AskPlace] = []
    looked_for: list[str] = []
    via, penalty = "straight-line", miss_penalty
    served = meaning.with_role("narrowed")
    targets = meaning.targets[:MAX_TARGETS]
    if len(meaning.targets) > MAX_TARGETS:
        notes.append(f"the request names {len(meaning.targets)} things to look for; only the first {MAX_TARGETS} were looked for.")
    for target in targets:
        if target.kind == "function":
            result: FindForResult = find_for_iri(kb, vocabulary, functions, map_id, target.term, trace=trace, **options)
            looked_for += [vocabulary.label(c) for c in result.classes]
            via, penalty = result.via, result.miss_penalty
            for fc in result.candidates:
                _keep(found, AskCandidate(fc.candidate, target.term, target.label, fc.chain), allowed_rooms, elsewhere)
            places += [AskPlace(p.place, target.term, target.label, p.for_label) for p in result.places]
        elif target.kind == "class":
            finding = find_object(kb, vocabulary, map_id, vocabulary.label(target.term), **options)
            trace.entries.extend(finding.trace.entries)
            looked_for.append(vocabulary.label(target.term))
            via, penalty = finding.via, finding.miss_penalty
            afforded = functions.afforded(target.term)
            function = next((functions.by_iri[m.term] for m in served if m.term in afforded), None)
            for c in finding.candidates:
                chain = _class_chain(functions, vocabulary, c, target.term, function, afforded)
                _keep(found, AskCandidate(c, target.term, target.label, chain), allowed_rooms, elsewhere)
            places += [AskPlace(p, target.term, target.label, target.label) for p in finding.places]
    if room_targets:
        navigator = Navigator.load(kb, iris, trace, robot_radius)
        places += _room_places(kb, iris, trace, navigator, begin, room_targets)
        if via == "straight-line":
            via = navigator.via
    candidates = sorted(found.values(), key=lambda a: candidate_order(a.candidate))[:limit]
    if candidates:
        places = []
    else:
        if allowed_rooms is not None:
            places = [p for p in places if p.place.room in allowed_rooms]
        places = _dedupe_places(places)[:limit]
    plan = _plan(meaning, robot, candidates, places, looked_for, len(elsewhere - set(found)))
    if room_targets and not places and not candidates:
        notes.append(f"no room of map {map_id!r} is known to be a {' or '.join(m.label for m in room_targets)} (room categories come from the layout or from reasoning).")
    return AskResult(text, meaning, robot, begin, via, candidates, places, plan, looked_for, penalty, notes, trace)


def _keep(found: dict[str, AskCandidate], candidate: AskCandidate, allowed_rooms: set[str] | None, elsewhere: set[str]) -> None:
    if allowed_rooms is not None and candidate.candidate.object.room not in allowed_rooms:
        elsewhere.add(candidate.candidate.object.iri)
        return
    known = found.get(candidate.candidate.object.iri)
    if known is None or len(candidate.chain) < len(known.chain):
        found[candidate.candidate.object.iri] = candidate


def _class_chain(
    functions: Functions, vocabulary: Vocabulary, c: Candidate, target: str, function: Function | None, afforded: dict[str, str]
) -> tuple[Link, ...]:
    """instance → its class → … → the target class; on to the function it serves when the request named one."""
    o = c.object
    top = afforded[function.iri] if function is not None else target
    steps = functions.path(o.class_iri, top) or functions.path(o.class_iri, target) or (o.class_iri,)
    links = [Link(o.iri, f"{o.category} {o.id}", "instance"), Link(steps[0], vocabulary.label(steps[0]), "rdf:type")]
    links += [Link(s, vocabulary.label(s), "rdfs:subClassOf") for s in steps[1:]]
    if function is not None:
        links.append(Link(function.iri, function.label, "vm:affords"))
    return tuple(links)


def _rooms_of(kb: KnowledgeBase, iris, trace: Trace, categories: list[str]) -> set[str]:  # type: ignore[no-untyped-def]
    """The map's rooms (by id) of any of the categories (or a subclass: a master room is a bedroom)."""
    ancestors = class_ancestors(kb)
    return {room for room, known in read_room_categories(kb, iris, trace).items() if any(known.is_a(c, ancestors) for c in categories)}


def _room_places(kb: KnowledgeBase, iris, trace: Trace, navigator: Navigator, start: XY, targets: list[Match]) -> list[AskPlace]:  # type: ignore[no-untyped-def]
    """For "go to the kitchen": the map's rooms of that category, as places to go."""
    out: list[AskPlace] = []
    ancestors = class_ancestors(kb)
    categories = read_room_categories(kb, iris, trace)
    rooms: list[tuple[str, str, XY, float, Match]] = []
    for target in targets:
        for room_id, known in sorted(categories.items()):
            if room_id in navigator.rooms.rooms and known.is_a(target.term, ancestors):
                best = known.best(ancestors)
                rooms.append((room_id, target.term, navigator.rooms.representative_point(room_id), best[1] if best else 1.0, target))
    lengths = navigator.lengths(start, [(xy, room_id) for room_id, _, xy, _, _ in rooms], start_room=navigator.room_of(start))
    for (room_id, category, xy, likelihood, target), length in zip(rooms, lengths):
        place = Place(kind="room", category=target.label, class_iri=category, room=room_id, position=xy, likelihood=likelihood,
                      distance=math.dist(start, xy), path_length=length)
        out.append(AskPlace(place, target.term, target.label, target.label))
    return out


def _dedupe_places(places: list[AskPlace]) -> list[AskPlace]:
    seen: dict[tuple[str, str | None, int | None, str], AskPlace] = {}
    for p in places:
        key = (p.place.kind, p.place.room, None if p.place.surface is None else p.place.surface.id, p.place.class_iri)
        if key not in seen or p.place.likelihood > seen[key].place.likelihood:
            seen[key] = p
    return sorted(seen.values(), key=lambda p: place_order(p.place))


def _plan(
    meaning: Interpretation, robot: str | None, candidates: list[AskCandidate], places: list[AskPlace], looked_for: list[str], elsewhere: int
) -> list[Step]:
    targets = meaning.targets[:MAX_TARGETS]
    steps = [
        Step(
            "find",
            {
                "what": [m.label for m in targets],
                "classes": list(dict.fromkeys(looked_for)),
                "acting_on": [m.label for m in meaning.with_role("patient")],
                "in_rooms": [m.label for m in meaning.with_role("room")],
            },
        )
    ]
    if candidates:
        best = candidates[0]
        o = best.candidate.object
        steps.append(
            Step(
                "go_to",
                {
                    "robot": robot,
                    "target": {"id": o.id, "category": o.category, "room": o.room, "position": {"x": o.box.x, "y": o.box.y}},
                    "path_length": best.candidate.path_length,
                    "because": f"the {o.category} {o.id} is the cheapest candidate for {best.target_label} to reach",
                },
            )
        )
        if any(t in BRING_VERBS for t in tokens(meaning.text)) and any(m.kind in ("class", "function") for m in targets):
            steps.append(Step("bring", {"robot": robot, "target": {"id": o.id, "category": o.category}, "to": "the requester"}))
    elif places:
        p = places[0].place
        what = "room" if p.kind == "room" and places[0].target == p.class_iri else f"likely place for {places[0].for_label}"
        steps.append(
            Step(
                "go_to",
                {
                    "robot": robot,
                    "target": {"kind": p.kind, "category": p.category, "room": p.room, "position": {"x": p.position[0], "y": p.position[1]}},
                    "path_length": p.path_length,
                    "because": f"the nearest {what} ({p.category})" + ("" if what == "room" else ", from the priors: none is known in the map"),
                },
            )
        )
    elif elsewhere:
        rooms = " or ".join(m.label for m in meaning.with_role("room"))
        what = " or ".join(m.label for m in targets)
        steps.append(Step("report", {"message": f"no {what} is known in a {rooms}; {elsewhere} known in other rooms", "elsewhere": elsewhere}))
    else:
        steps.append(Step("report", {"message": f"no {' or '.join(m.label for m in targets)} is known in the map, and the priors give no place for it here"}))
    return steps
