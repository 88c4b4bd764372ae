"""The Python API other layers use: each room's category distribution, best and crisp categories, and why.

`room_categories(kb, map_id)` reads the map's current state (its objects, and the crisp categories of its
inferred graph, kept fresh by `reasoning.live`); `room_categories(kb, map_id, reasoning=reason_map(...))` reports
an in-memory reasoning instead (another ontology, or a map whose inferred graph is not kept live).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from pyoxigraph import NamedNode

from kb import vocabulary as v
from kb.iris import MapIris
from kb.ontology import Vocabulary, load_vocabulary
from kb.store import KnowledgeBase
from reasoning.closure import MapReasoning, posteriors_of, tbox_ancestors
from reasoning.consistency import ConsistencyReport, Inconsistency
from reasoning.evidence import MapEvidence, ObjectEvidence, read_evidence
from reasoning.model import THRESHOLD, Contribution, Model, Posterior
from reasoning.priors import Priors, load_priors
from reasoning.schema import Schema
from reasoning.tbox import TBox, load_tbox

INFERRED_CATEGORY = f"<{v.VM}inferredCategory>"
SHOWN = 3
"""Categories explained per room, most probable first."""


@dataclass(frozen=True)
class ObjectReason:
    """An object as a reason for a category: its evidence and what it contributed."""

    id: int
    iri: str
    category: str
    class_iri: str
    score: float
    detections: int
    confirmed: bool
    weight: float = 1.0
    """How much its class's evidence was trusted (objects of one class share one weight and contribution)."""
    contribution: float = 0.0
    """log P(evidence | room is the category) − log P(evidence | no category preferred), for its class; above 0 is for."""


@dataclass(frozen=True)
class CategoryProbability:
    category: str
    class_iri: str
    probability: float


@dataclass(frozen=True)
class CrispReason:
    """An OWL category and the confirmed objects that satisfy its axiom (Room ⊓ ∃contains.X ⊑ Category)."""

    category: str
    class_iri: str
    via: tuple[str, ...]
    """The named conditions met (e.g. vm:ContainsConfirmedToilet), as IRIs."""
    objects: tuple[ObjectReason, ...]


@dataclass(frozen=True)
class CategoryReason:
    """The objects that moved one category's probability, strongest first."""

    category: str
    class_iri: str
    probability: float
    objects: tuple[ObjectReason, ...]


@dataclass(frozen=True)
class RoomCategories:
    """What a room is, and why."""

    id: str
    iri: str
    asserted: str | None
    """The category the layout asserts (class IRI)."""
    crisp: tuple[str, ...]
    """The categories OWL entails from confirmed objects (class IRIs, most specific first)."""
    distribution: tuple[CategoryProbability, ...]
    best: CategoryProbability | None
    inferred: str | None
    """The best category once it passes the threshold (the room's vm:inferredCategory)."""
    model: str
    crisp_reasons: tuple[CrispReason, ...]
    probable_reasons: tuple[CategoryReason, ...]
    issues: tuple[Inconsistency, ...]
    categories: frozenset[str]
    """Every category the room is (asserted, crisp or inferred) and their super-categories (class IRIs)."""

    @property
    def category(self) -> str | None:
        """The room's category: asserted, else crisp (the most probable of them), else inferred."""
        if self.asserted:
            return self.asserted
        if self.crisp:
            ranked = {c.class_iri: c.probability for c in self.distribution}
            return max(self.crisp, key=lambda c: (ranked.get(c, 0.0), c))
        return self.inferred

    def is_a(self, class_iri: str) -> bool:
        """Whether the room is of this category or a sub-category of it (a master room is a bedroom)."""
        return class_iri in self.categories


def room_categories(
    kb: KnowledgeBase,
    map_id: str,
    *,
    model: Model = "bayes",
    reasoning: MapReasoning | None = None,
    report: ConsistencyReport | None = None,
    tbox: TBox | None = None,
    priors: Priors | None = None,
    threshold: float = THRESHOLD,
) -> list[RoomCategories]:
    """Every room of a map with its categories and explanations, in layout order.

    Args:
        model: the probabilistic model to report ("bayes", vimantic's; "paper", ViMantic's).
        reasoning: report this in-memory reasoning instead of the store's inferred graph.
        report: the consistency report to attach (default: the reasoning's, or none).

    Raises:
        NotFound: there is no such map.
        ValueError: an unknown model.

    >>> from ingest import Ingestion, LayoutIn
    >>> kb = KnowledgeBase.open(None)
    >>> _ = Ingestion(kb).put_map("doc", LayoutIn.model_validate({"rooms": [{"id": "r1", "polygon": [[0, 0], [3, 0], [3, 3], [0, 3]]}]})).result()
    >>> [room.id for room in room_categories(kb, "doc")]
    ['r1']
    >>> kb.close()
    """
    if reasoning is not None:
        evidence, tbox, priors = reasoning.evidence, reasoning.tbox, reasoning.priors
        report = report or reasoning.report
        types = {iri: {f"<{c}>" for c in cs} for iri, cs in reasoning.room_types().items()}
        fillers = reasoning.crisp_evidence()
    else:
        evidence = read_evidence(kb, map_id)
        tbox = tbox or load_tbox(kb)
        priors = priors or load_priors(kb)
        types, fillers = _stored_types(kb, evidence.iris)
    ancestors = tbox_ancestors(tbox)
    if reasoning is not None and reasoning.posteriors and next(iter(reasoning.posteriors.values())).model == model:
        posteriors = reasoning.posteriors
    else:
        posteriors = posteriors_of(evidence, priors, ancestors, model)
    rooms_vocabulary = load_vocabulary(kb, v.ROOM)
    objects_vocabulary = load_vocabulary(kb, v.OBJECT)
    return [
        _room(room, evidence, posteriors[room.id], types.get(room.iri, set()), fillers.get(room.iri, []), tbox.schema, ancestors,
              rooms_vocabulary, objects_vocabulary, report, threshold)
        for room in evidence.rooms
    ]


def _stored_types(kb: KnowledgeBase, iris: MapIris) -> tuple[dict[str, set[str]], dict[str, list[tuple[str, str, str]]]]:
    bindings = {"graph": NamedNode(iris.graph), "inferred": NamedNode(iris.inferred)}
    types: dict[str, set[str]] = {}
    for row in kb.select_named("reasoning", "room_types", bindings):
        c = str(row["class"])
        types.setdefault(str(row["room"]), set()).add(f"<{c}>")
    fillers: dict[str, list[tuple[str, str, str]]] = {}
    for row in kb.select_named("reasoning", "crisp_evidence", bindings):
        fillers.setdefault(str(row["room"]), []).append((str(row["condition"]), str(row["filler"]), str(row["object"])))
    return types, fillers


def _condition_categories(schema: Schema, condition: str, types: set[str], categories: set[str]) -> set[str]:
    """The categories a room of these types falls into through the named class `condition` (not a category)."""
    found = set(schema.sup.get(condition, frozenset()))
    for intersection in schema.intersections_with.get(condition, ()):
        if all(part in types for part in schema.intersections[intersection]):
            found |= schema.sup.get(intersection, frozenset())
    return {c[1:-1] for c in found if c[1:-1] in categories}


def _room(
    room,  # type: ignore[no-untyped-def]
    evidence: MapEvidence,
    result: Posterior,
    types: set[str],
    fillers: list[tuple[str, str, str]],
    schema: Schema,
    ancestors: Mapping[str, frozenset[str]],
    rooms_vocabulary: Vocabulary,
    objects_vocabulary: Vocabulary,
    report: ConsistencyReport | None,
    threshold: float,
) -> RoomCategories:
    categories = {c for c in rooms_vocabulary.preferred if c != v.ROOM}
    by_iri = {o.iri: o for o in evidence.objects}

    def reason(obj: ObjectEvidence, contribution: Contribution | None = None) -> ObjectReason:
        return ObjectReason(
            obj.id, obj.iri, objects_vocabulary.label(obj.class_iri), obj.class_iri, obj.score, obj.detections, obj.confirmed,
            contribution.weight if contribution else 1.0, round(contribution.log_ratio, 4) if contribution else 0.0,
        )

    # Crisp: the categories entailed through a named class that is not itself a category (vm:ContainsConfirmedToilet,
    # with vm:Room, is a vm:Bathroom), which leaves out those entailed by the room model's vm:inferredCategory.
    crisp: set[str] = set()
    via_condition: dict[str, set[str]] = {}
    for t in types:
        if t[1:-1] not in categories:
            found = _condition_categories(schema, t, types, categories)
            crisp |= found
            via_condition[t[1:-1]] = found
    crisp_specific = sorted(c for c in crisp if not any(o != c and c in ancestors.get(o, frozenset()) for o in crisp))
    crisp_reasons = []
    for c in crisp_specific:
        leading = [(condition, f, o) for condition, f, o in fillers if c in via_condition.get(condition, set())]
        via = sorted({condition for condition, _, _ in leading})
        objects = tuple(reason(by_iri[o]) for o in sorted({o for _, _, o in leading}) if o in by_iri)
        crisp_reasons.append(CrispReason(rooms_vocabulary.label(c), c, tuple(via), objects))
    distribution = tuple(CategoryProbability(rooms_vocabulary.label(c), c, round(p, 4)) for c, p in result.distribution)
    inferred = result.inferred(threshold)
    probable = tuple(
        CategoryReason(
            rooms_vocabulary.label(c), c, round(p, 4),
            tuple(reason(obj, contribution) for contribution in result.contributions.get(c, ()) if contribution.log_ratio > 0 for obj in contribution.objects),
        )
        for c, p in result.distribution[:SHOWN]
    )
    known = {c for c in (room.asserted, inferred, *crisp_specific) if c}
    closed = frozenset(a for c in known for a in ancestors.get(c, frozenset({c})) if a in categories or a == c)
    issues = tuple(report.about(room.iri)) if report is not None else ()
    for obj in room.objects:
        if report is not None:
            issues += tuple(i for i in report.about(obj.iri) if i not in issues)
    return RoomCategories(
        id=room.id,
        iri=room.iri,
        asserted=room.asserted,
        crisp=tuple(crisp_specific),
        distribution=distribution,
        best=distribution[0] if distribution else None,
        inferred=inferred,
        model=result.model,
        crisp_reasons=tuple(crisp_reasons),
        probable_reasons=probable,
        issues=issues,
        categories=closed,
    )
