"""Consistency of a map's closure: the OWL 2 RL rules whose conclusion is `false`, as a report naming resources.

Checked: cax-dw and cax-adc (disjoint classes: Furniture, Appliance, CommonObject and Food pairwise, the room
categories pairwise), cls-nothing2, cls-com, prp-irp, prp-asyp, prp-pdw; and, with `functional=True`, prp-fp read
under the unique-name assumption that a map's minted IRIs satisfy (two values of a functional property are two
things, not one). An inconsistency is a result, never an exception.
"""

from __future__ import annotations

from dataclasses import dataclass

from reasoning.engine import Materialization
from reasoning.schema import NOTHING


@dataclass(frozen=True)
class Inconsistency:
    """One violated rule: which, what it means, and the resources (IRIs) involved."""

    rule: str
    message: str
    resources: tuple[str, ...]
    terms: tuple[str, ...] = ()
    """The classes or properties of the violated axiom (IRIs)."""


@dataclass(frozen=True)
class ConsistencyReport:
    issues: tuple[Inconsistency, ...] = ()

    @property
    def consistent(self) -> bool:
        return not self.issues

    def about(self, resource: str) -> list[Inconsistency]:
        """The inconsistencies that name `resource` (an IRI)."""
        return [i for i in self.issues if resource in i.resources]


def _iri(term: str) -> str:
    return term[1:-1] if term.startswith("<") else term


def _local(term: str) -> str:
    return _iri(term).rsplit("#", 1)[-1].rsplit("/", 1)[-1]


def check(m: Materialization, *, functional: bool = False, limit: int = 1000) -> ConsistencyReport:
    """The inconsistencies of a closure (at most `limit`), T-box individuals left out."""
    schema, members = m.schema, m.members
    background = m.background_subjects
    issues: list[Inconsistency] = []

    def add(issue: Inconsistency) -> bool:
        issues.append(issue)
        return len(issues) >= limit

    for c1, c2 in schema.disjoint:
        for x in sorted((members.get(c1, set()) & members.get(c2, set())) - background):
            text = f"{_iri(x)} is both a {_local(c1)} and a {_local(c2)}, which are disjoint classes"
            if add(Inconsistency("cax-dw", text, (_iri(x),), (_iri(c1), _iri(c2)))):
                return ConsistencyReport(tuple(issues))
    for x in sorted(members.get(NOTHING, set()) - background):
        if add(Inconsistency("cls-nothing2", f"{_iri(x)} is a member of owl:Nothing", (_iri(x),), (_iri(NOTHING),))):
            return ConsistencyReport(tuple(issues))
    for c1, c2 in schema.complement:
        for x in sorted(members.get(c1, set()) & members.get(c2, set())):
            if add(Inconsistency("cls-com", f"{_iri(x)} is in {_local(c1)} and in its complement {_local(c2)}", (_iri(x),), (_iri(c1), _iri(c2)))):
                return ConsistencyReport(tuple(issues))
    for p in sorted(schema.irreflexive):
        for s, o in sorted(m.pairs.get(p, set())):
            if s == o and add(Inconsistency("prp-irp", f"{_iri(s)} is {_local(p)} itself, an irreflexive property", (_iri(s),), (_iri(p),))):
                return ConsistencyReport(tuple(issues))
    for p in sorted(schema.asymmetric):
        pairs = m.pairs.get(p, set())
        for s, o in sorted(pairs):
            if s < o and (o, s) in pairs:
                if add(Inconsistency("prp-asyp", f"{_iri(s)} and {_iri(o)} are {_local(p)} of each other, an asymmetric property", (_iri(s), _iri(o)), (_iri(p),))):
                    return ConsistencyReport(tuple(issues))
    for p1, p2 in schema.property_disjoint:
        for s, o in sorted(m.pairs.get(p1, set()) & m.pairs.get(p2, set())):
            if add(Inconsistency("prp-pdw", f"{_iri(s)} is both {_local(p1)} and {_local(p2)} {_iri(o)}, disjoint properties", (_iri(s), _iri(o)), (_iri(p1), _iri(p2)))):
                return ConsistencyReport(tuple(issues))
    if functional:
        for p in sorted(schema.functional):
            if not m.pairs.get(p):
                continue
            for s, objects in sorted(m.out(p).items()):
                if len(objects) > 1 and not s.startswith('"'):
                    values = ", ".join(sorted(objects))
                    text = f"{_iri(s)} has {len(objects)} values of the functional property {_local(p)}: {values}"
                    if add(Inconsistency("prp-fp", text, (_iri(s),), (_iri(p),))):
                        return ConsistencyReport(tuple(issues))
    return ConsistencyReport(tuple(issues))
