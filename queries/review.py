"""The review list: uncertain objects worth revisiting, each with a pose to look at it from.

An object (shown in the map or not) is uncertain when any of these holds:
- *low score*: its mean score is below `max_score`;
- *few detections*: it has at most `max_detections` (default γ, so objects just shown and those not shown yet);
- *conflicting categories*: detections of other labels overlap it — other objects of another class whose
  footprints overlap its own (each counts its detections), and detections filtered out of the map (low score, too
  far, unknown category; not those a person removed) whose label names another class. Footprints count as
  overlapping when they come closer than `OVERLAP_MARGIN` (localization noise).

Each item has P(real) (`queries.evidence`), P(category) = n / (n + conflicting detections), and belief = P(real) ·
P(category); the list is ordered by belief, least believed first, and each item has a pose to look from
(`queries.viewpoint`).
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np
from pyoxigraph import NamedNode
from shapely import Polygon

from kb import mapping
from kb import vocabulary as v
from kb.errors import InvalidInput, NotFound
from kb.ontology import Vocabulary
from kb.records import PAPER
from kb.store import KnowledgeBase
from queries.evidence import DEFAULT_INDEPENDENCE, belief
from queries.explain import Trace
from queries.map_facts import read_objects, read_settings, require_map
from queries.navigation import Navigator
from queries.objects import ObjectView, resolve_category
from queries.room_categories import class_ancestors
from queries.boxes import footprint
from queries.viewpoint import ViewPose, look_from

FURNITURE = v.VM + "Furniture"
OVERLAP_MARGIN = 0.05
"""Metres: footprints this close count as overlapping."""


@dataclass(frozen=True)
class ConflictingLabel:
    label: str
    detections: int
    objects: tuple[int, ...] = ()
    """The other objects (ids) these detections are part of; empty for detections filtered out of the map."""


@dataclass(frozen=True)
class ReviewItem:
    object: ObjectView
    shown: bool
    """Whether the map shows the object (`vm:shown`: at least γ detections in paper mode, enough existence otherwise)."""
    p_real: float
    p_category: float
    belief: float
    reasons: list[str]
    conflicts: list[ConflictingLabel]
    look_from: ViewPose | None


@dataclass(frozen=True)
class ReviewResult:
    map_id: str
    max_score: float
    max_detections: int
    examined: int
    items: list[ReviewItem]
    via: str
    trace: Trace = field(default_factory=Trace)


def review(
    kb: KnowledgeBase,
    vocabulary: Vocabulary,
    map_id: str,
    *,
    max_score: float = 0.9,
    max_detections: int | None = None,
    category: str | None = None,
    room: str | None = None,
    limit: int = 50,
    view_distance: float = 1.0,
    robot_radius: float | None = None,
    independence: float = DEFAULT_INDEPENDENCE,
) -> ReviewResult:
    """Uncertain objects of a map, least believed first (see the module's docstring).

    Raises:
        InvalidInput: an unknown category, numbers out of range. NotFound: no such map or room.
    """
    if not (0.0 <= max_score <= 1.0 and 1 <= limit <= 1000 and 0.1 <= view_distance <= 10.0):
        raise InvalidInput(f"max_score must be 0..1, limit 1..1000, view_distance 0.1..10 m; got {max_score}, {limit}, {view_distance}")
    class_iri = resolve_category(vocabulary, category)
    trace = Trace()
    iris = require_map(kb, map_id, trace)
    settings = read_settings(kb, iris, trace)
    gamma, paper = settings.gamma, settings.mode == PAPER
    if max_detections is None:
        max_detections = gamma
    navigator = Navigator.load(kb, iris, trace, robot_radius)
    if room is not None and room not in navigator.rooms.rooms:
        raise NotFound(f"map {map_id!r} has no room {room!r}")
    everything = read_objects(kb, iris, vocabulary, trace, v.OBJECT, min_detections=1)
    shapes = {o.id: footprint(o.box) for o in everything}
    filtered = trace.select(kb, "queries", "filtered_detections", {"graph": NamedNode(iris.graph)})
    boxes = [mapping.unpack_box(str(r["box"])) for r in filtered]
    centres = np.array([(b.x, b.y) for b in boxes]) if boxes else np.zeros((0, 2))
    radii = np.array([math.hypot(b.sx, b.sy) / 2 for b in boxes]) if boxes else np.zeros(0)
    labels = [str(r["label"]) for r in filtered]
    resolved = {label: vocabulary.resolve(label) for label in set(labels)}
    ancestors = class_ancestors(kb)
    furniture_classes = {c for c, above in ancestors.items() if FURNITURE in above}
    wanted = {c for c, above in ancestors.items() if class_iri in above}
    furniture = [shapes[o.id] for o in everything if o.shown and o.class_iri in furniture_classes]
    radius = navigator.grid.robot_radius if navigator.grid is not None else (robot_radius if robot_radius is not None else 0.2)

    candidates = [o for o in everything if o.class_iri in wanted]
    if room is not None:
        candidates = [o for o in candidates if o.room == room]
    items: list[ReviewItem] = []
    for obj in candidates:
        shape = shapes[obj.id]
        conflicts = sorted(
            _object_conflicts(obj, shape, everything, shapes) + _detection_conflicts(obj, shape, boxes, centres, radii, labels, resolved),
            key=lambda c: (c.label, c.objects),
        )
        reasons = []
        if obj.score < max_score:
            reasons.append(f"low score {obj.score:.2f} < {max_score:.2f}")
        if obj.detections <= max_detections:
            if paper:  # the paper's manager shows an object at γ detections
                hidden = "" if obj.shown else f" (not shown{f': below γ = {gamma}' if obj.detections < gamma else ''})"
            else:  # the default one shows it by its existence, below
                hidden = ""
            reasons.append(f"few detections: {obj.detections} ≤ {max_detections}{hidden}")
        if not paper and obj.existence is not None and obj.existence < settings.existence_threshold:
            reasons.append(f"uncertain existence {obj.existence:.2f} < {settings.existence_threshold:.2f} (not shown)")
        conflicting = sum(c.detections for c in conflicts)
        if conflicting:
            reasons.append("conflicting detections: " + ", ".join(f"{c.label} ×{c.detections}" for c in conflicts))
        if not reasons:
            continue
        real = belief(obj.score, obj.detections, obj.existence, independence)
        p_category = obj.detections / (obj.detections + conflicting)
        others = [f for f in furniture if not f.equals(shape)]
        pose = look_from(navigator, obj.box, obj.room, others, distance=view_distance, robot_radius=radius)
        items.append(ReviewItem(obj, obj.shown, real, p_category, real * p_category, reasons, conflicts, pose))
    items.sort(key=lambda item: (item.belief, item.object.id))
    return ReviewResult(map_id, max_score, max_detections, len(candidates), items[:limit], navigator.via, trace)


def _object_conflicts(obj: ObjectView, shape: Polygon, everything: list[ObjectView], shapes: dict[int, Polygon]) -> list[ConflictingLabel]:
    by_label: dict[str, tuple[int, list[int]]] = {}
    for other in everything:
        if other.id == obj.id or other.class_iri == obj.class_iri:
            continue
        if math.dist((obj.box.x, obj.box.y), (other.box.x, other.box.y)) > 10.0:
            continue  # far apart: skip the polygon test
        if shapes[other.id].distance(shape) <= OVERLAP_MARGIN:
            count, ids = by_label.get(other.category, (0, []))
            by_label[other.category] = (count + other.detections, [*ids, other.id])
    return [ConflictingLabel(label, n, tuple(ids)) for label, (n, ids) in sorted(by_label.items())]


def _detection_conflicts(
    obj: ObjectView,
    shape: Polygon,
    boxes: list,  # type: ignore[type-arg]
    centres: np.ndarray,
    radii: np.ndarray,
    labels: list[str],
    resolved: dict[str, str | None],
) -> list[ConflictingLabel]:
    if not boxes:
        return []
    reach = math.hypot(obj.box.sx, obj.box.sy) / 2 + OVERLAP_MARGIN
    near = np.nonzero(np.hypot(centres[:, 0] - obj.box.x, centres[:, 1] - obj.box.y) <= radii + reach)[0]
    counts: Counter[str] = Counter()
    for i in near:
        label = labels[int(i)]
        if resolved[label] == obj.class_iri:
            continue  # weak evidence for the same class, not a conflict
        if footprint(boxes[int(i)]).distance(shape) <= OVERLAP_MARGIN:
            counts[label] += 1
    return [ConflictingLabel(label, n) for label, n in sorted(counts.items())]
