"""Where a report's errors come from: what built each wrong map object, what became of each undetected reference.

Every detection stays recorded with the object it is part of (`vm:isPartOf`) or why it is part of none
(`vm:filteredOut`: low score, too far, unknown category, removed by a person), so errors are traced back to the
detections. All of it is under the distance criterion (the paper's), with the report's one-to-one matching.

**False positives** (map objects matched to no reference object). Each gets what built it: its detections by robot and
by detected label, with their count, mean score and first and last seen (`report_object_sources.rq`), and the first of
these causes that holds:
- `duplicate`: it meets the criterion with a reference object another map object matched, or the nearest reference
  object of its class, within `NEIGHBOURHOOD` m, was matched by another map object ("a duplicate of object #k");
- `confusion`: a reference object of another class is there: within the criterion, with a footprint it overlaps (IoU
  at least the report's IoU criterion) or a class some of its detections name ("a label confusion: most of its
  detections say X, the reference object there is R, a Y");
- `misplaced`: the nearest reference object of its class is within `NEIGHBOURHOOD` m but beyond the criterion, and no
  map object matched it;
- `phantom`: no reference object explains it ("a phantom: seen by one robot only (r1), 5 times").

**False negatives** (reference objects no map object matched). Its detections are those whose box is within the
criterion distance of its box and that are of it: a detection near several reference objects is counted for the one
whose class its label names, else the one whose footprint it overlaps most, else the nearest; and it must name the
reference object's class or overlap its footprint (IoU at least the IoU criterion) — a bottle standing on an
undetected table is not a detection of the table (it counts in `other_detections`). Read from
`report_detections.rq`, run only when some reference object is undetected. What became of them: the map objects they
were fused into (the object's class, whether the map shows it, the reference object it matched) and the reasons of
those filtered out, counted; and the first cause that holds:
- `misplaced` when no detection is of it but a wrong map object of its class is misplaced from it (see above), else
  `never-seen`;
- when more of them were filtered out than fused: `removed` when the most frequent reason is that a person removed
  their object, else `filtered` ("seen 3 times but filtered: low score");
- else, with #k the object most of its fused detections went into: `confusion` when #k is of another class ("fused into
  #k, a couch"); `below-threshold` when the report does not count #k ("seen 2 times but below γ" in paper mode,
  "below the existence threshold" in the default mode, "below min_detections" when the report was asked for it);
  `merged` when #k matched another reference object (two objects fused into one); `misplaced` otherwise (#k is of its
  class, but its box is beyond the criterion); `gone` when #k is no longer in the map.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Iterable
from typing import Any
from dataclasses import dataclass

import numpy as np
from pyoxigraph import NamedNode

from kb import mapping
from kb import vocabulary as v
from kb.iris import MapIris
from kb.ontology import Vocabulary
from kb.records import PAPER, Box, MapSettings
from kb.store import KnowledgeBase
from queries.boxes import box_distance
from queries.explain import Trace
from queries.map_facts import read_objects
from queries.objects import ObjectView
from queries.report.errors import REASONS, Errors, FalseNegative, FalsePositive, FusedInto, Matching, SourceCount, tally
from queries.report.near import box_array, close_pairs, near_any
from queries.report.reference import ReferenceObject

NEIGHBOURHOOD = 1.0
"""Metres: a wrong object this close to a reference object of its class is misplaced or a duplicate, not a phantom."""


def explain_errors(kb: KnowledgeBase, vocabulary: Vocabulary, iris: MapIris, settings: MapSettings, trace: Trace, m: Matching) -> Errors:
    """The causes of the report's false positives and false negatives (module docstring)."""
    matched_ref = {p.reference_index: i for i, p in m.matched.items()}
    wrong = [i for i in range(len(m.objects)) if i not in m.matched]
    there: dict[int, list[tuple[int, float, float]]] = {i: [] for i in wrong}  # wrong object -> (reference, IoU, distance) within the criterion
    rows, cols, distances, ious = close_pairs(box_array([m.objects[i].box for i in wrong]), box_array([r.box for r in m.references]), m.max_distance)
    for row, j, d, iou in zip(rows.tolist(), cols.tolist(), distances.tolist(), ious.tolist(), strict=True):
        there[wrong[row]].append((j, iou, d))
    false_positives = [_false_positive(kb, vocabulary, iris, trace, m, i, matched_ref, there[i]) for i in wrong]
    undetected = [j for j in range(len(m.references)) if j not in matched_ref]
    false_negatives: list[FalseNegative] = []
    if undetected:
        rows, boxes = _read_detections(kb, iris, trace)
        near = _near_detections(vocabulary, iris, m, undetected, rows, boxes)
        every = {o.id: o for o in read_objects(kb, iris, vocabulary, trace, v.OBJECT, min_detections=1)}
        counted = {o.id for o in m.objects}
        matched_by_number = {m.objects[i].id: m.references[p.reference_index].id for i, p in m.matched.items()}
        off = {e.reference: e.object for e in false_positives if e.cause == "misplaced"}
        for j in undetected:
            mine, others = near[j]
            nearby = every.get(off[m.references[j].id]) if m.references[j].id in off else None
            false_negatives.append(_false_negative(m, settings, j, mine, others, every, counted, matched_by_number, nearby))
    return Errors(false_positives, false_negatives)


# ---------------------------------------------------------------------------------------------- false positives
def _false_positive(
    kb: KnowledgeBase, vocabulary: Vocabulary, iris: MapIris, trace: Trace, m: Matching, i: int, matched_ref: dict[int, int], there: list[tuple[int, float, float]]
) -> FalsePositive:
    obj = m.objects[i]
    rows = trace.select(kb, "queries", "report_object_sources", {"graph": NamedNode(iris.graph), "object": NamedNode(obj.iri)})
    groups = [
        _Group(iris.robot_name(str(r["robot"])) or str(r["robot"]), str(r["label"]), int(r["detections"]), float(r["meanScore"]),
               mapping.nt.stamp_from_datetime(str(r["firstSeen"])), mapping.nt.stamp_from_datetime(str(r["lastSeen"])))
        for r in rows
    ]
    robots, labels = _sources(groups, lambda g: g.robot), _sources(groups, lambda g: g.label)
    total = sum(g.count for g in groups)
    cause, explanation, reference, duplicate_of = _false_positive_cause(vocabulary, m, i, matched_ref, there, robots, labels, total)
    return FalsePositive(
        obj.id, obj.category, cause, explanation, reference, duplicate_of, total, robots, labels,
        min((g.first for g in groups), default=None), max((g.last for g in groups), default=None),
    )


def _false_positive_cause(
    vocabulary: Vocabulary,
    m: Matching,
    i: int,
    matched_ref: dict[int, int],
    there: list[tuple[int, float, float]],
    robots: list[SourceCount],
    labels: list[SourceCount],
    total: int,
) -> tuple[str, str, str | None, int | None]:
    obj, refs = m.objects[i], m.references
    # A duplicate: it meets the criterion with a reference object another map object took.
    taken = sorted((m.distance(p.map_index, p.reference_index), p.reference_index) for p in m.pairs if p.map_index == i and p.reference_index in matched_ref)
    if taken:
        j = taken[0][1]
        k = m.objects[matched_ref[j]].id
        return "duplicate", f"a duplicate of object #{k} (both at {refs[j].id})", refs[j].id, k
    # A confusion: a reference object of another class is there.
    named = {vocabulary.resolve(s.name) for s in labels}
    other = [(-iou, d, j) for j, iou, d in there if refs[j].class_iri != obj.class_iri and (iou >= m.min_iou or refs[j].class_iri in named)]
    if other:
        j = min(other)[2]
        top = labels[0] if labels else None
        said = "" if top is None else f"most of its detections say {top.name} ({top.detections} of {total}), "
        return "confusion", f"a label confusion: {said}the reference object there is {refs[j].id}, {_a(refs[j].category)}", refs[j].id, None
    # Off the mark: the nearest reference object of its class is close, beyond the criterion.
    same = sorted((m.distance(i, j), j) for j, ref in enumerate(refs) if ref.class_iri == obj.class_iri)
    if same and same[0][0] < NEIGHBOURHOOD:
        d, j = same[0]
        if j in matched_ref:
            k = m.objects[matched_ref[j]].id
            return "duplicate", f"a duplicate of object #{k}, {d:.2f} m from {refs[j].id}", refs[j].id, k
        return "misplaced", f"misplaced: {d:.2f} m from {refs[j].id} (the criterion is {m.max_distance:g} m)", refs[j].id, None
    if total == 0:
        return "phantom", "a phantom: no detection of it is recorded", None, None
    if len(robots) == 1:
        seen = f"seen by one robot only ({robots[0].name}), {_times(total)}"
    else:
        seen = f"seen by {len(robots)} robots, {_times(total)}"
    return "phantom", f"a phantom: {seen}", None, None


# ---------------------------------------------------------------------------------------------- false negatives
@dataclass(frozen=True, slots=True)
class _Detection:
    robot: str
    label: str
    score: float
    box: Box
    time: str
    object: int | None
    reason: str | None


def _read_detections(kb: KnowledgeBase, iris: MapIris, trace: Trace) -> tuple[list[dict[str, Any]], np.ndarray]:
    """Every detection of the map (rows of `report_detections.rq`) and their boxes as an (n, 7) array."""
    rows = trace.select(kb, "queries", "report_detections", {"graph": NamedNode(iris.graph)})
    return rows, np.array([str(r["box"]).split() for r in rows], dtype=float).reshape(-1, 7)


def _detection(iris: MapIris, row: dict[str, Any], box: np.ndarray) -> _Detection:
    return _Detection(
        iris.robot_name(str(row["robot"])) or str(row["robot"]), str(row["label"]), float(row["score"]), Box(*box.tolist()), str(row["time"]),
        None if row["object"] is None else iris.object_number(str(row["object"])), None if row["reason"] is None else str(row["reason"]),
    )


def _near_detections(
    vocabulary: Vocabulary, iris: MapIris, m: Matching, undetected: list[int], rows: list[dict[str, Any]], boxes: np.ndarray
) -> dict[int, tuple[list[_Detection], int]]:
    """For each undetected reference object: its detections, and how many others lie near its box."""
    refs = m.references
    ref_boxes = box_array([r.box for r in refs])
    candidates = np.flatnonzero(near_any(boxes, ref_boxes[undetected], m.max_distance))
    pairs, cols, distances, ious = close_pairs(boxes[candidates], ref_boxes, m.max_distance)
    near: dict[int, list[tuple[int, float, float]]] = {}  # detection -> every reference object within the criterion
    for k, j, d, iou in zip(pairs.tolist(), cols.tolist(), distances.tolist(), ious.tolist(), strict=True):
        near.setdefault(int(candidates[k]), []).append((j, iou, d))
    classes: dict[str, str | None] = {}
    mine: dict[int, list[_Detection]] = {j: [] for j in undetected}
    others: Counter[int] = Counter()
    for i, options in near.items():
        if not any(j in mine for j, _, _ in options):
            continue
        label = str(rows[i]["label"])
        if label not in classes:
            classes[label] = vocabulary.resolve(label)
        named = classes[label]
        owner, iou, _ = max(options, key=lambda o: (named is not None and named == refs[o[0]].class_iri, o[1], -o[2], -o[0]))
        taken = owner in mine and (iou >= m.min_iou or (named is not None and named == refs[owner].class_iri))
        if taken:
            mine[owner].append(_detection(iris, rows[i], boxes[i]))
        for j, _, _ in options:
            if j in mine and not (taken and j == owner):
                others[j] += 1
    return {j: (mine[j], others[j]) for j in undetected}


def _false_negative(
    m: Matching,
    settings: MapSettings,
    j: int,
    mine: list[_Detection],
    others: int,
    every: dict[int, ObjectView],
    counted: set[int],
    matched_by_number: dict[int, str],
    misplaced: ObjectView | None,
) -> FalseNegative:
    ref = m.references[j]
    stamps = [mapping.nt.stamp_from_datetime(d.time) for d in mine]
    groups = [_Group(d.robot, d.label, 1, d.score, t, t) for d, t in zip(mine, stamps, strict=True)]
    robots, labels = _sources(groups, lambda g: g.robot), _sources(groups, lambda g: g.label)
    filtered = tally(d.reason or "unassigned" for d in mine if d.object is None)
    fused_counts = Counter(d.object for d in mine if d.object is not None)
    fused = []
    for number, n in sorted(fused_counts.items(), key=lambda item: (-item[1], item[0])):
        view = every.get(number)
        fused.append(FusedInto(
            number, None if view is None else view.category, n, view is not None and view.shown, number in counted,
            matched_by_number.get(number),
        ))
    cause, explanation = _false_negative_cause(m, settings, ref, len(mine), fused, filtered, every, misplaced)
    return FalseNegative(
        ref.id, ref.category, cause, explanation, len(mine), robots, labels, fused, filtered, others,
        min((g.first for g in groups), default=None), max((g.last for g in groups), default=None),
    )


def _false_negative_cause(
    m: Matching,
    settings: MapSettings,
    ref: ReferenceObject,
    seen: int,
    fused: list[FusedInto],
    filtered: dict[str, int],
    every: dict[int, ObjectView],
    misplaced: ObjectView | None,
) -> tuple[str, str]:
    """The cause, from the fate of most of its detections: filtered out, or fused into objects (the first of them)."""
    if seen == 0:
        if misplaced is not None:
            d = box_distance(misplaced.box, ref.box)
            return "misplaced", f"#{misplaced.id}, {_a(misplaced.category)}, is {d:.2f} m away (the criterion is {m.max_distance:g} m)"
        return "never-seen", "never seen"
    n_fused, n_filtered = sum(f.detections for f in fused), sum(filtered.values())
    if n_filtered > n_fused:
        tail = "" if not fused else f"; {n_fused} fused{'' if len(fused) == 1 else ', most'} into #{fused[0].object}"
        tail += "" if not fused or fused[0].category is None else f", {_a(fused[0].category)}"
        if next(iter(filtered)) == "removed":
            return "removed", f"seen {_times(seen)}, and a person removed the object" + tail
        return "filtered", f"seen {_times(seen)} but filtered: {_reasons(filtered)}" + tail
    cause, explanation = _fused_cause(m, settings, ref, seen, fused[0], every.get(fused[0].object))
    if filtered:
        explanation += f"; {n_filtered} more filtered: {_reasons(filtered)}"
    return cause, explanation


def _fused_cause(m: Matching, settings: MapSettings, ref: ReferenceObject, seen: int, top: FusedInto, view: ObjectView | None) -> tuple[str, str]:
    """The cause when some of its detections were fused: what became of the object most of them went into."""
    if view is None:
        return "gone", f"fused into #{top.object}, no longer in the map"
    if view.class_iri != ref.class_iri:
        tail = "" if top.counted else ", which the map does not show"
        return "confusion", f"fused into #{top.object}, {_a(view.category)}{tail}"
    if not top.counted:
        if m.min_detections is not None:
            why = f"below min_detections (#{top.object} has {view.detections} of {m.min_detections} detections)"
        elif settings.mode == PAPER or view.existence is None:
            why = f"below γ (#{top.object} has {view.detections} of {settings.gamma} detections)"
        else:
            why = f"below the existence threshold (#{top.object}: {view.existence:.2f} < {settings.existence_threshold:g})"
        return "below-threshold", f"seen {_times(seen)} but {why}"
    if top.matched is not None:
        return "merged", f"fused into #{top.object}, which matched {top.matched}"
    d = box_distance(view.box, ref.box)
    return "misplaced", f"fused into #{top.object}, {_a(view.category)} {d:.2f} m away (the criterion is {m.max_distance:g} m)"


def _reasons(filtered: dict[str, int]) -> str:
    """'low score', or 'low score (3), too far (1)' when there are several reasons."""
    if len(filtered) == 1:
        return REASONS.get(next(iter(filtered)), next(iter(filtered)))
    return ", ".join(f"{REASONS.get(r, r)} ({n})" for r, n in filtered.items())


# ---------------------------------------------------------------------------------------------- helpers
@dataclass(frozen=True, slots=True)
class _Group:
    robot: str
    label: str
    count: int
    mean: float
    first: float
    last: float


def _sources(groups: Iterable[_Group], key: Callable[[_Group], str]) -> list[SourceCount]:
    """Groups combined by `key`: counts summed, scores averaged over detections; most detections first."""
    combined: dict[str, list[float]] = {}
    for g in groups:
        c = combined.setdefault(key(g), [0, 0.0, math.inf, -math.inf])
        c[0] += g.count
        c[1] += g.mean * g.count
        c[2] = min(c[2], g.first)
        c[3] = max(c[3], g.last)
    out = [SourceCount(name, int(c[0]), c[1] / c[0], c[2], c[3]) for name, c in combined.items()]
    return sorted(out, key=lambda s: (-s.detections, s.name))


def _times(n: int) -> str:
    return {1: "once", 2: "twice"}.get(n, f"{n} times")


def _a(category: str) -> str:
    return f"{'an' if category[:1].lower() in 'aeiou' else 'a'} {category}"
