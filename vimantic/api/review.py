"""The review list: `GET /maps/{map}/review` (a plugin; see `vimantic.plugins`)."""

from __future__ import annotations

from fastapi import APIRouter, Depends, Query
from pydantic import BaseModel, ConfigDict, Field

from queries.review import ReviewResult, review
from vimantic.api.deps import get_service
from vimantic.api.maps import MapId
from vimantic.api.models import ObjectOut, QueryRunOut
from vimantic.plugins import Plugin
from vimantic.service import Service

router = APIRouter(tags=["tasks"])

PLUGIN = Plugin(
    name="review",
    summary="Uncertain objects worth revisiting (low score, few detections, conflicting labels), each with a pose to look from",
    routers=("vimantic.api.review:router",),
    commands=(("review", "vimantic.cli.review:review_command"),),
    queries=("queries/objects", "queries/filtered_detections", "queries/has_grid", "queries/grid_info", "queries/grid_image"),
)


class ConflictOut(BaseModel):
    label: str = Field(description="The other label, as the detector sent it or as the other object's class.")
    detections: int
    objects: list[int] = Field(description="Ids of the other objects these detections are part of (empty: filtered-out detections).")


class LookFromOut(BaseModel):
    x: float
    y: float
    yaw: float = Field(description="Facing the object, radians.")
    distance: float = Field(description="From the object's footprint, metres.")


class ReviewItemOut(BaseModel):
    object: ObjectOut
    shown: bool = Field(description="Whether it has at least γ detections.")
    p_real: float
    p_category: float = Field(description="n / (n + conflicting detections).")
    belief: float = Field(description="p_real · p_category; the list is ordered by it, least believed first.")
    reasons: list[str]
    conflicts: list[ConflictOut]
    look_from: LookFromOut | None = Field(description="A free pose at the viewing distance inside its room; null when none fits.")


class ReviewOut(BaseModel):
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [{
                "map": "anto", "max_score": 0.9, "max_detections": 2, "examined": 12, "via": "rooms", "explain": None,
                "items": [{
                    "object": {
                        "id": 7, "iri": "https://w3id.org/vimantic/map/anto/object/7", "category": "vase",
                        "class_iri": "https://w3id.org/vimantic/ontology#Vase", "position": {"x": 2.1, "y": 0.4, "z": 0.8}, "yaw": 0.0,
                        "size": {"x": 0.1, "y": 0.1, "z": 0.3}, "score": 0.82, "detections": 1, "first_seen": 1001.0,
                        "last_seen": 1001.0, "room": "kitchen1",
                    },
                    "shown": False, "p_real": 0.82, "p_category": 0.5, "belief": 0.41,
                    "reasons": ["low score 0.82 < 0.90", "few detections: 1 ≤ 2 (not shown: below γ = 2)", "conflicting detections: bottle ×1"],
                    "conflicts": [{"label": "bottle", "detections": 1, "objects": []}],
                    "look_from": {"x": 1.0, "y": 0.4, "yaw": 0.0, "distance": 1.0},
                }],
            }]
        }
    )
    map: str
    max_score: float
    max_detections: int
    examined: int = Field(description="Objects looked at (of the category and room asked).")
    via: str
    items: list[ReviewItemOut]
    explain: list[QueryRunOut] | None = None

    @classmethod
    def of(cls, result: ReviewResult, explain: bool) -> ReviewOut:
        return cls(
            map=result.map_id,
            max_score=result.max_score,
            max_detections=result.max_detections,
            examined=result.examined,
            via=result.via,
            items=[
                ReviewItemOut(
                    object=ObjectOut.of(i.object),
                    shown=i.shown,
                    p_real=i.p_real,
                    p_category=i.p_category,
                    belief=i.belief,
                    reasons=i.reasons,
                    conflicts=[ConflictOut(label=c.label, detections=c.detections, objects=list(c.objects)) for c in i.conflicts],
                    look_from=None if i.look_from is None else LookFromOut(x=i.look_from.x, y=i.look_from.y, yaw=i.look_from.yaw, distance=i.look_from.distance),
                )
                for i in result.items
            ],
            explain=QueryRunOut.all_of(result.trace) if explain else None,
        )


@router.get("/maps/{map_id}/review", response_model=ReviewOut, summary="Uncertain objects worth revisiting")
def review_task(
    map_id: str = MapId,
    max_score: float = Query(0.9, ge=0.0, le=1.0, description="Objects whose mean score is below this are uncertain."),
    max_detections: int | None = Query(None, ge=0, le=1_000_000, description="Objects with at most this many detections are uncertain (default γ)."),
    category: str | None = Query(None, min_length=1, max_length=100, description="Only objects of this class (subclasses included)."),
    room: str | None = Query(None, min_length=1, max_length=128, description="Only objects in this room."),
    limit: int = Query(50, ge=1, le=1000),
    view_distance: float = Query(1.0, ge=0.1, le=10.0, description="Preferred distance from the object to look from, metres."),
    robot_radius: float | None = Query(None, ge=0.0, le=5.0),
    explain: bool = Query(False, description="Include the SPARQL the answer ran."),
    service: Service = Depends(get_service),
) -> ReviewOut:
    """Objects with a low score, few detections or detections of other labels overlapping them, least believed first,
    each with a free pose inside its room at the viewing distance, facing it."""
    result = review(
        service.kb, service.objects, map_id, max_score=max_score, max_detections=max_detections, category=category, room=room,
        limit=limit, view_distance=view_distance, robot_radius=robot_radius,
    )
    return ReviewOut.of(result, explain)
