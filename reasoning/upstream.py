"""The original ViMantic ontology (SemanticMap.owl): loading it as it is, aligning it, and reading its priors.

The file RDFSharp wrote starts with a UTF-8 byte-order mark and names its blank nodes `rdf:nodeID="bnode:A10"`,
which is not an NCName (RDF/XML §7.2.31), so strict parsers refuse it. `parse_ontology` drops the mark and
rewrites such node IDs to NCNames before parsing; nothing else of the file changes. Its classes are aligned with
vimantic's by `ontologies/upstream-alignment.ttl`, and its `Class ⊑ ∃isIn.Room` restrictions — the rooms where
the original server expects each class — become room priors: uniform over the rooms named for a class, which is
the R_c of ViMantic's own room model.
"""

from __future__ import annotations

import re
from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from pyoxigraph import RdfFormat, parse

from kb import vocabulary as v
from kb.errors import InvalidInput
from ontologies import ontology_file
from reasoning.priors import Priors
from reasoning.schema import ON_PROPERTY, SOME_VALUES_FROM, SUB_CLASS_OF
from reasoning.terms import Triple3, from_pyoxigraph

UPSTREAM = "http://mapir.isa.uma.es/"
IS_IN = f"<{UPSTREAM}isIn>"
ALIGNMENT_FILE = "upstream-alignment.ttl"
EQUIVALENT_CLASS = f"<{v.OWL}equivalentClass>"
_BOM = b"\xef\xbb\xbf"
_NODE_ID = re.compile(rb'(rdf:nodeID\s*=\s*")([^"]*)(")')
_NOT_NCNAME = re.compile(rb"[^A-Za-z0-9_.\-]")


def _ncname(match: re.Match[bytes]) -> bytes:
    name = _NOT_NCNAME.sub(b"_", match.group(2))
    if not name or not (name[:1].isalpha() or name[:1] == b"_"):
        name = b"n" + name
    return match.group(1) + name + match.group(3)


def parse_ontology(data: bytes, name: str = "ontology") -> list[Triple3]:
    """Parse an ontology document (RDF/XML, Turtle or N-Triples, by its content), tolerating the upstream quirks.

    Raises:
        InvalidInput: the document is not RDF in one of those syntaxes (the parser's message and position).
    """
    if data.startswith(_BOM):
        data = data[len(_BOM) :]
    text = data.lstrip()
    if text.startswith(b"<?xml") or text.startswith(b"<rdf:RDF"):
        formats = [RdfFormat.RDF_XML]
        data = _NODE_ID.sub(_ncname, data)
    else:
        formats = [RdfFormat.TURTLE, RdfFormat.N_TRIPLES]
    error: SyntaxError | None = None
    for rdf_format in formats:
        try:
            return list(from_pyoxigraph(parse(data, format=rdf_format)))
        except SyntaxError as failure:
            error = failure
    raise InvalidInput(f"{name} is not an RDF/XML or Turtle ontology: {error}")


def alignment() -> list[Triple3]:
    """The statements of `ontologies/upstream-alignment.ttl`."""
    return parse_ontology(ontology_file(ALIGNMENT_FILE).read_bytes(), ALIGNMENT_FILE)


@dataclass(frozen=True)
class ExtraOntology:
    """An ontology given with `--ontology`: its statements (plus the alignment for the upstream one) and priors."""

    name: str
    triples: list[Triple3]
    upstream: bool
    priors: Priors | None
    """Priors from its `isIn some Room` restrictions (upstream only)."""


def load_ontology(data: bytes, name: str = "ontology") -> ExtraOntology:
    """Parse an extra ontology; the upstream ViMantic one gets its alignment and its restrictions as priors.

    Raises:
        InvalidInput: the document is not RDF.
    """
    triples = parse_ontology(data, name)
    upstream = any(t[0].startswith(f"<{UPSTREAM}") for t in triples)
    if not upstream:
        return ExtraOntology(name, triples, False, None)
    aligned = alignment()
    return ExtraOntology(name, [*triples, *aligned], True, restriction_priors(triples, aligned))


def read_ontology_file(path: Path) -> ExtraOntology:
    """`load_ontology` of a file.

    Raises:
        InvalidInput: the file cannot be read or is not RDF.
    """
    try:
        data = path.read_bytes()
    except OSError as error:
        raise InvalidInput(f"cannot read the ontology {path}: {error.strerror}") from error
    return load_ontology(data, path.name)


def restriction_priors(upstream: Iterable[Triple3], aligned: Iterable[Triple3]) -> Priors:
    """Room priors from `C ⊑ ∃isIn.R` restrictions: P(R | C) = 1 / |R_C| over the rooms named for C (vimantic IRIs)."""
    upstream = list(upstream)
    to_vm = {s: o for s, p, o in aligned if p == EQUIVALENT_CLASS and o.startswith(f"<{v.VM}")}
    on_property = {s: o for s, p, o in upstream if p == ON_PROPERTY}
    fillers = {s: o for s, p, o in upstream if p == SOME_VALUES_FROM and on_property.get(s) == IS_IN}
    room = f"<{v.ROOM}>"
    rooms: dict[str, set[str]] = defaultdict(set)
    for s, p, o in upstream:
        if p == SUB_CLASS_OF and o in fillers and s in to_vm:
            category = to_vm.get(fillers[o])
            if category is not None and category != room:
                rooms[to_vm[s][1:-1]].add(category[1:-1])
    room_priors = {cls: {c: 1.0 / len(cs) for c in sorted(cs)} for cls, cs in rooms.items() if cs}
    rationale = {(cls, c): "The original ViMantic ontology says this class is in this room (isIn some room)." for cls, cs in room_priors.items() for c in cs}
    return Priors(room=room_priors, rationale=rationale, source="SemanticMap.owl isIn restrictions")
