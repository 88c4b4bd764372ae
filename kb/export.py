"""A map as a self-contained OWL ontology (T-box + A-box), and back.

The export is one ontology with its own header (`<…/map/{map}/ontology> a owl:Ontology`), the whole T-box
(without the T-box's own header, so that OWL tools see one ontology), declarations of the annotation
properties the T-box uses and of the map's individuals (`owl:NamedIndividual`), and the map's statements
(its inferences too on request). It loads in rdflib,
in owlready2 (RDF/XML or N-Triples: owlready2 reads no Turtle or N-Quads) and in Protégé: every class and
property the A-box uses is declared in the T-box, and there are no blank nodes but the T-box's one
`owl:AllDisjointClasses` axiom with its RDF list.

N-Quads keeps the graphs (header and T-box in the T-box graph, the map and its inferences in theirs); the
triple formats flatten them, and import puts back into the map graph every statement about the map's
resources (`…/map/{map}` and `…/map/{map}/…`) except the header. A map exported with its inferences and
imported from a triple format has them in its map graph: export without them to move a map.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from concurrent.futures import Future
from dataclasses import dataclass
from datetime import UTC, datetime

from pyoxigraph import BlankNode, DefaultGraph, Literal, NamedNode, Quad, RdfFormat, Triple, parse, serialize

from kb import maps
from kb import vocabulary as v
from kb.changes import ChangeSet
from kb.errors import Conflict, InvalidInput, NotFound
from kb.iris import MapIris, map_id_of_graph, validate_map_id
from kb.store import KnowledgeBase

FORMATS: dict[str, RdfFormat] = {
    "turtle": RdfFormat.TURTLE,
    "rdfxml": RdfFormat.RDF_XML,
    "nquads": RdfFormat.N_QUADS,
    "ntriples": RdfFormat.N_TRIPLES,
}
EXTENSIONS = {"turtle": "ttl", "rdfxml": "owl", "nquads": "nq", "ntriples": "nt"}
DCT = "http://purl.org/dc/terms/"
ANNOTATION_PROPERTIES = (v.ALT_LABEL, DCT + "description", DCT + "created", DCT + "source")
_NAMED_INDIVIDUAL = NamedNode(v.OWL + "NamedIndividual")


def format_of(name: str) -> RdfFormat:
    """The RDF format an export or import format name stands for."""
    if name not in FORMATS:
        raise InvalidInput(f"format must be one of {', '.join(FORMATS)}; got {name!r}")
    return FORMATS[name]


def ontology_iri(iris: MapIris) -> str:
    """The IRI of a map's export ontology."""
    return iris.base + "ontology"


def _header(iris: MapIris, graph: NamedNode | DefaultGraph) -> list[Quad]:
    node = NamedNode(ontology_iri(iris))
    created = datetime.now(tz=UTC).isoformat(timespec="seconds").replace("+00:00", "Z")
    lines = [
        (node, v.TYPE, NamedNode(v.OWL + "Ontology")),
        (node, v.LABEL, Literal(f"vimantic semantic map {iris.map_id}", language="en")),
        (node, DCT + "description", Literal(f"The vimantic T-box and the A-box of map {iris.map_id}: rooms, doors, robots, frames, detections and fused objects.", language="en")),
        (node, DCT + "created", Literal(created, datatype=NamedNode(v.XSD_DATETIME))),
        (node, DCT + "source", NamedNode(v.ONTOLOGY_IRI)),
        (node, v.OWL + "versionInfo", Literal("1.0")),
    ]
    lines += [(NamedNode(p), v.TYPE, NamedNode(v.OWL + "AnnotationProperty")) for p in ANNOTATION_PROPERTIES]
    return [Quad(s, NamedNode(p), o, graph) for s, p, o in lines]


def export_quads(kb: KnowledgeBase, map_id: str, *, inferred: bool = False) -> list[Quad]:
    """The export's statements, in the graphs they are stored in (the header in the T-box graph).

    Raises:
        NotFound: there is no such map.
    """
    iris = MapIris.of(map_id)
    if not maps.map_exists(kb, map_id):
        raise NotFound(f"there is no map {map_id!r}")
    tbox = NamedNode(v.ONTOLOGY_IRI)
    quads = _header(iris, tbox)
    quads += [q for q in kb.store.quads_for_pattern(None, None, None, tbox) if q.subject != tbox]
    graphs = [iris.graph, iris.inferred] if inferred else [iris.graph]
    individuals: dict[NamedNode, None] = {}
    rdf_type = NamedNode(v.TYPE)
    for graph in graphs:
        for quad in kb.store.quads_for_pattern(None, None, None, NamedNode(graph)):
            quads.append(quad)
            if quad.predicate == rdf_type and isinstance(quad.subject, NamedNode):
                individuals[quad.subject] = None
    # OWL 2 declarations of the individuals (owlready2 lists an individual only when it is declared).
    quads += [Quad(node, rdf_type, _NAMED_INDIVIDUAL, tbox) for node in individuals]
    return quads


def export_map(kb: KnowledgeBase, map_id: str, format: str = "turtle", *, inferred: bool = False) -> bytes:
    """A map as an OWL ontology in `format` (turtle, rdfxml, nquads, ntriples).

    Raises:
        NotFound: no such map. InvalidInput: an unknown format.
    """
    rdf = format_of(format)
    quads = export_quads(kb, map_id, inferred=inferred)
    if rdf is RdfFormat.N_QUADS:
        return serialize(quads, format=rdf) or b""
    iris = MapIris.of(map_id)
    prefixes = {**v.PREFIXES, "dct": DCT, "map": iris.base} if rdf in (RdfFormat.TURTLE, RdfFormat.RDF_XML) else None
    return serialize(dict.fromkeys(q.triple for q in quads), format=rdf, prefixes=prefixes) or b""


# ----------------------------------------------------------------------------------------------- import
@dataclass(frozen=True)
class ImportReport:
    map: str
    source_map: str
    statements: int
    """Statements written to the map graph."""
    inferred: int
    """Statements written to its inferred graph (N-Quads only)."""
    skipped: int
    """Statements of the T-box, the header or other resources, not written."""
    replaced: bool


def _source_map(quads: list[Quad]) -> str:
    houses = {q.subject.value for q in quads if q.predicate.value == v.TYPE and q.object == NamedNode(v.HOUSE) and isinstance(q.subject, NamedNode)}
    ids = sorted(m for m in (map_id_of_graph(h) for h in houses) if m is not None)
    if len(ids) != 1:
        raise InvalidInput(f"the file must describe exactly one map (one vm:House under {v.MAP_BASE}); it has {len(ids)}: {ids}")
    return ids[0]


def _renamer(source: MapIris, target: MapIris) -> Callable[[object], object]:
    """A function giving each term of the source map its name in the target map (other terms unchanged)."""

    def rename(term: object) -> object:
        if isinstance(term, NamedNode):
            if term.value == source.graph:
                return NamedNode(target.graph)
            if term.value.startswith(source.base):
                return NamedNode(target.base + term.value[len(source.base) :])
        if isinstance(term, Triple):
            return Triple(rename(term.subject), rename(term.predicate), rename(term.object))  # type: ignore[arg-type]
        return term

    return rename


def _is_map_resource(term: object, iris: MapIris) -> bool:
    return isinstance(term, NamedNode) and (term.value == iris.graph or term.value.startswith(iris.base)) and term.value != ontology_iri(iris)


def _data_block(graph: str, lines: Iterable[str]) -> str:
    return f"GRAPH {NamedNode(graph)} {{\n" + "\n".join(lines) + "\n}"


def import_map(
    kb: KnowledgeBase,
    map_id: str,
    data: bytes,
    format: str = "turtle",
    *,
    replace: bool = False,
    invalidate: Callable[[str], None] | None = None,
) -> Future[ImportReport]:
    """Write the map in `data` (an export, or any file describing one map) as map `map_id`, through the writer.

    The map's IRIs are renamed when `map_id` differs from the map in the file. `invalidate(map_id)` runs in
    the write job, so that the ingestion reloads the map (see `Ingestion.invalidate`).

    Raises:
        InvalidInput: unparsable data, an unknown format, not exactly one map in it (at once).
        Conflict: the map exists and `replace` is False (through the future).
    """
    validate_map_id(map_id)
    rdf = format_of(format)
    try:
        quads = list(parse(data, format=rdf))
    except SyntaxError as error:
        raise InvalidInput(f"the file is not valid {format}: {error}") from error
    source = MapIris.of(_source_map(quads))
    target = MapIris.of(map_id)
    rename = _renamer(source, target)
    label = NamedNode(v.LABEL)
    main: list[str] = []
    inferred: list[str] = []
    skipped = 0
    for quad in quads:
        if isinstance(quad.subject, BlankNode) or isinstance(quad.object, BlankNode) or quad.object == _NAMED_INDIVIDUAL:
            skipped += 1  # the T-box's blank nodes, and the declarations the export adds
            continue
        graph = quad.graph_name.value if isinstance(quad.graph_name, NamedNode) else None
        if rdf is RdfFormat.N_QUADS:
            into = main if graph == source.graph else inferred if graph == source.inferred else None
        else:
            into = main if _is_map_resource(quad.subject, source) else None
        if into is None:
            skipped += 1
            continue
        subject, predicate, obj = rename(quad.subject), quad.predicate, rename(quad.object)
        if subject == NamedNode(target.house) and predicate == label and quad.object == Literal(source.map_id):
            obj = Literal(target.map_id)
        into.append(f"{subject} {predicate} {obj} .")
    blocks = [_data_block(target.graph, main)] + ([_data_block(target.inferred, inferred)] if inferred else [])
    update = f"DROP SILENT GRAPH {NamedNode(target.graph)} ;\nDROP SILENT GRAPH {NamedNode(target.inferred)} ;\nINSERT DATA {{\n" + "\n".join(blocks) + "\n}"

    def job(changes: ChangeSet) -> ImportReport:
        exists = maps.map_exists(kb, map_id)
        if exists and not replace:
            raise Conflict(f"map {map_id!r} exists; import it under another name, or replace it")
        changes.update(update)
        if invalidate is not None:
            invalidate(map_id)
        return ImportReport(map_id, source.map_id, len(main), len(inferred), skipped, exists)

    return kb.writer.submit(job)
