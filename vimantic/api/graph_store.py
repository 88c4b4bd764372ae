"""`/store?graph=IRI` and `/store?default`: the SPARQL 1.1 Graph Store HTTP Protocol (GET, HEAD, PUT, POST, DELETE).

Reads stream the graph's statements in the negotiated RDF format (Turtle unless asked otherwise), without a
row limit: a graph is a dump, not a query, and takes the time of reading it. Writes need the bearer token,
parse the body as its Content-Type says (Turtle, N-Triples, RDF/XML, JSON-LD; 400 with the parser's message
otherwise), and go through the store's single writer as one SPARQL update each (one transaction): PUT
replaces the graph, POST adds to it, DELETE drops it. A write to a map's graph makes that map's ingestion
reload its state from the store, and its followers (the web page, rosbridge) hear a "rewritten" change: they
re-read the map. The T-box graph is loaded from the packaged ontology files and cannot be written here.
"""

from __future__ import annotations

import asyncio

from fastapi import APIRouter, Depends, Request
from fastapi.responses import Response
from pyoxigraph import DefaultGraph, NamedNode, RdfFormat, parse
from starlette.exceptions import HTTPException

from kb.changes import ChangeSet
from kb.errors import Conflict, NotFound
from kb.iris import map_id_of_graph
from kb.results import GRAPH_FORMATS, graph_bytes
from kb.vocabulary import ONTOLOGY_IRI
from vimantic.api.auth import require_writer
from vimantic.api.deps import committed, get_service
from vimantic.api.sparql_results import graph_format, media_types
from vimantic.service import Service

router = APIRouter(tags=["graph store"])

BODY_FORMATS = {
    "text/turtle": RdfFormat.TURTLE,
    "application/x-turtle": RdfFormat.TURTLE,
    "application/n-triples": RdfFormat.N_TRIPLES,
    "text/plain": RdfFormat.N_TRIPLES,
    "application/rdf+xml": RdfFormat.RDF_XML,
    "application/ld+json": RdfFormat.JSON_LD,
}
_NO_LIMIT = 2**62


class Target:
    """The graph a request names: `?graph=IRI` or `?default` (Graph Store Protocol §4.2 / §4.1)."""

    def __init__(self, request: Request) -> None:
        params = request.query_params
        has_graph, has_default = "graph" in params, "default" in params
        if has_graph == has_default:
            raise HTTPException(400, "name the graph with exactly one of ?graph=<absolute IRI> or ?default")
        self.iri: str | None = None
        if has_graph:
            value = params["graph"]
            try:
                NamedNode(value)
            except ValueError as error:
                raise HTTPException(400, f"graph must be an absolute IRI, got {value!r}") from error
            if ":" not in value:
                raise HTTPException(400, f"graph must be an absolute IRI, got {value!r}")
            self.iri = value

    @property
    def node(self) -> NamedNode | DefaultGraph:
        return DefaultGraph() if self.iri is None else NamedNode(self.iri)

    @property
    def sparql(self) -> str:
        """The graph in SPARQL Update syntax (`DEFAULT` or `GRAPH <iri>`); the IRI was validated by pyoxigraph."""
        return "DEFAULT" if self.iri is None else f"GRAPH {NamedNode(self.iri)}"

    @property
    def label(self) -> str:
        return "the default graph" if self.iri is None else f"graph <{self.iri}>"


def _exists(service: Service, target: Target) -> bool:
    return target.iri is None or bool(service.kb.store.contains_named_graph(NamedNode(target.iri)))


# ------------------------------------------------------------------------------------------------ reads
async def _read(request: Request, service: Service, head: bool) -> Response:
    target = Target(request)
    fmt = graph_format(request.headers.get("accept"))
    if fmt is None:
        raise HTTPException(406, f"a graph can be sent as {', '.join(media_types('graph'))}")
    if not await asyncio.to_thread(_exists, service, target):
        raise NotFound(f"there is no {target.label}")

    def dump() -> bytes:
        triples = (quad.triple for quad in service.kb.store.quads_for_pattern(None, None, None, target.node))
        return graph_bytes(triples, fmt, row_limit=_NO_LIMIT, deadline=float("inf"))

    body = await asyncio.to_thread(dump)
    media_type = GRAPH_FORMATS[fmt].media_type
    if head:
        return Response(media_type=media_type, headers={"Content-Length": str(len(body)), "Vary": "Accept"})
    return Response(body, media_type=media_type, headers={"Vary": "Accept"})


@router.get("/store", summary="Graph Store: get a graph (?graph=IRI or ?default)")
async def get_graph(request: Request, service: Service = Depends(get_service)) -> Response:
    return await _read(request, service, head=False)


@router.head("/store", summary="Graph Store: whether a graph exists, and its size")
async def head_graph(request: Request, service: Service = Depends(get_service)) -> Response:
    return await _read(request, service, head=True)


# ----------------------------------------------------------------------------------------------- writes
def _statements(request: Request, body: bytes) -> str:
    """The body's triples as N-Triples lines (pyoxigraph's serialisation of parsed terms), for INSERT DATA."""
    content_type = request.headers.get("content-type", "").split(";")[0].strip().lower()
    rdf = BODY_FORMATS.get(content_type)
    if rdf is None:
        raise HTTPException(415, f"send the graph as one of {', '.join(BODY_FORMATS)}; got {content_type or 'no Content-Type'!r}")
    try:
        quads = list(parse(body, format=rdf, base_iri=str(request.url.replace(query=None))))
    except SyntaxError as error:
        raise HTTPException(400, f"the body is not valid {rdf.name}: {error}") from error
    return "\n".join(f"{q.subject} {q.predicate} {q.object} ." for q in quads)


async def _write(request: Request, service: Service, replace: bool) -> Response:
    target = Target(request)
    if target.iri == ONTOLOGY_IRI:
        raise Conflict(f"the T-box graph <{ONTOLOGY_IRI}> is loaded from the packaged ontology files; it cannot be written")
    statements = await asyncio.to_thread(_statements, request, await request.body())
    map_id = None if target.iri is None else map_id_of_graph(target.iri)
    operations = []
    if replace:
        operations.append("DROP SILENT DEFAULT" if target.iri is None else f"DROP SILENT {target.sparql}")
    if target.iri is not None:
        operations.append(f"CREATE SILENT {target.sparql}")
    if statements:
        inner = statements if target.iri is None else f"{target.sparql} {{\n{statements}\n}}"
        operations.append(f"INSERT DATA {{\n{inner}\n}}")

    def job(changes: ChangeSet) -> bool:
        existed = _exists(service, target)
        changes.update(" ;\n".join(operations))
        if map_id is not None:
            service.ingestion.invalidate(map_id)
        return existed

    existed = await committed(service.kb.writer.submit(job))
    if map_id is not None:
        await committed(service.ingestion.rewritten([map_id]))
    return Response(status_code=204 if existed else 201)


@router.put("/store", dependencies=[Depends(require_writer)], summary="Graph Store: replace a graph with the body")
async def put_graph(request: Request, service: Service = Depends(get_service)) -> Response:
    return await _write(request, service, replace=True)


@router.post("/store", dependencies=[Depends(require_writer)], summary="Graph Store: add the body to a graph")
async def post_graph(request: Request, service: Service = Depends(get_service)) -> Response:
    return await _write(request, service, replace=False)


@router.delete("/store", dependencies=[Depends(require_writer)], summary="Graph Store: drop a graph")
async def delete_graph(request: Request, service: Service = Depends(get_service)) -> Response:
    target = Target(request)
    if target.iri == ONTOLOGY_IRI:
        raise Conflict(f"the T-box graph <{ONTOLOGY_IRI}> is loaded from the packaged ontology files; it cannot be dropped")
    map_id = None if target.iri is None else map_id_of_graph(target.iri)

    def job(changes: ChangeSet) -> None:
        if not _exists(service, target):
            raise NotFound(f"there is no {target.label}")
        changes.update("CLEAR DEFAULT" if target.iri is None else f"DROP {target.sparql}")
        if map_id is not None:
            service.ingestion.invalidate(map_id)

    await committed(service.kb.writer.submit(job))
    if map_id is not None:
        await committed(service.ingestion.rewritten([map_id]))
    return Response(status_code=204)

