"""Rooms: `GET /maps/{map}/rooms` (categories, probabilities and why), `POST /maps/{map}/rooms` (the same under
another ontology, e.g. the original ViMantic one), `POST /maps/{map}/reason` (rebuild the inferred graph).

This module's `lifespan` keeps every map's inferred graph fresh (`reasoning.LiveReasoning`), unless the service
already carries one as `service.reasoning`.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import AsyncIterator

from fastapi import APIRouter, Depends, FastAPI, Query, Request
from pydantic import BaseModel, Field

from kb.errors import InvalidInput
from kb.store import KnowledgeBase
from reasoning import (
    MODELS,
    THRESHOLD,
    ConsistencyReport,
    LiveReasoning,
    RoomCategories,
    UnsupportedOntology,
    close_tbox,
    reason_map,
    replace_inferred,
    room_categories,
)
from reasoning.evidence import read_evidence
from reasoning.rooms import ObjectReason
from reasoning.tbox import store_tbox
from reasoning.upstream import load_ontology
from vimantic.api.auth import require_writer
from vimantic.api.deps import committed, get_service
from vimantic.api.maps import MapId
from vimantic.service import Service

router = APIRouter(tags=["rooms"])
ModelQuery = Query("bayes", description="The room model: 'bayes' (vimantic's) or 'paper' (ViMantic's, for comparison).", pattern="^(bayes|paper)$")
MAX_ONTOLOGY_BYTES = 4 * 1024 * 1024
ONTOLOGY_TYPES = ("application/rdf+xml", "text/turtle", "application/n-triples", "application/owl+xml", "application/xml", "text/xml")


# ------------------------------------------------------------------------------------------- response models
class CategoryOut(BaseModel):
    category: str = Field(description="The category's label, e.g. 'bathroom'.")
    class_iri: str
    probability: float


class ObjectReasonOut(BaseModel):
    id: int
    iri: str
    category: str
    score: float
    detections: int
    confirmed: bool = Field(description="detections >= γ and score >= the map's threshold (vm:ConfirmedObject).")
    weight: float = Field(description="How much its class's evidence was trusted (probabilistic model).")
    contribution: float = Field(description="Log-likelihood ratio its class gave the category; above 0 is for it.")

    @classmethod
    def of(cls, r: ObjectReason) -> ObjectReasonOut:
        return cls(id=r.id, iri=r.iri, category=r.category, score=r.score, detections=r.detections, confirmed=r.confirmed,
                   weight=round(r.weight, 4), contribution=r.contribution)


class CrispReasonOut(BaseModel):
    category: str
    class_iri: str
    via: list[str] = Field(description="The OWL conditions met, e.g. vm:ContainsConfirmedToilet.")
    objects: list[ObjectReasonOut]


class ProbableReasonOut(BaseModel):
    category: str
    class_iri: str
    probability: float
    objects: list[ObjectReasonOut]


class ExplanationOut(BaseModel):
    crisp: list[CrispReasonOut]
    probabilistic: list[ProbableReasonOut] = Field(description="The most probable categories and the objects that raised them.")


class IssueOut(BaseModel):
    rule: str = Field(description="The OWL 2 RL rule violated, e.g. cax-dw (disjoint classes).")
    message: str
    resources: list[str]
    terms: list[str]


class RoomCategoriesOut(BaseModel):
    id: str
    iri: str
    category: str | None = Field(description="The room's category: asserted, else crisp (OWL), else inferred.")
    category_iri: str | None
    asserted: str | None
    crisp: list[str] = Field(description="Categories OWL entails from confirmed objects (labels).")
    inferred: str | None = Field(description="The best category once its probability passes the threshold.")
    best: CategoryOut | None
    distribution: list[CategoryOut]
    explanation: ExplanationOut
    issues: list[IssueOut]


class RoomsOut(BaseModel):
    map: str
    model: str
    threshold: float
    consistent: bool | None = Field(description="Whether the map's closure is consistent (None: not checked yet).")
    ontology: str | None = Field(None, description="The extra ontology the answer was computed with, if any.")
    rooms: list[RoomCategoriesOut]
    issues: list[IssueOut]


class ReasonOut(BaseModel):
    map: str
    asserted: int = Field(description="Statements of the map graph.")
    inferred: int = Field(description="Statements written to the inferred graph.")
    seconds: dict[str, float]
    consistent: bool
    issues: list[IssueOut]


def _issue(i) -> IssueOut:  # type: ignore[no-untyped-def]
    return IssueOut(rule=i.rule, message=i.message, resources=list(i.resources), terms=list(i.terms))


def rooms_out(map_id: str, rooms: list[RoomCategories], report: ConsistencyReport | None, model: str, ontology: str | None = None) -> RoomsOut:
    """The JSON shape of a map's rooms (shared by the route and the CLI's embedded mode)."""
    labels = {c.class_iri: c.category for r in rooms for c in r.distribution}

    def label(iri: str | None) -> str | None:
        return None if iri is None else labels.get(iri, iri.rsplit("#", 1)[-1])

    out = []
    for r in rooms:
        out.append(
            RoomCategoriesOut(
                id=r.id,
                iri=r.iri,
                category=label(r.category),
                category_iri=r.category,
                asserted=label(r.asserted),
                crisp=[label(c) or c for c in r.crisp],
                inferred=label(r.inferred),
                best=None if r.best is None else CategoryOut(category=r.best.category, class_iri=r.best.class_iri, probability=r.best.probability),
                distribution=[CategoryOut(category=c.category, class_iri=c.class_iri, probability=c.probability) for c in r.distribution],
                explanation=ExplanationOut(
                    crisp=[CrispReasonOut(category=c.category, class_iri=c.class_iri, via=list(c.via), objects=[ObjectReasonOut.of(o) for o in c.objects])
                           for c in r.crisp_reasons],
                    probabilistic=[ProbableReasonOut(category=c.category, class_iri=c.class_iri, probability=c.probability,
                                                     objects=[ObjectReasonOut.of(o) for o in c.objects]) for c in r.probable_reasons],
                ),
                issues=[_issue(i) for i in r.issues],
            )
        )
    return RoomsOut(
        map=map_id,
        model=model,
        threshold=THRESHOLD,
        consistent=None if report is None else report.consistent,
        ontology=ontology,
        rooms=out,
        issues=[] if report is None else [_issue(i) for i in report.issues],
    )


def rooms_with_ontology(kb: KnowledgeBase, map_id: str, data: bytes, name: str, model: str) -> RoomsOut:
    """A map's rooms reasoned in memory with an extra ontology (aligned and with its priors when it is ViMantic's).

    Raises:
        InvalidInput: the ontology is not RDF, or uses constructs the reasoner does not follow.
    """
    extra = load_ontology(data, name)
    try:
        tbox = close_tbox([*store_tbox(kb), *extra.triples])
    except UnsupportedOntology as error:
        raise InvalidInput(str(error)) from error
    reasoning = reason_map(kb, map_id, tbox=tbox, priors=extra.priors, model=model)  # type: ignore[arg-type]
    rooms = room_categories(kb, map_id, model=model, reasoning=reasoning)  # type: ignore[arg-type]
    return rooms_out(map_id, rooms, reasoning.report, model, name)


def rebuild(kb: KnowledgeBase, map_id: str) -> ReasonOut:
    """Reason over a map from scratch and replace its inferred graph (waits for the commit)."""
    started = time.perf_counter()
    reasoning = reason_map(kb, map_id)
    count = replace_inferred(kb, map_id, reasoning.output()).result()
    seconds = {k: round(s, 4) for k, s in reasoning.seconds.items()}
    seconds["total"] = round(time.perf_counter() - started, 4)
    return ReasonOut(map=map_id, asserted=reasoning.asserted, inferred=count, seconds=seconds,
                     consistent=reasoning.report.consistent, issues=[_issue(i) for i in reasoning.report.issues])


# ------------------------------------------------------------------------------------------- live reasoning
def live_reasoning(app: FastAPI) -> LiveReasoning:
    """The app's live reasoner (the service's own when it has one), made on first use."""
    service: Service = app.state.service
    own = getattr(service, "reasoning", None)
    if isinstance(own, LiveReasoning):
        return own
    live: LiveReasoning | None = getattr(app.state, "live_reasoning", None)
    if live is None:
        live = app.state.live_reasoning = service.reasoning = LiveReasoning(service.kb, service.ingestion)
    return live


@contextlib.asynccontextmanager
async def lifespan(app: FastAPI) -> AsyncIterator[None]:
    live = live_reasoning(app)
    # Close the T-box now (about a second of owlrl), not inside the first write job, which would stall ingestion.
    await asyncio.to_thread(lambda: live.tbox)
    # Bring every map's inferred graph up to date with the store (a previous process may have stopped between an
    # ingest and its reasoning): one rebuild per map, in the reasoner's thread, while the service already answers
    # (a 100k-detection map takes about 20 s; `settled()` waits for it, and so do the reasoning jobs of new writes).
    for map_id in app.state.service.maps():
        live.refresh(map_id)
    try:
        yield
    finally:
        if getattr(app.state, "live_reasoning", None) is live:
            live.close()
            app.state.live_reasoning = None
            if app.state.service.reasoning is live:
                app.state.service.reasoning = None


# ------------------------------------------------------------------------------------------- routes
@router.get("/maps/{map_id}/rooms", response_model=RoomsOut, summary="Rooms with their category distribution, inferred category and why")
def get_rooms(request: Request, map_id: str = MapId, model: str = ModelQuery, service: Service = Depends(get_service)) -> RoomsOut:
    """Crisp categories come from the map's inferred graph (OWL 2 RL over confirmed objects); the distribution from
    the room model over the objects' classes, scores and counts; `issues` from the last consistency check."""
    live = live_reasoning(request.app)
    rooms = room_categories(service.kb, map_id, model=model, report=live.report(map_id), tbox=live.tbox, priors=live.priors)  # type: ignore[arg-type]
    return rooms_out(map_id, rooms, live.report(map_id), model)


@router.post(
    "/maps/{map_id}/rooms",
    response_model=RoomsOut,
    dependencies=[Depends(require_writer)],
    summary="Rooms reasoned with another ontology (e.g. ViMantic's SemanticMap.owl), in memory",
    openapi_extra={"requestBody": {"content": {t: {"schema": {"type": "string"}} for t in ONTOLOGY_TYPES}}},
)
async def post_rooms(request: Request, map_id: str = MapId, model: str = ModelQuery, service: Service = Depends(get_service)) -> RoomsOut:
    """The body is an ontology document (RDF/XML or Turtle). Nothing is written: the map's own inferred graph keeps
    following vimantic's T-box. The original ViMantic ontology is aligned with vimantic's and its `isIn some Room`
    restrictions are used as the priors. A token is needed when the service has one (the closure costs seconds)."""
    data = await request.body()
    if not data.strip():
        raise InvalidInput("POST an ontology document (RDF/XML or Turtle) as the body")
    if len(data) > MAX_ONTOLOGY_BYTES:
        raise InvalidInput(f"the ontology is {len(data)} bytes; at most {MAX_ONTOLOGY_BYTES} are accepted")
    return await asyncio.to_thread(rooms_with_ontology, service.kb, map_id, data, "request body", model)


@router.post("/maps/{map_id}/reason", response_model=ReasonOut, dependencies=[Depends(require_writer)], summary="Rebuild a map's inferred graph from scratch")
async def post_reason(request: Request, map_id: str = MapId, service: Service = Depends(get_service)) -> ReasonOut:
    """The full OWL 2 RL closure and room model, computed again from the store and written in one transaction (the
    live reasoner keeps the graph fresh anyway; this is for checking, and after raw writes to the map graph)."""
    started = time.perf_counter()
    live = live_reasoning(request.app)
    await asyncio.to_thread(read_evidence, service.kb, map_id)  # NotFound (404) before anything is queued
    asserted, inferred = await committed(live.refresh(map_id))
    report = live.report(map_id) or ConsistencyReport()
    return ReasonOut(map=map_id, asserted=asserted, inferred=inferred, seconds={"total": round(time.perf_counter() - started, 4)},
                     consistent=report.consistent, issues=[_issue(i) for i in report.issues])


__all__ = ["MODELS", "lifespan", "rebuild", "rooms_out", "rooms_with_ontology", "router"]
