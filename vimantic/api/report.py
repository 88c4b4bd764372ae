"""The report manager: `POST /maps/{map}/report` (ground truth) and `GET /maps/{map}/report?against=OTHER`."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends, Query
from pydantic import BaseModel, ConfigDict, Field

from ingest.messages import Finite, Size as SizeIn, Vector3
from kb.errors import InvalidInput
from kb.ontology import Vocabulary
from kb.records import Box
from queries.explain import Trace
from queries.map_facts import require_map
from queries.navigation import read_layout
from queries.report import (
    DEFAULT_MAX_DISTANCE,
    DEFAULT_MIN_IOU,
    Errors,
    FalseNegative,
    FalsePositive,
    ReferenceObject,
    ReferenceRoom,
    Report,
    Score,
    SourceCount,
    build_report,
    map_as_reference,
    report_svg,
)
from vimantic.api.deps import get_service
from vimantic.api.maps import MapId
from vimantic.api.models import ObjectOut, Position, QueryRunOut, Size
from vimantic.plugins import Plugin
from vimantic.service import Service

router = APIRouter(tags=["tasks"])

PLUGIN = Plugin(
    name="report",
    summary="Map quality against ground truth or another map: right, wrong, (un)detected, precision, recall, F1, SVG plot",
    routers=("vimantic.api.report:router",),
    commands=(("report", "vimantic.cli.report:report"),),
    queries=("queries/objects", "queries/map_summary", "queries/room_categories", "queries/report_object_sources", "queries/report_detections"),
)

GT_EXAMPLE = {
    "map": "anto",
    "objects": [
        {"id": "bed_0", "category": "bed", "position": {"x": 1.2, "y": 3.4, "z": 0.3}, "yaw": 0.0, "size": {"x": 2.0, "y": 1.6, "z": 0.6}},
        {"id": "bottle_0", "category": "bottle", "position": {"x": 2.0, "y": 1.0, "z": 0.8}, "yaw": 0.0, "size": {"x": 0.08, "y": 0.08, "z": 0.25}},
    ],
    "rooms": [{"id": "kitchen1", "category": "kitchen"}],
}


class GroundTruthObjectIn(BaseModel):
    model_config = ConfigDict(extra="ignore")
    id: Annotated[str, Field(min_length=1, max_length=128)]
    category: Annotated[str, Field(min_length=1, max_length=100)]
    position: Vector3
    yaw: Finite = 0.0
    size: SizeIn
    room: Annotated[str | None, Field(max_length=128)] = None


class GroundTruthRoomIn(BaseModel):
    model_config = ConfigDict(extra="ignore")
    id: Annotated[str, Field(min_length=1, max_length=128)]
    category: Annotated[str, Field(min_length=1, max_length=100)]


class GroundTruthIn(BaseModel):
    """The ground truth of a house (DESIGN.md, "Ground truth"); the simulator writes it as ground_truth.json."""

    model_config = ConfigDict(extra="ignore", json_schema_extra={"examples": [GT_EXAMPLE]})
    map: Annotated[str | None, Field(max_length=64)] = None
    objects: Annotated[list[GroundTruthObjectIn], Field(max_length=100_000)] = []
    rooms: Annotated[list[GroundTruthRoomIn], Field(max_length=10_000)] = []


class ScoreOut(BaseModel):
    criterion: str = Field(description="'distance' (the paper's: same class, boxes' nearest points closer than threshold m) or 'iou' (footprint IoU ≥ threshold).")
    threshold: float
    right: int = Field(description="Map objects matched one-to-one to a reference object.")
    wrong: int = Field(description="Map objects not matched.")
    duplicates: int = Field(description="Of the wrong ones, those that met the criterion with an already matched reference object.")
    detected: int = Field(description="Reference objects matched (= right: the matching is one-to-one).")
    undetected: int
    precision: float | None = Field(description="right / map objects: the paper's 'success'.")
    recall: float | None = Field(description="detected / reference objects.")
    f1: float | None

    @classmethod
    def of(cls, s: Score) -> ScoreOut:
        return cls(**{k: getattr(s, k) for k in cls.model_fields})


class ReportObjectOut(ObjectOut):
    nearest_reference: str | None = Field(description="The nearest reference object of the same class.")
    nearest_distance: float | None = Field(description="Distance between the two boxes' nearest points, metres.")
    match_distance: str | None = Field(description="The reference object it matched under the distance criterion.")
    match_iou: str | None
    iou: float | None = Field(description="Footprint IoU with its IoU match.")


class ReferenceObjectOut(BaseModel):
    id: str
    category: str
    position: Position
    yaw: float
    size: Size
    room: str | None
    nearest_object: int | None
    nearest_distance: float | None
    match_distance: int | None = Field(description="The map object matched to it under the distance criterion.")
    match_iou: int | None


class RoomReportOut(BaseModel):
    id: str
    category: str = Field(description="The true category.")
    mapped: str | None = Field(description="The map's category (asserted, else inferred, else best scored).")
    source: str | None
    right: bool


class SourceOut(BaseModel):
    name: str = Field(description="The robot's name, or the label the detector gave.")
    detections: int
    mean_score: float = Field(description="The mean of their detector scores.")
    first_seen: float = Field(description="Unix time of the first of them.")
    last_seen: float = Field(description="Unix time of the last of them.")

    @classmethod
    def all_of(cls, sources: list[SourceCount]) -> list[SourceOut]:
        return [cls(name=s.name, detections=s.detections, mean_score=s.mean_score, first_seen=s.first_seen, last_seen=s.last_seen) for s in sources]


class FalsePositiveOut(BaseModel):
    """A map object matched to no reference object, and what built it."""

    object: int = Field(description="The map object's id.")
    category: str
    cause: str = Field(description="phantom (no reference object explains it), confusion (a reference object of another class is there), duplicate (of a map object that matched), misplaced (its reference object is near, beyond the criterion).")
    explanation: str = Field(description="The cause in a few words, e.g. 'a phantom: seen by one robot only (r1), 5 times'.")
    reference: str | None = Field(description="The reference object involved: the one it duplicates, the one of another class there, the one it is off from.")
    duplicate_of: int | None = Field(description="The map object that matched the reference object it duplicates.")
    detections: int = Field(description="Its detections.")
    robots: list[SourceOut] = Field(description="Its detections by robot, most first.")
    labels: list[SourceOut] = Field(description="Its detections by detected label, most first.")
    first_seen: float | None = Field(description="Unix time of its first detection.")
    last_seen: float | None = Field(description="Unix time of its last detection.")

    @classmethod
    def of(cls, e: FalsePositive) -> FalsePositiveOut:
        return cls(
            object=e.object, category=e.category, cause=e.cause, explanation=e.explanation, reference=e.reference, duplicate_of=e.duplicate_of,
            detections=e.detections, robots=SourceOut.all_of(e.robots), labels=SourceOut.all_of(e.labels), first_seen=e.first_seen, last_seen=e.last_seen,
        )


class FusedIntoOut(BaseModel):
    object: int = Field(description="The map object.")
    category: str | None = Field(description="Its class's label (null: no longer in the map).")
    detections: int = Field(description="How many of the reference object's detections it took.")
    shown: bool = Field(description="Whether the map shows it.")
    counted: bool = Field(description="Whether the report counts it as the map's (shown, or ≥ min_detections when given).")
    matched: str | None = Field(description="The reference object it matched, if any.")


class FalseNegativeOut(BaseModel):
    """A reference object no map object matched, and what became of its detections."""

    reference: str = Field(description="The reference object's id.")
    category: str
    cause: str = Field(description="never-seen, filtered (its detections filtered out), removed (by a person), confusion (fused into an object of another class), below-threshold (fused into an object the map does not show: below γ or the existence threshold), merged (into an object that matched another reference object), misplaced (fused into an object of its class beyond the criterion), gone.")
    explanation: str = Field(description="The cause in a few words, e.g. 'seen 3 times but filtered: low score', 'fused into #4, a couch'.")
    detections: int = Field(description="Its detections: within the criterion distance of its box, naming its class or overlapping its footprint (a detection near several reference objects counts for one).")
    robots: list[SourceOut] = Field(description="Those detections by robot.")
    labels: list[SourceOut] = Field(description="Those detections by detected label.")
    fused: list[FusedIntoOut] = Field(description="The map objects they were fused into, most detections first.")
    filtered: dict[str, int] = Field(description="Those filtered out, counted by reason (low-score, too-far, unknown-category, removed, …).")
    other_detections: int = Field(description="Detections near its box taken for other things (another reference object, another label and little overlap).")
    first_seen: float | None = Field(description="Unix time of the first of its detections.")
    last_seen: float | None = Field(description="Unix time of the last of its detections.")

    @classmethod
    def of(cls, e: FalseNegative) -> FalseNegativeOut:
        return cls(
            reference=e.reference, category=e.category, cause=e.cause, explanation=e.explanation, detections=e.detections,
            robots=SourceOut.all_of(e.robots), labels=SourceOut.all_of(e.labels),
            fused=[FusedIntoOut(object=f.object, category=f.category, detections=f.detections, shown=f.shown, counted=f.counted, matched=f.matched) for f in e.fused],
            filtered=e.filtered, other_detections=e.other_detections, first_seen=e.first_seen, last_seen=e.last_seen,
        )


class CausesOut(BaseModel):
    false_positives: dict[str, int] = Field(description="Wrong map objects counted by cause, most first.")
    false_negatives: dict[str, int] = Field(description="Undetected reference objects counted by cause, most first.")


class ErrorsOut(BaseModel):
    """Where the errors under the distance criterion come from, traced back to the stored detections."""

    criterion: str = Field(description="The criterion the errors are those of: 'distance' (the paper's).")
    causes: CausesOut = Field(description="The summary: false positives and false negatives counted by cause.")
    false_positives: list[FalsePositiveOut] = Field(description="Each wrong map object (by id), what built it and why it is wrong.")
    false_negatives: list[FalseNegativeOut] = Field(description="Each undetected reference object, what became of its detections and why.")

    @classmethod
    def of(cls, errors: Errors) -> ErrorsOut:
        return cls(
            criterion="distance",
            causes=CausesOut(false_positives=errors.false_positive_causes, false_negatives=errors.false_negative_causes),
            false_positives=[FalsePositiveOut.of(e) for e in errors.false_positives],
            false_negatives=[FalseNegativeOut.of(e) for e in errors.false_negatives],
        )


ERRORS_EXAMPLE = {
    "criterion": "distance",
    "causes": {"false_positives": {"phantom": 1, "duplicate": 1}, "false_negatives": {"filtered": 2, "never-seen": 1}},
    "false_positives": [{
        "object": 12, "category": "vase", "cause": "phantom", "explanation": "a phantom: seen by one robot only (giraff-1), 3 times",
        "reference": None, "duplicate_of": None, "detections": 3,
        "robots": [{"name": "giraff-1", "detections": 3, "mean_score": 0.86, "first_seen": 1607510400.2, "last_seen": 1607510402.9}],
        "labels": [{"name": "vase", "detections": 3, "mean_score": 0.86, "first_seen": 1607510400.2, "last_seen": 1607510402.9}],
        "first_seen": 1607510400.2, "last_seen": 1607510402.9,
    }],
    "false_negatives": [{
        "reference": "bottle_0", "category": "bottle", "cause": "filtered", "explanation": "seen 4 times but filtered: low score",
        "detections": 4, "robots": [{"name": "giraff-1", "detections": 4, "mean_score": 0.55, "first_seen": 1607510410.0, "last_seen": 1607510413.0}],
        "labels": [{"name": "bottle", "detections": 4, "mean_score": 0.55, "first_seen": 1607510410.0, "last_seen": 1607510413.0}],
        "fused": [], "filtered": {"low-score": 4}, "other_detections": 0, "first_seen": 1607510410.0, "last_seen": 1607510413.0,
    }],
}


class ReportOut(BaseModel):
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [{
                "map": "anto", "reference": "ground truth", "detections": 412, "map_objects": 9, "reference_objects": 10,
                "min_detections": 2,
                "distance": {"criterion": "distance", "threshold": 0.2, "right": 7, "wrong": 2, "duplicates": 1, "detected": 7,
                             "undetected": 3, "precision": 0.778, "recall": 0.7, "f1": 0.737},
                "iou": {"criterion": "iou", "threshold": 0.25, "right": 6, "wrong": 3, "duplicates": 0, "detected": 6,
                        "undetected": 4, "precision": 0.667, "recall": 0.6, "f1": 0.632},
                "objects": [], "references": [], "rooms": None, "room_accuracy": None, "errors": ERRORS_EXAMPLE, "svg": None, "explain": None,
            }]
        }
    )
    map: str
    reference: str
    detections: int = Field(description="Every detection the map recorded, filtered ones included.")
    map_objects: int = Field(description="Objects counted as the map's (count ≥ min_detections, default γ).")
    reference_objects: int
    min_detections: int
    distance: ScoreOut
    iou: ScoreOut
    objects: list[ReportObjectOut]
    references: list[ReferenceObjectOut]
    rooms: list[RoomReportOut] | None
    room_accuracy: float | None
    errors: ErrorsOut = Field(description="Where the errors come from: for each wrong map object what built it (its detections by robot and label) and a cause; for each undetected reference object what became of its detections (fused into which objects, filtered out why) and a cause; and both counted by cause.")
    svg: str | None = Field(None, description="With plot=true: an SVG of the rooms, the reference and map boxes, and the matches.")
    explain: list[QueryRunOut] | None = None

    @classmethod
    def of(cls, report: Report, svg: str | None, explain: bool) -> ReportOut:
        return cls(
            map=report.map_id,
            reference=report.reference,
            detections=report.detections,
            map_objects=report.map_objects,
            reference_objects=report.reference_objects,
            min_detections=report.min_detections,
            distance=ScoreOut.of(report.distance),
            iou=ScoreOut.of(report.iou),
            objects=[
                ReportObjectOut(
                    **ObjectOut.of(e.object).model_dump(), nearest_reference=e.nearest_reference, nearest_distance=e.nearest_distance,
                    match_distance=e.match_distance, match_iou=e.match_iou, iou=e.iou,
                )
                for e in report.objects
            ],
            references=[
                ReferenceObjectOut(
                    id=e.reference.id, category=e.reference.category,
                    position=Position(x=e.reference.box.x, y=e.reference.box.y, z=e.reference.box.z), yaw=e.reference.box.yaw,
                    size=Size(x=e.reference.box.sx, y=e.reference.box.sy, z=e.reference.box.sz), room=e.reference.room,
                    nearest_object=e.nearest_object, nearest_distance=e.nearest_distance, match_distance=e.match_distance, match_iou=e.match_iou,
                )
                for e in report.references
            ],
            rooms=None if report.rooms is None else [RoomReportOut(id=r.id, category=r.category, mapped=r.mapped, source=r.source, right=r.right) for r in report.rooms],
            room_accuracy=report.room_accuracy,
            errors=ErrorsOut.of(report.errors),
            svg=svg,
            explain=QueryRunOut.all_of(report.trace) if explain else None,
        )


def ground_truth_references(truth: GroundTruthIn, objects: Vocabulary, rooms: Vocabulary) -> tuple[list[ReferenceObject], list[ReferenceRoom]]:
    """The ground truth's objects and rooms with their classes; InvalidInput names the first unknown category."""
    references = []
    for o in truth.objects:
        class_iri = objects.resolve(o.category)
        if class_iri is None:
            hint = ", ".join(objects.suggest(o.category)) or "no close label"
            raise InvalidInput(f"ground-truth object {o.id!r}: unknown category {o.category!r}; did you mean: {hint}")
        box = Box(o.position.x, o.position.y, o.position.z, o.yaw, o.size.x, o.size.y, o.size.z)
        references.append(ReferenceObject(o.id, class_iri, objects.label(class_iri), box, o.room))
    reference_rooms = []
    for r in truth.rooms:
        class_iri = rooms.resolve(r.category)
        if class_iri is None:
            hint = ", ".join(rooms.suggest(r.category)) or ", ".join(rooms.labels)
            raise InvalidInput(f"ground-truth room {r.id!r}: unknown room category {r.category!r}; did you mean: {hint}")
        reference_rooms.append(ReferenceRoom(r.id, class_iri, rooms.label(class_iri)))
    return references, reference_rooms


def _finish(service: Service, report: Report, plot: bool, explain: bool) -> ReportOut:
    svg = None
    if plot:
        layout = read_layout(service.kb, require_map(service.kb, report.map_id, Trace()), Trace())
        svg = report_svg(report, layout)
    return ReportOut.of(report, svg, explain)


MaxDistance = Query(DEFAULT_MAX_DISTANCE, gt=0.0, le=100.0, description="Distance criterion: boxes' nearest points closer than this, metres.")
MinIou = Query(DEFAULT_MIN_IOU, gt=0.0, le=1.0, description="IoU criterion: footprint IoU at least this.")
MinDetections = Query(None, ge=1, le=1_000_000, description="Objects counted as the map's (default: its γ, the objects it shows).")
Plot = Query(False, description="Include an SVG plot of map against reference.")
Explain = Query(False, description="Include the SPARQL the answer ran.")


@router.post("/maps/{map_id}/report", response_model=ReportOut, summary="Map quality against ground truth", openapi_extra={"requestBody": {"content": {"application/json": {"example": GT_EXAMPLE}}}})
def report_against_ground_truth(
    truth: GroundTruthIn,
    map_id: str = MapId,
    max_distance: float = MaxDistance,
    min_iou: float = MinIou,
    min_detections: int | None = MinDetections,
    plot: bool = Plot,
    explain: bool = Explain,
    service: Service = Depends(get_service),
) -> ReportOut:
    """Detections, right, wrong, detected and undetected objects, precision (the paper's success), recall and F1 under
    the distance and IoU criteria, with one-to-one matching; per object its nearest same-class reference; rooms; and
    where the errors come from (`errors`): what built each wrong object, what became of each undetected one's detections."""
    references, rooms = ground_truth_references(truth, service.objects, service.ingestion.room_categories)
    report = build_report(
        service.kb, service.objects, service.ingestion.room_categories, map_id, references,
        reference_rooms=rooms, max_distance=max_distance, min_iou=min_iou, min_detections=min_detections,
    )
    return _finish(service, report, plot, explain)


@router.get("/maps/{map_id}/report", response_model=ReportOut, summary="Compare two saved maps")
def report_against_map(
    map_id: str = MapId,
    against: str = Query(..., min_length=1, max_length=64, description="The other map, taken as the reference (its objects shown at its γ)."),
    reference_min_detections: int | None = Query(None, ge=1, le=1_000_000, description="The other map's objects counted (default: its γ)."),
    max_distance: float = MaxDistance,
    min_iou: float = MinIou,
    min_detections: int | None = MinDetections,
    plot: bool = Plot,
    explain: bool = Explain,
    service: Service = Depends(get_service),
) -> ReportOut:
    """The same report, with another saved map's objects as the reference."""
    trace = Trace()
    references = map_as_reference(service.kb, service.objects, against, reference_min_detections, trace)
    report = build_report(
        service.kb, service.objects, service.ingestion.room_categories, map_id, references,
        reference_name=f"map {against}", max_distance=max_distance, min_iou=min_iou, min_detections=min_detections, trace=trace,
    )
    return _finish(service, report, plot, explain)
