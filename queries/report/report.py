"""The report manager: how good a map is against a reference (ground truth, or another saved map).

Counts, as in the ViMantic paper's evaluation, under each criterion (see `queries.report.matching`):
- `detections`: every detection the map recorded (also those filtered out of it);
- `map_objects`: the objects the map shows (`vm:shown`: count ≥ γ in paper mode, existence ≥ the threshold in the
  default mode), or, when `min_detections` is given, every object with at least that many detections;
- `right`: map objects matched to a reference object; `wrong`: the others (`duplicates` of them met the criterion
  with a reference object that a better-placed object already took);
- `detected`: reference objects matched (equal to `right`, the matching being one-to-one); `undetected`: the others;
- precision = right / map_objects (the paper's "success"), recall = detected / reference objects, F1 their harmonic
  mean (null when undefined: nothing in the map, or nothing in the reference).
Per map object: its properties, the nearest reference object of its class and the distance between their boxes'
nearest points, and what it matched. Per reference object: the same, the other way. With reference rooms (ground
truth): each room's true category against the map's (asserted, else inferred, see `queries.room_categories`).
`errors`: where the errors under the distance criterion come from, traced back to the stored detections: what built
each wrong map object, what became of the detections of each undetected reference object, and a cause for each
(`queries.report.causes`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from kb import vocabulary as v
from kb.errors import InvalidInput
from kb.ontology import Vocabulary
from kb.store import KnowledgeBase
from queries.boxes import box_distance, footprint, footprint_iou
from queries.explain import Trace
from queries.map_facts import read_objects, read_settings, require_map
from queries.navigation import read_layout
from queries.objects import ObjectView, map_summary
from queries.report.causes import explain_errors
from queries.report.errors import Errors, Matching
from queries.report.matching import Pair, eligible_pairs, match
from queries.report.reference import ReferenceObject, ReferenceRoom
from queries.room_categories import class_ancestors, read_room_categories


DEFAULT_MAX_DISTANCE = 0.20
DEFAULT_MIN_IOU = 0.25


@dataclass(frozen=True)
class Score:
    """The counts and rates under one criterion."""

    criterion: str
    threshold: float
    right: int
    wrong: int
    duplicates: int
    detected: int
    undetected: int
    precision: float | None
    recall: float | None
    f1: float | None


@dataclass(frozen=True)
class ObjectEntry:
    object: ObjectView
    nearest_reference: str | None
    nearest_distance: float | None
    match_distance: str | None
    """The reference object it matched under the distance criterion."""
    match_iou: str | None
    iou: float | None
    """The footprint IoU with its IoU match."""


@dataclass(frozen=True)
class ReferenceEntry:
    reference: ReferenceObject
    nearest_object: int | None
    nearest_distance: float | None
    match_distance: int | None
    match_iou: int | None


@dataclass(frozen=True)
class RoomEntry:
    id: str
    category: str
    mapped: str | None
    source: str | None
    right: bool


@dataclass(frozen=True)
class Report:
    map_id: str
    reference: str
    """'ground truth' or 'map <id>'."""
    detections: int
    map_objects: int
    reference_objects: int
    min_detections: int
    distance: Score
    iou: Score
    objects: list[ObjectEntry]
    references: list[ReferenceEntry]
    rooms: list[RoomEntry] | None
    room_accuracy: float | None
    trace: Trace = field(default_factory=Trace)
    distance_matches: dict[int, str] = field(default_factory=dict)
    errors: Errors = field(default_factory=Errors)
    """Where the errors under the distance criterion come from (`queries.report.causes`)."""


def map_as_reference(kb: KnowledgeBase, vocabulary: Vocabulary, map_id: str, min_detections: int | None, trace: Trace) -> list[ReferenceObject]:
    """Another saved map's objects (those it shows unless `min_detections`), as reference objects named by id."""
    iris = require_map(kb, map_id, trace)
    return [ReferenceObject(str(o.id), o.class_iri, o.category, o.box, o.room) for o in read_objects(kb, iris, vocabulary, trace, v.OBJECT, min_detections=min_detections)]


def build_report(
    kb: KnowledgeBase,
    vocabulary: Vocabulary,
    room_vocabulary: Vocabulary,
    map_id: str,
    references: list[ReferenceObject],
    *,
    reference_name: str = "ground truth",
    reference_rooms: list[ReferenceRoom] | None = None,
    max_distance: float = DEFAULT_MAX_DISTANCE,
    min_iou: float = DEFAULT_MIN_IOU,
    min_detections: int | None = None,
    trace: Trace | None = None,
) -> Report:
    """The report of `map_id` against `references` (see the module's docstring).

    Raises:
        InvalidInput: thresholds out of range, duplicate reference ids. NotFound: no such map.
    """
    if not (0.0 < max_distance <= 100.0 and 0.0 < min_iou <= 1.0):
        raise InvalidInput(f"max_distance must be in (0, 100] m and min_iou in (0, 1]; got {max_distance} and {min_iou}")
    ids = [r.id for r in references]
    if len(set(ids)) != len(ids):
        duplicate = next(i for i in ids if ids.count(i) > 1)
        raise InvalidInput(f"reference object ids must be unique; {duplicate!r} appears more than once")
    trace = trace or Trace()
    iris = require_map(kb, map_id, trace)
    objects = read_objects(kb, iris, vocabulary, trace, v.OBJECT, min_detections=min_detections)
    settings = read_settings(kb, iris, trace)
    asked_min_detections = min_detections
    if min_detections is None:
        min_detections = settings.gamma
    detections = map_summary(kb, map_id)["detections"]
    shapes = [footprint(o.box) for o in objects]
    ref_shapes = [footprint(r.box) for r in references]
    distances: dict[tuple[int, int], float] = {}

    def distance(i: int, j: int) -> float:
        if (i, j) not in distances:
            distances[i, j] = box_distance(objects[i].box, references[j].box, shapes[i], ref_shapes[j])
        return distances[i, j]

    def iou(i: int, j: int) -> float:
        return footprint_iou(objects[i].box, references[j].box, shapes[i], ref_shapes[j])

    map_classes, ref_classes = [o.class_iri for o in objects], [r.class_iri for r in references]
    near_pairs = eligible_pairs(map_classes, ref_classes, distance, lambda d: d < max_distance)
    by_distance = match(near_pairs, lambda d: (max_distance - d) / max_distance)
    iou_pairs = eligible_pairs(map_classes, ref_classes, iou, lambda value: value >= min_iou)
    by_iou = match(iou_pairs, lambda value: value)

    nearest_ref = _nearest(len(objects), len(references), map_classes, ref_classes, distance)
    nearest_obj = _nearest(len(references), len(objects), ref_classes, map_classes, lambda j, i: distance(i, j))
    ref_by_distance = {p.reference_index: i for i, p in by_distance.items()}
    ref_by_iou = {p.reference_index: i for i, p in by_iou.items()}
    entries = [
        ObjectEntry(
            o,
            None if nearest_ref[i] is None else references[nearest_ref[i][0]].id,
            None if nearest_ref[i] is None else nearest_ref[i][1],
            references[by_distance[i].reference_index].id if i in by_distance else None,
            references[by_iou[i].reference_index].id if i in by_iou else None,
            by_iou[i].value if i in by_iou else None,
        )
        for i, o in enumerate(objects)
    ]
    ref_entries = [
        ReferenceEntry(
            r,
            None if nearest_obj[j] is None else objects[nearest_obj[j][0]].id,
            None if nearest_obj[j] is None else nearest_obj[j][1],
            objects[ref_by_distance[j]].id if j in ref_by_distance else None,
            objects[ref_by_iou[j]].id if j in ref_by_iou else None,
        )
        for j, r in enumerate(references)
    ]
    rooms, accuracy = _rooms(kb, iris, trace, room_vocabulary, reference_rooms)
    matching = Matching(objects, references, near_pairs, by_distance, distance, max_distance, min_iou, asked_min_detections)
    errors = explain_errors(kb, vocabulary, iris, settings, trace, matching)
    return Report(
        map_id,
        reference_name,
        detections,
        len(objects),
        len(references),
        min_detections,
        _score("distance", max_distance, len(objects), len(references), near_pairs, by_distance),
        _score("iou", min_iou, len(objects), len(references), iou_pairs, by_iou),
        entries,
        ref_entries,
        rooms,
        accuracy,
        trace,
        {objects[i].id: references[p.reference_index].id for i, p in by_distance.items()},
        errors,
    )


def _nearest(n: int, m: int, classes: list[str], other_classes: list[str], measure) -> list[tuple[int, float] | None]:  # type: ignore[no-untyped-def]
    by_class: dict[str, list[int]] = {}
    for j, cls in enumerate(other_classes):
        by_class.setdefault(cls, []).append(j)
    out: list[tuple[int, float] | None] = []
    for i in range(n):
        options = [(measure(i, j), j) for j in by_class.get(classes[i], [])]
        out.append(None if not options else (min(options)[1], min(options)[0]))
    return out


def _score(criterion: str, threshold: float, n_map: int, n_ref: int, pairs: list[Pair], matched: dict[int, Pair]) -> Score:
    right = len(matched)
    duplicates = len({p.map_index for p in pairs} - set(matched))
    precision = right / n_map if n_map else None
    recall = right / n_ref if n_ref else None
    if precision is None or recall is None:
        f1 = None
    else:
        f1 = 0.0 if precision + recall == 0 else 2 * precision * recall / (precision + recall)
    return Score(criterion, threshold, right, n_map - right, duplicates, right, n_ref - right, precision, recall, f1)


def _rooms(kb, iris, trace: Trace, room_vocabulary: Vocabulary, reference_rooms: list[ReferenceRoom] | None):  # type: ignore[no-untyped-def]
    if not reference_rooms:
        return None, None
    ancestors = class_ancestors(kb)
    known = read_room_categories(kb, iris, trace)
    layout_rooms = {r.id for r in read_layout(kb, iris, trace).rooms}
    entries = []
    for truth in reference_rooms:
        categories = known.get(truth.id) if truth.id in layout_rooms else None
        best = None if categories is None else categories.best(ancestors)
        mapped = None if best is None else best[0]
        right = mapped is not None and truth.class_iri in ancestors.get(mapped, frozenset({mapped}))
        entries.append(RoomEntry(truth.id, truth.category, None if mapped is None else room_vocabulary.label(mapped), None if categories is None else categories.source, right))
    return entries, sum(e.right for e in entries) / len(entries)
