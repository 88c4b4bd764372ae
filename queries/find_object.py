"""Find an object: the instances of a category ranked by expected cost from a robot or a point, else likely places.

Ranking (see `queries.evidence`): each candidate's path length L over the map's navigation model (its occupancy grid,
else its rooms and doors, else straight lines) and the chance P that it is real give E[cost] = L + (1 − P)·penalty;
candidates come cheapest first, unreachable ones last. Only objects shown in the map (`vm:shown`) are candidates
unless `min_detections` says otherwise. Paths are measured lazily: the straight-line distance bounds each cost from
below, so once `limit` candidates have exact costs no larger than every remaining bound, the rest are not measured.

When no instance is known, the answer lists *likely places* from the priors (`ontologies/priors.ttl`), nearest
first by path: the objects of the classes it is typically on (`vm:SurfacePrior`: dining tables, counters …) shown in
the map, and the rooms whose category it is typically found in (`vm:RoomPrior`), each room weighted by
Σ_c P(c | room) · P(c | class) over its category distribution (`queries.room_categories`).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field

from pyoxigraph import Literal, NamedNode

from kb import vocabulary as v
from kb.errors import InvalidInput, NotFound
from kb.ontology import Vocabulary, load_vocabulary
from kb.store import KnowledgeBase
from queries.evidence import DEFAULT_INDEPENDENCE, DEFAULT_MISS_PENALTY, belief, expected_cost, lower_bound
from queries.explain import Trace
from queries.map_facts import read_objects, require_map, robot_state
from queries.navigation import Navigator
from queries.kept_objects import kept_objects
from queries.objects import ObjectView, object_view, resolve_category, shown_bindings, shown_filter
from queries.room_categories import class_ancestors, read_room_categories

XY = tuple[float, float]


@dataclass(frozen=True)
class Candidate:
    object: ObjectView
    distance: float
    """Straight-line distance in the plane from the start point, metres."""
    path_length: float | None
    """Length of the path from the start (None: unreachable)."""
    p_real: float
    expected_cost: float | None


@dataclass(frozen=True)
class Place:
    """A likely place for an object of which no instance is known."""

    kind: str
    """'surface' (an object it is typically on) or 'room' (a room of a category it is typically found in)."""
    category: str
    """The surface's class label, or the room's category label."""
    class_iri: str
    room: str | None
    position: XY
    likelihood: float
    distance: float
    path_length: float | None
    surface: ObjectView | None = None


@dataclass(frozen=True)
class FindResult:
    category: str
    class_iri: str
    start: XY
    robot: str | None
    candidates: list[Candidate]
    places: list[Place] = field(default_factory=list)
    via: str = "straight-line"
    miss_penalty: float = DEFAULT_MISS_PENALTY
    trace: Trace = field(default_factory=Trace)


def find_object(
    kb: KnowledgeBase,
    vocabulary: Vocabulary,
    map_id: str,
    category: str,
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
    audit: bool = False,
) -> FindResult:
    """The objects of `category`, cheapest to reach first from `start` or `robot`; likely places when there is none.

    The objects' properties come from what earlier questions read while the writer has not changed them
    (`queries.kept_objects`); with `audit`, from one run of `closest_objects.rq`, so that the trace holds a query whose
    re-run with its recorded bindings gives the same rows (what `explain` shows).

    Raises:
        InvalidInput: neither or both of robot and start, an unknown category, a bad limit or penalty.
        NotFound: no such map, robot or room.
    """
    if (robot is None) == (start is None):
        raise InvalidInput("give exactly one of 'robot' (a robot's name) or 'from' (a point {x, y})")
    if not 1 <= limit <= 1000:
        raise InvalidInput(f"limit must be between 1 and 1000, got {limit}")
    if not (0.0 <= miss_penalty <= 1e6 and 0.0 <= independence <= 1.0):
        raise InvalidInput(f"miss_penalty must be 0..1e6 m and independence 0..1, got {miss_penalty} and {independence}")
    class_iri = resolve_category(vocabulary, category)
    trace = Trace()
    iris = require_map(kb, map_id, trace)
    if start is None:
        start = robot_state(kb, iris, trace, robot).position  # type: ignore[arg-type]
    assert start is not None
    if not all(math.isfinite(c) for c in start):
        raise InvalidInput(f"the start point must be finite numbers, got {start}")
    start = (float(start[0]), float(start[1]))
    navigator = Navigator.load(kb, iris, trace, robot_radius, audit=audit)
    if room is not None and room not in navigator.rooms.rooms:
        raise NotFound(f"map {map_id!r} has no room {room!r}")
    if audit:
        bindings = {
            "graph": NamedNode(iris.graph), "class": NamedNode(class_iri), "minScore": Literal(float(min_score)),
            **shown_bindings(min_detections), "px": Literal(start[0]), "py": Literal(start[1]),
        }
        rows = trace.select(kb, "queries", "closest_objects", bindings)
    else:
        passes = shown_filter(min_detections, min_score)
        rows = [r for r in kept_objects(kb).rows(kb, iris, trace, class_iri) if passes(r)]
    views = [object_view(iris, vocabulary, r) for r in rows]
    if room is not None:
        views = [o for o in views if o.room == room]
    candidates = _rank(navigator, start, views, limit, miss_penalty, independence)
    places: list[Place] = []
    if not views:
        rooms_vocabulary = room_vocabulary or load_vocabulary(kb, v.ROOM)
        places = _likely_places(kb, iris, trace, vocabulary, rooms_vocabulary, navigator, class_iri, start, min_detections, room, limit)
    return FindResult(vocabulary.label(class_iri), class_iri, start, robot, candidates, places, navigator.via, miss_penalty, trace)


def _rank(navigator: Navigator, start: XY, views: list[ObjectView], limit: int, penalty: float, independence: float) -> list[Candidate]:
    start_room = navigator.room_of(start)
    beliefs = [belief(o.score, o.detections, o.existence, independence) for o in views]
    straight = [math.dist(start, (o.box.x, o.box.y)) for o in views]
    lengths: dict[int, float | None] = {}
    if navigator.via != "grid":
        # One Dijkstra run over the room graph measures every candidate.
        measured = navigator.lengths(start, [((o.box.x, o.box.y), o.room) for o in views], start_room=start_room)
        lengths = dict(enumerate(measured))
        order = sorted(range(len(views)), key=lambda i: _cost_key(lengths[i], beliefs[i], penalty, straight[i], views[i].id))
        return [_candidate(views[i], straight[i], lengths[i], beliefs[i], penalty) for i in order[:limit]]
    # On a grid each path is an A* run: measure in order of the lower bound, stop when nothing left can win.
    heap = [(lower_bound(straight[i], beliefs[i], penalty), 0, views[i].id, i) for i in range(len(views))]
    heapq.heapify(heap)
    chosen: list[int] = []
    unreachable: list[int] = []
    while heap and len(chosen) < limit:
        _, exact, _, i = heapq.heappop(heap)
        if exact:
            chosen.append(i)
            continue
        length = navigator.length(start, (views[i].box.x, views[i].box.y), start_room=start_room, goal_room=views[i].room)
        lengths[i] = length
        if length is None:
            unreachable.append(i)
        else:
            heapq.heappush(heap, (expected_cost(length, beliefs[i], penalty), 1, views[i].id, i))
    chosen += sorted(unreachable, key=lambda i: (straight[i], views[i].id))[: limit - len(chosen)]
    return [_candidate(views[i], straight[i], lengths[i], beliefs[i], penalty) for i in chosen]


def _cost_key(length: float | None, p: float, penalty: float, straight: float, number: int) -> tuple[int, float, int]:
    if length is None:
        return (1, straight, number)
    return (0, expected_cost(length, p, penalty), number)


def _candidate(view: ObjectView, straight: float, length: float | None, p: float, penalty: float) -> Candidate:
    cost = None if length is None else expected_cost(length, p, penalty)
    return Candidate(view, straight, length, p, cost)


def _likely_places(
    kb: KnowledgeBase,
    iris,  # type: ignore[no-untyped-def]
    trace: Trace,
    vocabulary: Vocabulary,
    room_vocabulary: Vocabulary,
    navigator: Navigator,
    class_iri: str,
    start: XY,
    min_detections: int | None,
    room: str | None,
    limit: int,
) -> list[Place]:
    places: list[tuple[str, str, str, str | None, XY, float, ObjectView | None]] = []
    for prior in trace.select(kb, "queries", "surface_priors", {"class": NamedNode(class_iri)}):
        surface_class, likelihood = str(prior["surface"]), float(prior["likelihood"])
        for surface in read_objects(kb, iris, vocabulary, trace, surface_class, min_detections=min_detections):
            if room is None or surface.room == room:
                places.append(("surface", surface.category, surface.class_iri, surface.room, (surface.box.x, surface.box.y), likelihood, surface))
    room_priors = {str(p["category"]): float(p["likelihood"]) for p in trace.select(kb, "queries", "room_priors", {"class": NamedNode(class_iri)})}
    if room_priors:
        ancestors = class_ancestors(kb)
        for room_id, categories in sorted(read_room_categories(kb, iris, trace).items()):
            if room is not None and room_id != room or room_id not in navigator.rooms.rooms:
                continue
            likelihood, because = 0.0, None
            for category, probability in categories.distribution(ancestors).items():
                matching = [room_priors[c] for c in ancestors.get(category, frozenset({category})) if c in room_priors]
                if matching and probability * max(matching) > 0:
                    likelihood += probability * max(matching)
                    if because is None or probability * max(matching) > because[1]:
                        because = (category, probability * max(matching))
            if because is not None:
                places.append(("room", room_vocabulary.label(because[0]), because[0], room_id, navigator.rooms.representative_point(room_id), likelihood, None))
    lengths = navigator.lengths(start, [(p[4], p[3]) for p in places], start_room=navigator.room_of(start))
    out = [
        Place(kind, label, cls, where, xy, likelihood, math.dist(start, xy), length, surface)
        for (kind, label, cls, where, xy, likelihood, surface), length in zip(places, lengths)
    ]
    out.sort(key=lambda p: (p.path_length is None, p.path_length if p.path_length is not None else p.distance, -p.likelihood, p.kind, p.room or ""))
    return out[:limit]
