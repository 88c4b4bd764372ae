"""Reasoning over one whole map in memory: evidence, room model, materialised statements, closure, consistency.

The live service keeps each map's closure up to date incrementally (`reasoning.live`); this module does the same
work from scratch, for the CLI, for a request with another ontology (the upstream ViMantic one), and to rebuild
a map's inferred graph.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Mapping
from concurrent.futures import Future
from dataclasses import dataclass, field

from kb import vocabulary as v
from kb.changes import ChangeSet
from kb.iris import MapIris
from kb.store import KnowledgeBase
from reasoning.consistency import ConsistencyReport, check
from reasoning.engine import Materialization
from reasoning.evidence import MapEvidence, read_evidence
from reasoning.materialise import materialised_statements
from reasoning.model import THRESHOLD, Model, Posterior, posterior
from reasoning.priors import Priors, load_priors
from reasoning.tbox import TBox, load_tbox
from reasoning.terms import Triple3, graph_triples, line


def tbox_ancestors(tbox: TBox) -> dict[str, frozenset[str]]:
    """For each named class of the T-box, itself and its named superclasses (IRIs)."""
    named: dict[str, frozenset[str]] = {}
    for c, sups in tbox.schema.sup.items():
        if c.startswith("<"):
            named[c[1:-1]] = frozenset({c[1:-1], *(d[1:-1] for d in sups if d.startswith("<"))})
    return named


def posteriors_of(evidence: MapEvidence, priors: Priors, ancestors: Mapping[str, frozenset[str]], model: Model = "bayes") -> dict[str, Posterior]:
    """Each room's posterior, by room id."""
    return {room.id: posterior(room, priors, ancestors, model, gamma=evidence.settings.gamma) for room in evidence.rooms}


@dataclass
class MapReasoning:
    """A map reasoned in memory: what went in, what came out, and how long each part took."""

    map_id: str
    tbox: TBox
    priors: Priors
    evidence: MapEvidence
    posteriors: dict[str, Posterior]
    materialization: Materialization
    materialised: list[Triple3]
    report: ConsistencyReport
    asserted: int
    seconds: dict[str, float] = field(default_factory=dict)

    @property
    def iris(self) -> MapIris:
        return self.evidence.iris

    def output(self) -> set[Triple3]:
        """The statements of the map's inferred graph."""
        return self.materialization.output()

    def room_types(self) -> dict[str, set[str]]:
        """For each room IRI, the named classes it has in the closure (IRIs)."""
        members = self.materialization.members
        rooms = {f"<{r.iri}>": r.iri for r in self.evidence.rooms}
        found: dict[str, set[str]] = {iri: set() for iri in rooms.values()}
        for c, subjects in members.items():
            if c.startswith("<"):
                for node in subjects & rooms.keys():
                    found[rooms[node]].add(c[1:-1])
        return found

    def crisp_evidence(self) -> dict[str, list[tuple[str, str, str]]]:
        """For each room IRI, the (condition, filler, object) triples of the named ∃vm:contains conditions it meets."""
        m = self.materialization
        contains = f"<{v.VM}contains>"
        found: dict[str, list[tuple[str, str, str]]] = {}
        if not m.pairs.get(contains):
            return found
        out = m.out(contains)
        rooms = {f"<{r.iri}>" for r in self.evidence.rooms}
        for restriction, steps in m.schema.svf_by_restriction.items():
            conditions = [c for c in m.schema.sup.get(restriction, frozenset()) if c.startswith("<") and restriction in m.schema.sup.get(c, frozenset())]
            for p, filler in steps:
                if p != contains:
                    continue
                for condition in conditions:
                    for room in m.members.get(condition, set()) & rooms:
                        for obj in sorted(out.get(room, set())):
                            if obj in m.members.get(filler, set()):
                                found.setdefault(room[1:-1], []).append((condition[1:-1], filler[1:-1], obj[1:-1]))
        return found


def reason_map(
    kb: KnowledgeBase,
    map_id: str,
    *,
    tbox: TBox | None = None,
    priors: Priors | None = None,
    model: Model = "bayes",
    threshold: float = THRESHOLD,
    functional: bool = True,
) -> MapReasoning:
    """Reason over a map from scratch, in memory (nothing is written).

    Args:
        tbox: the T-box to use (default: the store's, see `reasoning.tbox.load_tbox`).
        priors: the room priors (default: the store's `priors.ttl`).
        model: the room model whose results are materialised ("bayes" or "paper").
        functional: also report functional properties with two values (prp-fp).

    Raises:
        NotFound: there is no such map.
    """
    seconds: dict[str, float] = {}
    started = time.perf_counter()
    evidence = read_evidence(kb, map_id)
    tbox = tbox or load_tbox(kb)
    priors = priors or load_priors(kb)
    seconds["tbox"] = time.perf_counter() - started
    ancestors = tbox_ancestors(tbox)
    posteriors = posteriors_of(evidence, priors, ancestors, model)
    materialised = materialised_statements(evidence, posteriors, threshold)
    started = time.perf_counter()
    abox = graph_triples(kb.store, evidence.iris.graph)
    seconds["read"] = time.perf_counter() - started
    started = time.perf_counter()
    materialization = Materialization(tbox.schema, tbox.closure)
    materialization.load(abox, materialised)
    seconds["closure"] = time.perf_counter() - started
    started = time.perf_counter()
    report = check(materialization, functional=functional)
    seconds["consistency"] = time.perf_counter() - started
    return MapReasoning(map_id, tbox, priors, evidence, posteriors, materialization, materialised, report, len(abox), seconds)


def inferred_lines(statements: Iterable[Triple3]) -> list[str]:
    """N-Triples lines of the inferred graph, in a stable order."""
    return sorted(line(t) for t in statements)


def replace_inferred(kb: KnowledgeBase, map_id: str, statements: Iterable[Triple3]) -> Future[int]:
    """Replace a map's inferred graph with `statements`, atomically (one transaction); resolves to their count."""
    iris = MapIris.of(map_id)
    lines = inferred_lines(statements)

    def job(changes: ChangeSet) -> int:
        changes.drop_graph(iris.inferred)
        changes.insert(iris.inferred, lines)
        return len(lines)

    return kb.writer.submit(job)
