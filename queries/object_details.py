"""One fused object with the detections it was fused from, for a person checking it (the web page)."""

from __future__ import annotations

import json
from dataclasses import dataclass

from pyoxigraph import Literal, NamedNode

from kb import mapping
from kb import vocabulary as v
from kb.errors import NotFound
from kb.iris import MapIris
from kb.ontology import Vocabulary
from kb.queryfiles import load_query
from kb.records import Box
from kb.store import KnowledgeBase
from queries.objects import ObjectView, object_view, require_map


@dataclass(frozen=True)
class DetectionView:
    """One detection that is part of an object, as it was stored (box in the map frame)."""

    iri: str
    robot: str
    seq: int
    index: int
    label: str
    score: float
    box: Box
    time: float
    """Unix time of the frame it came in."""
    scores: dict[str, float] | None


@dataclass(frozen=True)
class ObjectDetails:
    object: ObjectView
    detections_total: int
    detections: list[DetectionView]
    """The newest `limit` of them, newest first."""


def find_object_view(kb: KnowledgeBase, vocabulary: Vocabulary, iris: MapIris, number: int) -> ObjectView | None:
    """The object numbered `number` of a map, whatever its detection count, or None when it does not exist."""
    bindings = {
        "graph": NamedNode(iris.graph),
        "object": NamedNode(iris.object(number)),
        "class": NamedNode(v.OBJECT),
        "minDetections": Literal(1),
        "minScore": Literal(0.0),
        "onlyShown": Literal(False),
    }
    rows = kb.select(load_query("queries", "objects"), bindings)
    return object_view(iris, vocabulary, rows[0]) if rows else None


def object_details(kb: KnowledgeBase, vocabulary: Vocabulary, map_id: str, number: int, *, limit: int = 500) -> ObjectDetails:
    """An object and its newest `limit` detections.

    Raises:
        NotFound: no such map, or the map has no object `number` (never created, or removed).
    """
    iris = require_map(kb, map_id)
    view = find_object_view(kb, vocabulary, iris, number)
    if view is None:
        raise NotFound(f"map {map_id!r} has no object {number}")
    rows = kb.select(load_query("queries", "object_detections"), {"graph": NamedNode(iris.graph), "object": NamedNode(view.iri)})
    return ObjectDetails(object=view, detections_total=len(rows), detections=[_detection(iris, r) for r in rows[:limit]])


def _detection(iris: MapIris, row: dict[str, object]) -> DetectionView:
    robot, seq, index = iris.detection_key(str(row["detection"]))
    scores = None
    if row["scores"] is not None:
        try:
            scores = {str(k): float(p) for k, p in json.loads(str(row["scores"])).items()}
        except (ValueError, AttributeError, TypeError):
            scores = None  # written by an older or foreign writer: show the detection without it
    return DetectionView(
        iri=str(row["detection"]),
        robot=robot,
        seq=seq,
        index=index,
        label=str(row["label"]),
        score=float(row["score"]),  # type: ignore[arg-type]
        box=mapping.unpack_box(str(row["box"])),
        time=mapping.nt.stamp_from_datetime(str(row["time"])),
        scores=scores,
    )
