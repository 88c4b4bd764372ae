"""Request and response models of the HTTP API (they are its OpenAPI schema)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

from ingest.messages import Finite
from kb.records import Box, MapSettings
from queries import FindResult, ObjectView
from queries.explain import Trace
from queries.object_details import DetectionView, ObjectDetails


class Point(BaseModel):
    x: float
    y: float


class Position(BaseModel):
    x: float
    y: float
    z: float


class Size(BaseModel):
    x: float
    y: float
    z: float


class ObjectOut(BaseModel):
    """A fused object."""

    id: int = Field(description="The object's number in its map (`DELETE /maps/{map}/objects/{id}`).")
    iri: str
    category: str = Field(description="The label of the object's class, e.g. 'dining table'.")
    class_iri: str
    position: Position = Field(description="Box centre in the map frame, metres.")
    yaw: float = Field(description="Box heading in the map frame, radians.")
    size: Size
    score: float = Field(description="Confidence in its category: the mean score of its detections (paper mode), the posterior probability of its category (default mode).")
    detections: int = Field(description="How many detections are part of it.")
    first_seen: float = Field(description="Unix time of its first detection.")
    last_seen: float = Field(description="Unix time of its last detection.")
    room: str | None = Field(description="The id of the room holding its centre.")
    shown: bool = Field(True, description="Whether the map shows it (paper mode: detections ≥ γ; default mode: existence ≥ the map's threshold).")
    existence: float | None = Field(None, description="Default mode: the probability that it exists.")
    categories: dict[str, float] | None = Field(None, description="Default mode: its most probable categories with their posterior probabilities.")

    @classmethod
    def of(cls, view: ObjectView) -> ObjectOut:
        return cls(
            id=view.id,
            iri=view.iri,
            category=view.category,
            class_iri=view.class_iri,
            position=_position(view.box),
            yaw=view.box.yaw,
            size=Size(x=view.box.sx, y=view.box.sy, z=view.box.sz),
            score=view.score,
            detections=view.detections,
            first_seen=view.first_seen,
            last_seen=view.last_seen,
            room=view.room,
            shown=view.shown,
            existence=view.existence,
            categories=view.categories,
        )


def _position(box: Box) -> Position:
    return Position(x=box.x, y=box.y, z=box.z)


class ObjectsOut(BaseModel):
    map: str
    count: int
    objects: list[ObjectOut]


class RejectedOut(BaseModel):
    index: int = Field(description="Position of the message in the body (0-based; the line for NDJSON).")
    error: str


class IngestOut(BaseModel):
    """What became of an ingest body; sent only once the write is in the store."""

    accepted: int
    duplicates: int = Field(description="Messages whose (robot, seq) was already stored: acknowledged, ignored.")
    rejected: list[RejectedOut]
    detections: int = 0
    fused: int = Field(0, description="Detections that became part of an object.")
    filtered: dict[str, int] = Field(default_factory=dict, description="Detections filtered out, by reason.")
    objects_created: int = 0


class MapPutOut(BaseModel):
    map: str
    created: bool
    rooms: int
    doors: int


class CameraOut(BaseModel):
    yaw: float
    z: float
    hfov: float
    vfov: float
    min_range: float
    max_range: float


class SettingsOut(BaseModel):
    min_score: float
    max_distance: float
    merge_distance: float
    gamma: int
    mode: str = Field("default", description="'default' (fusion with label distributions, noise-aware association, existence) or 'paper'.")
    existence_threshold: float = Field(0.8, description="Default mode: objects show once their existence probability reaches this.")
    fusion_min_score: float = 0.4
    fusion_max_distance: float = 4.0
    negative_evidence: bool = True
    camera: CameraOut | None = Field(None, description="The camera of robots that send none (for negative evidence).")

    @classmethod
    def of(cls, settings: MapSettings) -> SettingsOut:
        camera = settings.camera
        return cls(
            min_score=settings.min_score, max_distance=settings.max_distance, merge_distance=settings.merge_distance,
            gamma=settings.gamma, mode=settings.mode, existence_threshold=settings.existence_threshold,
            fusion_min_score=settings.fusion_min_score, fusion_max_distance=settings.fusion_max_distance,
            negative_evidence=settings.negative_evidence,
            camera=None if camera is None else CameraOut(
                yaw=camera.yaw, z=camera.z, hfov=camera.hfov, vfov=camera.vfov, min_range=camera.min_range, max_range=camera.max_range
            ),
        )


class RoomOut(BaseModel):
    id: str
    polygon: list[tuple[float, float]]
    category: str | None


class DoorOut(BaseModel):
    rooms: tuple[str, str]
    at: tuple[float, float]


class MapCounts(BaseModel):
    rooms: int
    robots: int
    objects: int
    detections: int
    frames: int


class MapOut(BaseModel):
    map: str
    settings: SettingsOut
    rooms: list[RoomOut]
    doors: list[DoorOut]
    counts: MapCounts


class MapListOut(BaseModel):
    maps: list[str]


class PointIn(BaseModel):
    """A point in the map frame, metres."""

    model_config = ConfigDict(extra="forbid")
    x: Finite
    y: Finite
    z: Finite = 0.0


class QueryRunOut(BaseModel):
    """One SPARQL query a task ran: re-run it with the bindings substituted (never formatted in) to audit an answer."""

    name: str = Field(description="The `.rq` file, as `<package>/<name>`.")
    query: str
    bindings: dict[str, str] = Field(description="Each bound variable and its value as an N-Triples term.")
    rows: int = Field(description="How many rows it answered (ASK: 1 true, 0 false).")

    @classmethod
    def all_of(cls, trace: Trace) -> list[QueryRunOut]:
        return [cls(name=e.name, query=e.query, bindings=e.bindings, rows=e.rows) for e in trace.entries]


Name = Annotated[str, Field(min_length=1, max_length=128)]


class FindObjectIn(BaseModel):
    """Find objects of a category, from a robot's last pose or from a point, ranked by expected cost."""

    model_config = ConfigDict(
        extra="forbid",
        populate_by_name=True,
        json_schema_extra={
            "examples": [
                {"category": "bottle", "robot": "giraff-1", "limit": 3},
                {"category": "cup", "from": {"x": 1.0, "y": 2.5}, "room": "kitchen1", "explain": True},
            ]
        },
    )
    category: Annotated[str, Field(min_length=1, max_length=100, description="A class label; subclasses included.")]
    robot: Name | None = Field(None, description="Start from this robot's last pose.")
    from_: Annotated[PointIn | None, Field(alias="from", description="Start from this point (map frame).")] = None
    room: Name | None = Field(None, description="Only candidates (and places) in this room of the layout.")
    limit: Annotated[int, Field(ge=1, le=1000)] = 5
    min_score: Annotated[float, Field(ge=0.0, le=1.0)] = 0.0
    min_detections: Annotated[int | None, Field(ge=1, le=1_000_000, description="Default: the map's γ.")] = None
    miss_penalty: Annotated[
        float, Field(ge=0.0, le=1e6, allow_inf_nan=False, description="Metres an object that is not there costs (wasted trip).")
    ] = 10.0
    independence: Annotated[
        float, Field(ge=0.0, le=1.0, allow_inf_nan=False, description="How much repeated detections count as independent evidence.")
    ] = 0.5
    robot_radius: Annotated[
        float | None, Field(ge=0.0, le=5.0, allow_inf_nan=False, description="Inflation of the occupancy grid; default: the grid's.")
    ] = None
    explain: bool = Field(False, description="Include the SPARQL the answer ran, with its bindings.")


class CandidateOut(ObjectOut):
    distance: float = Field(description="Straight-line planar distance from the start, metres.")
    path_length: float | None = Field(description="Length of the path from the start over `via`, metres; null: unreachable.")
    p_real: float = Field(description="Chance that the object is real: 1 − (1 − score)^(1 + independence·(detections − 1)).")
    expected_cost: float | None = Field(description="path_length + (1 − p_real) · miss_penalty, metres; candidates come cheapest first.")


class PlaceOut(BaseModel):
    """A likely place for an object no instance of which is known, from the priors."""

    kind: Literal["surface", "room"]
    category: str = Field(description="The surface's class ('dining table') or the room's category ('kitchen').")
    class_iri: str
    room: str | None
    position: Point = Field(description="The surface's centre, or a point well inside the room.")
    likelihood: float = Field(description="Surface: P(on it | class); room: Σ P(category | room) · P(category | class).")
    distance: float = Field(description="Straight-line distance from the start, metres.")
    path_length: float | None
    surface_id: int | None = Field(None, description="The surface object's id.")


class FindObjectOut(BaseModel):
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "category": "bottle", "class_iri": "https://w3id.org/vimantic/ontology#Bottle", "robot": "giraff-1",
                    "start": {"x": 4.5, "y": 1.0}, "via": "rooms", "miss_penalty": 10.0, "places": [], "explain": None,
                    "candidates": [{
                        "id": 2, "iri": "https://w3id.org/vimantic/map/anto/object/2", "category": "bottle",
                        "class_iri": "https://w3id.org/vimantic/ontology#Bottle", "position": {"x": 3.9, "y": 1.0, "z": 0.7},
                        "yaw": 0.0, "size": {"x": 0.08, "y": 0.08, "z": 0.25}, "score": 0.9, "detections": 2,
                        "first_seen": 1003.0, "last_seen": 1004.0, "room": "kitchen1", "distance": 0.6,
                        "path_length": 1.217, "p_real": 0.968, "expected_cost": 1.533,
                    }],
                }
            ]
        }
    )
    category: str
    class_iri: str
    robot: str | None
    start: Point = Field(description="Where the search started (the robot's last position or the given point).")
    via: str = Field(description="What path lengths were measured over: 'grid', 'rooms' or 'straight-line'.")
    miss_penalty: float
    candidates: list[CandidateOut]
    places: list[PlaceOut] = Field(description="When no candidate is known: likely places from the priors, nearest first.")
    explain: list[QueryRunOut] | None = None

    @classmethod
    def of(cls, result: FindResult, explain: bool = False) -> FindObjectOut:
        return cls(
            category=result.category,
            class_iri=result.class_iri,
            robot=result.robot,
            start=Point(x=result.start[0], y=result.start[1]),
            via=result.via,
            miss_penalty=result.miss_penalty,
            candidates=[
                CandidateOut(
                    **ObjectOut.of(c.object).model_dump(), distance=c.distance, path_length=c.path_length, p_real=c.p_real, expected_cost=c.expected_cost
                )
                for c in result.candidates
            ],
            places=[
                PlaceOut(
                    kind=p.kind,  # type: ignore[arg-type]
                    category=p.category,
                    class_iri=p.class_iri,
                    room=p.room,
                    position=Point(x=p.position[0], y=p.position[1]),
                    likelihood=p.likelihood,
                    distance=p.distance,
                    path_length=p.path_length,
                    surface_id=None if p.surface is None else p.surface.id,
                )
                for p in result.places
            ],
            explain=QueryRunOut.all_of(result.trace) if explain else None,
        )


class HealthOut(BaseModel):
    status: str
    store: str = Field(description="'disk', 'memory' or 'remote' (a SPARQL 1.1 store behind `vimantic serve --store`).")
    path: str | None = Field(description="The store directory, or the remote store's query URL.")
    maps: int
    version: str
    reasoning_pending: int = Field(
        0, description="Reasoning jobs queued or running whose inferred-graph writes are not committed yet (0: every map's "
        "inferred graph follows every committed change)."
    )
    compaction: str = Field(
        "idle", description="The on-disk store's compaction after large bulk loads: 'due' (it starts once writes pause "
        "for 2 s), 'running' (reads are slower meanwhile), or 'idle'."
    )


class DetectionOut(BaseModel):
    """One detection that is part of an object, as stored (its box in the map frame)."""

    iri: str
    robot: str
    seq: int = Field(description="The robot's message sequence number the detection came in.")
    index: int = Field(description="Its position in that message's detections.")
    label: str = Field(description="The detector's class name as sent.")
    score: float
    position: Position
    yaw: float
    size: Size
    time: float = Field(description="Unix time of its frame.")
    scores: dict[str, float] | None = Field(None, description="The detector's class distribution, when it sent one.")

    @classmethod
    def of(cls, view: DetectionView) -> DetectionOut:
        b = view.box
        return cls(
            iri=view.iri, robot=view.robot, seq=view.seq, index=view.index, label=view.label, score=view.score,
            position=_position(b), yaw=b.yaw, size=Size(x=b.sx, y=b.sy, z=b.sz), time=view.time, scores=view.scores,
        )


class ObjectDetailsOut(BaseModel):
    map: str
    object: ObjectOut
    detections_total: int = Field(description="How many stored detections are part of it.")
    detections: list[DetectionOut] = Field(description="The newest of them (at most `limit`), newest first.")

    @classmethod
    def of(cls, map_id: str, details: ObjectDetails) -> ObjectDetailsOut:
        return cls(
            map=map_id,
            object=ObjectOut.of(details.object),
            detections_total=details.detections_total,
            detections=[DetectionOut.of(d) for d in details.detections],
        )
