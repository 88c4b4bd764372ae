"""Prior knowledge about where objects are: P(room category | object class), read from `ontologies/priors.ttl`.

The same shape comes from the upstream ViMantic ontology's `isIn some Room` restrictions (`reasoning.upstream`),
so both room models run on either source.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from kb.store import KnowledgeBase


@dataclass(frozen=True)
class Priors:
    """Room priors by object class IRI: {class: {category: likelihood}}, each summing to 1.

    >>> priors = Priors({"urn:Toilet": {"urn:Bathroom": 1.0}})
    >>> priors.for_class("urn:Toilet", {"urn:Toilet": frozenset({"urn:Toilet", "urn:Object"})})
    {'urn:Bathroom': 1.0}
    """

    room: Mapping[str, Mapping[str, float]]
    rationale: Mapping[tuple[str, str], str] = field(default_factory=dict)
    source: str = "ontologies/priors.ttl"
    categories: tuple[str, ...] = ()
    """The room categories the priors know, in a fixed order (all categories of `room` when not given)."""

    def __post_init__(self) -> None:
        if not self.categories:
            found = sorted({c for likelihoods in self.room.values() for c in likelihoods})
            object.__setattr__(self, "categories", tuple(found))

    def for_class(self, class_iri: str, ancestors: Mapping[str, frozenset[str]]) -> Mapping[str, float] | None:
        """The likelihoods of a class, or of its most specific superclass that has priors; None when none has."""
        found = self.room.get(class_iri)
        if found is not None:
            return found
        candidates = [a for a in ancestors.get(class_iri, frozenset()) if a in self.room]
        if not candidates:
            return None
        deepest = max(candidates, key=lambda a: (len(ancestors.get(a, frozenset())), a))
        return self.room[deepest]

    def found_in(self, class_iri: str, ancestors: Mapping[str, frozenset[str]]) -> frozenset[str]:
        """The categories where a class is found (likelihood above zero): ViMantic's R_c."""
        likelihoods = self.for_class(class_iri, ancestors) or {}
        return frozenset(c for c, p in likelihoods.items() if p > 0)


def load_priors(kb: KnowledgeBase) -> Priors:
    """The room priors of a store's T-box (`ontologies/priors.ttl`)."""
    room: dict[str, dict[str, float]] = {}
    rationale: dict[tuple[str, str], str] = {}
    for row in kb.select_named("reasoning", "room_priors"):
        cls, category = str(row["class"]), str(row["category"])
        room.setdefault(cls, {})[category] = float(row["likelihood"])
        if row.get("rationale"):
            rationale[(cls, category)] = str(row["rationale"])
    return Priors(room=room, rationale=rationale)
