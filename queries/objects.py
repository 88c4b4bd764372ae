"""Listing a map's fused objects, with the filters of `GET /maps/{map}/objects`."""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from pyoxigraph import Literal, NamedNode

from kb import maps, mapping
from kb import vocabulary as v
from kb.errors import InvalidInput, NotFound
from kb.iris import MapIris
from kb.ontology import Vocabulary, load_ancestors
from kb.queryfiles import load_query
from kb.records import Box, ObjectRecord
from kb.store import KnowledgeBase


@dataclass(frozen=True)
class ObjectView:
    """A fused object as task queries return it."""

    id: int
    iri: str
    category: str
    class_iri: str
    box: Box
    score: float
    detections: int
    first_seen: float
    last_seen: float
    room: str | None
    shown: bool = True
    """Whether the map shows it (paper mode: detections >= γ; default mode: existence >= the map's threshold)."""
    existence: float | None = None
    """Default mode: the probability that it exists."""
    categories: dict[str, float] | None = None
    """Default mode: its most probable categories (labels) with their posterior probabilities."""


def resolve_category(vocabulary: Vocabulary, category: str | None) -> str:
    """The class IRI a category names (vm:Object when None), or InvalidInput with the nearest labels."""
    if category is None:
        return v.OBJECT
    class_iri = vocabulary.resolve(category)
    if class_iri is None:
        hint = ", ".join(vocabulary.suggest(category)) or "see GET /maps/{map}/objects for the categories in use"
        raise InvalidInput(f"unknown category {category!r}; did you mean: {hint}")
    return class_iri


def require_map(kb: KnowledgeBase, map_id: str) -> MapIris:
    iris = MapIris.of(map_id)
    if not maps.map_exists(kb, map_id):
        raise NotFound(f"there is no map {map_id!r}")
    return iris


def object_view(iris: MapIris, vocabulary: Vocabulary, row: dict[str, Any]) -> ObjectView:
    number = iris.object_number(str(row["object"]))
    assert number is not None
    return ObjectView(
        id=number,
        iri=str(row["object"]),
        category=vocabulary.label(str(row["type"])),
        class_iri=str(row["type"]),
        box=Box(*(float(row[k]) for k in ("x", "y", "z", "yaw", "sizeX", "sizeY", "sizeZ"))),
        score=float(row["score"]),
        detections=int(row["nDetections"]),
        first_seen=mapping.nt.stamp_from_datetime(str(row["firstSeen"])),
        last_seen=mapping.nt.stamp_from_datetime(str(row["lastSeen"])),
        room=None if row["roomLabel"] is None else str(row["roomLabel"]),
        shown=row.get("shown") is True,
        existence=None if row.get("existence") is None else float(row["existence"]),
        categories=_categories(vocabulary, row.get("categories")),
    )


def _categories(vocabulary: Vocabulary, text: object) -> dict[str, float] | None:
    """A `vm:categoryDistribution` (class IRI -> probability JSON) with the classes' labels."""
    if text is None:
        return None
    return {vocabulary.label(class_iri): float(p) for class_iri, p in json.loads(str(text)).items()}


def _shown_rule(min_detections: int | None) -> tuple[int, bool]:
    """(least detections, only shown ones): the shown objects when `min_detections` is None, else every object with
    at least `min_detections` detections, shown or not."""
    return (1, True) if min_detections is None else (int(min_detections), False)


def shown_bindings(min_detections: int | None) -> dict[str, Literal]:
    """The bindings that choose which objects the object queries return (see `_shown_rule`)."""
    least, only_shown = _shown_rule(min_detections)
    return {"minDetections": Literal(least), "onlyShown": Literal(only_shown)}


def shown_filter(min_detections: int | None, min_score: float) -> Callable[[dict[str, Any]], bool]:
    """The filter that `shown_bindings` and ?minScore make the object queries apply, over their rows in Python."""
    least, only_shown = _shown_rule(min_detections)

    def passes(row: dict[str, Any]) -> bool:
        return row["nDetections"] >= least and row["score"] >= min_score and (not only_shown or row["shown"] is True)

    return passes


def list_objects(
    kb: KnowledgeBase,
    vocabulary: Vocabulary,
    map_id: str,
    *,
    category: str | None = None,
    room: str | None = None,
    min_detections: int | None = None,
    min_score: float = 0.0,
) -> list[ObjectView]:
    """The map's objects of `category` (and its subclasses) in `room`: those it shows, or, with `min_detections`,
    every object with at least that many detections (shown or not).

    Raises:
        NotFound: no such map. InvalidInput: an unknown category.
    """
    iris = require_map(kb, map_id)
    bindings: dict[str, NamedNode | Literal] = {
        "graph": NamedNode(iris.graph),
        "class": NamedNode(resolve_category(vocabulary, category)),
        "minScore": Literal(float(min_score)),
        **shown_bindings(min_detections),
    }
    name = "objects"
    if room is not None:
        bindings["room"] = NamedNode(iris.room(room))
        name = "objects_in_room"
    rows = kb.select(load_query("queries", name), bindings)
    return sorted((object_view(iris, vocabulary, r) for r in rows), key=lambda o: o.id)


def record_views(
    kb: KnowledgeBase,
    vocabulary: Vocabulary,
    map_id: str,
    records: Iterable[ObjectRecord],
    *,
    category: str | None = None,
    room: str | None = None,
    min_detections: int | None = None,
    min_score: float = 0.0,
) -> list[ObjectView]:
    """`list_objects` over object records held in memory (a map as it was at some time, see `ingest.refuse`) rather
    than over the store: the same filters, the same views.

    Raises:
        NotFound: no such map. InvalidInput: an unknown category.
    """
    iris = require_map(kb, map_id)
    class_iri = resolve_category(vocabulary, category)
    ancestors = load_ancestors(kb)
    views = []
    for record in records:
        if class_iri not in ancestors.get(record.class_iri, frozenset({record.class_iri})):
            continue
        if room is not None and record.room != room:
            continue
        if (not record.shown) if min_detections is None else record.detections < min_detections:
            continue
        if record.score < min_score:
            continue
        views.append(
            ObjectView(
                id=record.number,
                iri=iris.object(record.number),
                category=vocabulary.label(record.class_iri),
                class_iri=record.class_iri,
                box=record.box,
                score=record.score,
                detections=record.detections,
                first_seen=record.first_seen,
                last_seen=record.last_seen,
                room=record.room,
                shown=record.shown,
                existence=record.existence,
                categories=None if record.categories is None else {vocabulary.label(c): p for c, p in record.categories.items()},
            )
        )
    return sorted(views, key=lambda o: o.id)


def map_summary(kb: KnowledgeBase, map_id: str) -> dict[str, int]:
    """Counts of a map's rooms, robots, objects, detections and frames."""
    iris = require_map(kb, map_id)
    rows = kb.select(load_query("queries", "map_summary"), {"graph": NamedNode(iris.graph)})
    row = rows[0] if rows else {}
    return {key: int(row.get(key) or 0) for key in ("rooms", "robots", "objects", "detections", "frames")}
