"""The T-box side of reasoning: owlrl's closure of the ontology, computed once and compiled into rules.

owlrl is slow on data but quick enough on an ontology (about a second for vimantic's), so the T-box is closed
with owlrl itself — the reference semantics — and only the A-box goes through the compiled rules of
`reasoning.engine`. The closure is cached per process under a digest of the ontology that does not depend on
blank-node labels (each store gives the T-box's blank nodes labels of its own), and translated to the labels of
the store at hand, so that the inferred graph's `?room a _:restriction` statements name the T-box's own nodes.
"""

from __future__ import annotations

import hashlib
import logging
import threading
from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import owlrl
import rdflib

from kb import vocabulary as v
from kb.store import KnowledgeBase
from reasoning import tbox_cache
from reasoning.schema import Schema, compile_schema
from reasoning.terms import Triple3, from_rdflib, graph_triples, is_literal, rdflib_graph

log = logging.getLogger(__name__)

SAME_AS = f"<{v.OWL}sameAs>"
ERROR_CLASS = "<http://www.daml.org/2002/03/agents/agent-ont#ErrorMessage>"
ERROR_PROPERTY = "<http://www.daml.org/2002/03/agents/agent-ont#error>"


@dataclass(frozen=True)
class TBox:
    """An ontology, its owlrl closure and the rules compiled from it, in one store's blank-node labels."""

    triples: frozenset[Triple3]
    closure: frozenset[Triple3]
    """owlrl's closure of the ontology alone, without `x owl:sameAs x`, literal subjects and error reports."""
    schema: Schema
    errors: tuple[str, ...]
    """owlrl's inconsistency messages about the ontology alone (none for vimantic's)."""


@dataclass(frozen=True)
class _Closed:
    closure: frozenset[Triple3]
    errors: tuple[str, ...]


_cache: dict[str, _Closed] = {}
_lock = threading.Lock()


def store_tbox(kb: KnowledgeBase) -> list[Triple3]:
    """The T-box graph of a store, as N-Triples terms."""
    return graph_triples(kb.store, v.ONTOLOGY_IRI)


def load_tbox(kb: KnowledgeBase, extra: Iterable[Triple3] = ()) -> TBox:
    """The store's T-box (plus `extra` ontology statements), closed by owlrl and compiled; the closure is kept beside
    an on-disk store for the next process (`reasoning.tbox_cache`)."""
    return close_tbox([*store_tbox(kb), *extra], cache=kb.cache_dir)


def close_tbox(triples: Iterable[Triple3], *, cache: Path | None = None) -> TBox:
    """Close an ontology with owlrl (cached by content in this process, and in the directory `cache` if given) and
    compile its rules.

    Raises:
        UnsupportedOntology: the ontology uses a construct the compiled rules cannot follow.
    """
    source = frozenset(triples)
    to_canonical = canonical_labels(source)
    canonical_source = sorted(_relabel(t, to_canonical) for t in source)
    digest = hashlib.sha256("\n".join(" ".join(t) for t in canonical_source).encode()).hexdigest()
    with _lock:
        closed = _cache.get(digest)
        if closed is None:
            closed = _cache[digest] = _closed(canonical_source, digest, cache)
    back = {c: b for b, c in to_canonical.items()}
    closure = frozenset(_relabel(t, back) for t in closed.closure)
    return TBox(triples=source, closure=closure, schema=compile_schema(closure), errors=closed.errors)


# Annotations with a literal value take no part in any OWL 2 RL rule but the one-time prp-ap, whose conclusions
# (`rdfs:label a owl:AnnotationProperty`) do not depend on them; owlrl's cost grows with the graph, so they are set
# aside while it runs and put back into the closure.
_ANNOTATIONS = frozenset(
    f"<{iri}>"
    for iri in (v.LABEL, v.RDFS + "comment", v.ALT_LABEL, v.SKOS + "prefLabel", "http://purl.org/dc/terms/description", v.OWL + "versionInfo", v.VM + "sourceSha256")
)


def _closed(canonical_source: list[Triple3], digest: str, cache: Path | None) -> _Closed:
    """owlrl's closure of an ontology (in canonical labels): read from `cache` when it holds it, else computed (and
    kept there)."""
    if cache is None:
        return _owlrl_closure(canonical_source)
    key = tbox_cache.cache_key(digest)
    kept = tbox_cache.read(cache, key)
    if kept is not None:
        log.info("read the T-box closure from %s", cache)
        return _Closed(*kept)
    closed = _owlrl_closure(canonical_source)
    tbox_cache.write(cache, key, closed.closure, closed.errors)
    return closed


def _owlrl_closure(triples: list[Triple3]) -> _Closed:
    log.info("closing the T-box with owlrl (%d statements)", len(triples))
    annotations = [t for t in triples if t[1] in _ANNOTATIONS and is_literal(t[2])]
    graph = rdflib_graph(t for t in triples if not (t[1] in _ANNOTATIONS and is_literal(t[2])))
    owlrl.DeductiveClosure(owlrl.OWLRL_Semantics).expand(graph)
    closure, errors = split_owlrl_output(graph)
    return _Closed(frozenset(closure | set(annotations)), tuple(errors))


def split_owlrl_output(graph: rdflib.Graph) -> tuple[set[Triple3], list[str]]:
    """owlrl's closure as N-Triples terms without `x owl:sameAs x` and literal subjects, and its error messages."""
    error_nodes = set(graph.subjects(rdflib.RDF.type, rdflib.URIRef(ERROR_CLASS[1:-1])))
    errors = sorted(str(m) for node in error_nodes for m in graph.objects(node, rdflib.URIRef(ERROR_PROPERTY[1:-1])))
    cache: dict[rdflib.term.Node, str] = {}

    def text(node: rdflib.term.Node) -> str:
        found = cache.get(node)
        if found is None:
            found = cache[node] = from_rdflib(node)
        return found

    closure: set[Triple3] = set()
    for s, p, o in graph:
        if isinstance(s, rdflib.Literal) or s in error_nodes or (p == rdflib.OWL.sameAs and s == o):
            continue
        closure.add((text(s), text(p), text(o)))
    return closure, errors


# ------------------------------------------------------------------------------------------- blank nodes
def canonical_labels(triples: Iterable[Triple3], rounds: int = 12) -> dict[str, str]:
    """Labels for the blank nodes of a graph that depend only on its structure (colour refinement).

    Two stores holding the same ontology give each blank node the same label; ties between nodes that no
    refinement separates (structurally identical nodes) are broken in a fixed order.
    """
    triples = list(triples)
    blanks = sorted({t for s, _, o in triples for t in (s, o) if t.startswith("_:")})
    if not blanks:
        return {}
    out: dict[str, list[tuple[str, str]]] = defaultdict(list)
    into: dict[str, list[tuple[str, str]]] = defaultdict(list)
    for s, p, o in triples:
        if s.startswith("_:"):
            out[s].append((p, o))
        if o.startswith("_:"):
            into[o].append((p, s))
    colour = {b: "" for b in blanks}
    distinct = 1
    for _ in range(rounds):
        def name(t: str) -> str:
            return "#" + colour[t] if t in colour else t

        colour = {
            b: hashlib.sha256(
                repr((sorted((p, name(o)) for p, o in out[b]), sorted((p, name(s)) for p, s in into[b]))).encode()
            ).hexdigest()[:24]
            for b in blanks
        }
        now = len(set(colour.values()))
        if now == distinct:
            break
        distinct = now
    labels: dict[str, str] = {}
    seen: dict[str, int] = defaultdict(int)
    for b in sorted(blanks, key=lambda b: (colour[b], b)):
        n = seen[colour[b]]
        seen[colour[b]] += 1
        labels[b] = f"_:c{colour[b]}{'' if n == 0 else f'x{n}'}"
    return labels


def _relabel(t: Triple3, labels: dict[str, str]) -> Triple3:
    s, p, o = t
    return labels.get(s, s), p, labels.get(o, o)
