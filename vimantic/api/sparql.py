"""`GET, POST /sparql`: the SPARQL 1.1 Protocol (queries and updates), its service description and query page.

- Queries by GET (`query=`) and POST (form `query=`, or the query itself as `application/sparql-query`), with
  `default-graph-uri` / `named-graph-uri` (Protocol §2.1.4: when given, the dataset is exactly those graphs).
  Otherwise the default graph is the union of all graphs (the T-box, every map and its inferences), unless
  the query names its own with FROM. Answers are negotiated from `Accept` (`sparql_results`): SPARQL JSON,
  XML, CSV, TSV results; Turtle, N-Triples, RDF/XML, JSON-LD graphs; 406 otherwise.
- Every query has a deadline (`Settings.query_timeout`, lowered per request with `timeout=` seconds) and a
  row limit, and runs where it can be stopped without stalling ingestion (`kb.query_engine`).
- Updates by POST (form `update=`, or `application/sparql-update`), with the bearer token; they go through
  the store's single writer, after which every map's ingestion state is reloaded from the store and
  every map's followers hear a "rewritten" change (re-read the map).
- `GET /sparql` without a query: the YASGUI query page for a browser (text/html), else the SPARQL 1.1
  Service Description (Turtle, or another RDF format by `Accept`).
"""

from __future__ import annotations

import asyncio
import json
import math
import threading
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from functools import cache
from importlib.resources import files
from urllib.parse import parse_qs

from fastapi import APIRouter, FastAPI, Request
from fastapi.responses import HTMLResponse, Response
from pyoxigraph import BlankNode, NamedNode, RdfFormat, Store, Triple, parse, serialize
from starlette.exceptions import HTTPException

from kb import maps as kb_maps
from kb.changes import ChangeSet
from kb.errors import InvalidInput, NotFound, QuerySyntaxError
from kb.evaluation import QueryRequest
from kb.query_engine import QueryEngine
from kb.results import GRAPH_FORMATS
from kb.sparql_text import query_form, refuse_forbidden
from kb.vocabulary import PREFIXES
from vimantic.api.auth import check_token
from vimantic.api.deps import committed
from vimantic.api.sparql_results import accepts_html, graph_format, media_types, negotiate
from vimantic.config import Settings
from vimantic.service import Service

router = APIRouter(tags=["sparql"])

FORM = "application/x-www-form-urlencoded"
SPARQL_QUERY = "application/sparql-query"
SPARQL_UPDATE = "application/sparql-update"
_SD = "http://www.w3.org/ns/sparql-service-description#"
PAGE_FILES = {
    "yasgui.min.js": "text/javascript; charset=utf-8",
    "yasgui.min.css": "text/css; charset=utf-8",
    "page.js": "text/javascript; charset=utf-8",
    "LICENSE-yasgui.txt": "text/plain; charset=utf-8",
}


@asynccontextmanager
async def lifespan(app: FastAPI) -> AsyncIterator[None]:
    """Start the query engine (its worker processes start with the first query) and stop it with the app."""
    service: Service = app.state.service
    settings: Settings = app.state.settings
    engine = QueryEngine(service.kb, workers=settings.query_workers, memory_limit_mb=settings.query_memory_mb)
    app.state.query_engine = engine
    try:
        yield
    finally:
        await asyncio.to_thread(engine.close)


_ENGINE_LOCK = threading.Lock()


def _engine(request: Request) -> QueryEngine:
    """The app's query engine; started here when the app runs without its lifespan (an ASGI test client)."""
    engine = getattr(request.app.state, "query_engine", None)
    if engine is None:
        with _ENGINE_LOCK:
            engine = getattr(request.app.state, "query_engine", None)
            if engine is None:
                settings: Settings = request.app.state.settings
                engine = QueryEngine(request.app.state.service.kb, workers=settings.query_workers, memory_limit_mb=settings.query_memory_mb)
                request.app.state.query_engine = engine
    return engine  # type: ignore[no-any-return]


def _timeout(value: str | None, settings: Settings) -> float:
    """The request's deadline in seconds: `timeout=` when given, never more than the configured one."""
    if value is None or value == "":
        return settings.query_timeout
    try:
        seconds = float(value)
    except ValueError:
        seconds = math.nan
    if not math.isfinite(seconds) or seconds <= 0:
        raise InvalidInput(f"timeout must be a positive number of seconds, got {value!r}")
    return min(seconds, settings.query_timeout)


# ---------------------------------------------------------------------------------------------- queries
async def _query(request: Request, query: str | None, params: dict[str, list[str]]) -> Response:
    settings: Settings = request.app.state.settings
    if not query:
        raise InvalidInput("give the query in the 'query' parameter, or POST it as application/sparql-query")
    accept = request.headers.get("accept")
    form = query_form(query)
    negotiated = negotiate(accept, form)
    if negotiated is None:
        kind = "graph" if form in ("CONSTRUCT", "DESCRIBE") else "boolean" if form == "ASK" else "solutions"
        raise HTTPException(406, f"cannot answer a {form or 'SPARQL'} query as {accept!r}; acceptable: {', '.join(media_types(kind))}")
    query_request = QueryRequest(
        query=query,
        default_graphs=tuple(params.get("default-graph-uri", [])),
        named_graphs=tuple(params.get("named-graph-uri", [])),
        results_format=negotiated.results,
        graph_format=negotiated.graph,
        row_limit=settings.query_row_limit,
        timeout=_timeout((params.get("timeout") or [None])[0], settings),
    )
    answer = await asyncio.to_thread(_engine(request).run, query_request)
    return Response(answer.body, media_type=answer.media_type, headers={"Vary": "Accept"})


QUERY_PARAMETERS = [
    {"name": "query", "in": "query", "schema": {"type": "string"}, "description": "The SPARQL 1.1 query; without it, the page or the service description."},
    {"name": "default-graph-uri", "in": "query", "schema": {"type": "array", "items": {"type": "string"}}, "description": "The default graph (repeatable); default: the union of all graphs."},
    {"name": "named-graph-uri", "in": "query", "schema": {"type": "array", "items": {"type": "string"}}, "description": "The named graphs (repeatable)."},
    {"name": "timeout", "in": "query", "schema": {"type": "number"}, "description": "A deadline in seconds, below the service's."},
]


@router.get(
    "/sparql",
    openapi_extra={"parameters": QUERY_PARAMETERS},
    summary="SPARQL 1.1 query (GET); without a query, the query page or the service description",
    responses={
        200: {"description": "Results or a graph, as negotiated", "content": {"application/sparql-results+json": {}, "text/turtle": {}}},
        400: {"description": "The parser's message"},
        406: {"description": "No acceptable format for this query"},
        503: {"description": "The query ran past its deadline and was stopped"},
    },
)
async def sparql_get(request: Request) -> Response:
    params = parse_qs(request.url.query, keep_blank_values=True)
    query = (params.get("query") or [None])[0]
    if query is None:
        if accepts_html(request.headers.get("accept")):
            return HTMLResponse(_page(), headers={"Vary": "Accept"})
        return await _service_description(request)
    return await _query(request, query, params)


@router.post(
    "/sparql",
    summary="SPARQL 1.1 query or update (POST: form, application/sparql-query, application/sparql-update)",
    responses={401: {"description": "An update without the bearer token"}, 415: {"description": "Another body type"}},
)
async def sparql_post(request: Request) -> Response:
    content_type = request.headers.get("content-type", "").split(";")[0].strip().lower()
    params = parse_qs(request.url.query, keep_blank_values=True)
    body = await request.body()
    if content_type == SPARQL_QUERY:
        return await _query(request, _text(body), params)
    if content_type == SPARQL_UPDATE:
        return await _update(request, _text(body), params)
    if content_type == FORM:
        form = parse_qs(_text(body), keep_blank_values=True)
        merged = {key: params.get(key, []) + form.get(key, []) for key in {*params, *form}}
        if "update" in form:
            if "query" in form:
                raise InvalidInput("give either 'query' or 'update', not both")
            return await _update(request, form["update"][0], merged)
        return await _query(request, (form.get("query") or [None])[0], merged)
    raise HTTPException(
        415, f"POST a query as {SPARQL_QUERY} or {FORM}, an update as {SPARQL_UPDATE} or {FORM}; got {content_type or 'no Content-Type'!r}"
    )


def _text(body: bytes) -> str:
    try:
        return body.decode("utf-8")
    except UnicodeDecodeError as error:
        raise InvalidInput(f"the body is not UTF-8 text: {error}") from error


# ---------------------------------------------------------------------------------------------- updates
def check_update_syntax(update: str) -> None:
    """Raise QuerySyntaxError with the parser's message unless `update` is valid SPARQL 1.1 Update.

    pyoxigraph has no parser on its own, so the update runs against an empty in-memory store: that parses it
    and touches nothing (SERVICE and LOAD, which would reach out, are refused before). Other failures there
    (a graph that does not exist) say nothing about the real store and are ignored.
    """
    try:
        Store().update(update)
    except SyntaxError as error:
        raise QuerySyntaxError(str(error)) from error
    except (RuntimeError, OSError, ValueError):
        pass


async def _update(request: Request, update: str | None, params: dict[str, list[str]]) -> Response:
    settings: Settings = request.app.state.settings
    service: Service = request.app.state.service
    check_token(settings.token, request.headers.get("authorization"))
    if not update:
        raise InvalidInput("give the update in the 'update' form field, or POST it as application/sparql-update")
    if params.get("using-graph-uri") or params.get("using-named-graph-uri"):
        raise InvalidInput("using-graph-uri and using-named-graph-uri are not supported; write USING or WITH in the update")
    refuse_forbidden(update)
    await asyncio.to_thread(check_update_syntax, update)

    def job(changes: ChangeSet) -> list[str]:
        changes.update(update)
        # Any graph may change: every map's ingestion state is reloaded from the store by its next job.
        service.ingestion.invalidate()
        return kb_maps.list_maps(service.kb)  # the maps before the update (it runs at the commit)

    before = await committed(service.kb.writer.submit(job))
    # Those who follow a map (the web page, rosbridge) re-read it: every map now, and those the update dropped.
    await committed(service.ingestion.rewritten(also=before))
    return Response(status_code=204)


# ------------------------------------------------------------------------------------------ description
async def _service_description(request: Request) -> Response:
    service: Service = request.app.state.service
    fmt = graph_format(request.headers.get("accept"))
    if fmt is None:
        raise HTTPException(406, f"the service description is RDF: {', '.join(media_types('graph'))}")
    endpoint = str(request.url.replace(query=None, fragment=None))
    graphs = await asyncio.to_thread(service.kb.graph_names)
    body = await asyncio.to_thread(service_description, endpoint, graphs, GRAPH_FORMATS[fmt].rdf)
    return Response(body, media_type=GRAPH_FORMATS[fmt].media_type, headers={"Vary": "Accept"})


def service_description(endpoint: str, graphs: list[str], format: RdfFormat | None = RdfFormat.TURTLE) -> bytes:
    """The SPARQL 1.1 Service Description of the endpoint at `endpoint`, listing `graphs` as named graphs.

    >>> b"sd:UnionDefaultGraph" in service_description("http://127.0.0.1:8000/sparql", [])
    True
    """
    template = files("vimantic.sparql_page").joinpath("service.ttl").read_bytes()
    triples = [quad.triple for quad in parse(template, format=RdfFormat.TURTLE, base_iri=endpoint)]
    dataset = NamedNode(endpoint + "#dataset")
    for name in graphs:
        node = BlankNode()
        triples += [
            Triple(dataset, NamedNode(_SD + "namedGraph"), node),
            Triple(node, NamedNode(PREFIXES["rdf"] + "type"), NamedNode(_SD + "NamedGraph")),
            Triple(node, NamedNode(_SD + "name"), NamedNode(name)),
        ]
    prefixes = {"sd": _SD, "fmt": "http://www.w3.org/ns/formats/", "rdfs": PREFIXES["rdfs"]}
    return serialize(triples, format=format, prefixes=prefixes if format in (RdfFormat.TURTLE, RdfFormat.RDF_XML) else None) or b""


# ------------------------------------------------------------------------------------------------- page
@cache
def _page() -> str:
    """The query page, with every `queries/sparql/*.rq` as an example (its first comment line as the title)."""
    examples = []
    for resource in sorted(files("queries").joinpath("sparql").iterdir(), key=lambda r: r.name):
        if not resource.name.endswith(".rq"):
            continue
        text = resource.read_text(encoding="utf-8")
        first = next((line for line in text.splitlines() if line.startswith("#")), "# " + resource.name)
        examples.append({"name": resource.name[:-3], "title": first.lstrip("# ").strip(), "query": text})
    # `</` cannot appear inside the <script> element that carries the JSON.
    data = json.dumps(examples).replace("</", "<\\/")
    return files("vimantic.sparql_page").joinpath("index.html").read_text(encoding="utf-8").replace("__EXAMPLES__", data)


@router.get("/sparql/page/{name}", include_in_schema=False)
def page_file(name: str) -> Response:
    """The query page's static files (YASGUI's build, the page script, YASGUI's licence)."""
    if name not in PAGE_FILES:
        raise NotFound(f"the query page has no file {name!r}")
    body = files("vimantic.sparql_page").joinpath(name).read_bytes()
    return Response(body, media_type=PAGE_FILES[name], headers={"Cache-Control": "no-cache", "X-Content-Type-Options": "nosniff"})
