"""A remote SPARQL 1.1 store behind `KnowledgeBase`: the way past one machine.

`RemoteStore` offers the part of pyoxigraph's `Store` that vimantic uses (`query`, `update`, `load`,
`bulk_load`, `add`, `quads_for_pattern`, `named_graphs`, `contains_named_graph`), over the SPARQL 1.1
Protocol and Graph Store HTTP Protocol, so the single writer, the ingestion and every read work unchanged:
- the writer's commits are SPARQL updates (`DELETE DATA`/`INSERT DATA` built by `kb.ntriples`), one request
  per commit, which the store applies as one transaction (Oxigraph does);
- bulk loads are graph-store POSTs of N-Quads (or `INSERT DATA` updates when no graph-store URL is known);
- bound variables are never formatted from client input: the bound values are typed RDF terms, serialised by
  pyoxigraph and put in place of the variables by `kb.sparql_text.substitute` (SEP-0007 semantics for this
  project's queries; its docstring lists the limits).

Several vimantic services may share one store, each owning (writing) different maps: a map's in-memory
ingestion state lives in the service that writes it, so a map must have one writer service; every service
can read every map. Any SPARQL 1.1 store can stand behind it (Oxigraph, GraphDB, Virtuoso, Fuseki): give
its query and update endpoints (`RemoteStore(query_url, update_url, graph_store_url)`); the union default
graph is asked for with Oxigraph's `union-default-graph` parameter, which other stores ignore, so configure
theirs to make the default graph the union of the named graphs (Fuseki `tdb2:unionDefaultGraph true`;
GraphDB's default graph already is). Start Oxigraph without `--union-default-graph`, and with
`--timeout-s` so that it stops client queries past their deadline too.
"""

from __future__ import annotations

import io
import logging
from collections.abc import Iterable, Iterator, Mapping
from typing import Any

import httpx
from pyoxigraph import (
    DefaultGraph,
    NamedNode,
    Quad,
    QueryResultsFormat,
    RdfFormat,
    Variable,
    parse,
    parse_query_results,
    serialize,
)

from kb.errors import QueryTimeout, StoreUnavailable
from kb.sparql_text import substitute

log = logging.getLogger(__name__)

_ACCEPT = "application/sparql-results+json, application/n-triples;q=0.9"
_ALL_QUADS = "SELECT ?s ?p ?o ?g WHERE { { ?s ?p ?o } UNION { GRAPH ?g { ?s ?p ?o } } }"
_DEFAULT_QUADS = "SELECT ?s ?p ?o WHERE { ?s ?p ?o }"
_GRAPH_QUADS = "SELECT ?s ?p ?o ?g WHERE { GRAPH ?g { ?s ?p ?o } }"
_GRAPHS = "SELECT DISTINCT ?g WHERE { GRAPH ?g { } }"
_HAS_GRAPH = "ASK { GRAPH ?g { } }"


class _Body(io.RawIOBase):
    """A streamed HTTP response body as a binary file, for pyoxigraph's streaming parsers."""

    def __init__(self, response: httpx.Response) -> None:
        self._response = response
        self._chunks = response.iter_bytes()
        self._pending = b""

    def readable(self) -> bool:
        return True

    def readinto(self, buffer: Any) -> int:
        while not self._pending:
            try:
                self._pending = next(self._chunks)
            except StopIteration:
                self.close()
                return 0
            except httpx.TimeoutException as error:
                raise QueryTimeout("the remote store sent nothing until the query's deadline") from error
        size = min(len(buffer), len(self._pending))
        buffer[:size] = self._pending[:size]
        self._pending = self._pending[size:]
        return size

    def close(self) -> None:
        if not self.closed:
            self._response.close()
        super().close()


class RemoteStore:
    """A SPARQL 1.1 store reached over HTTP, with the methods of pyoxigraph's `Store` that vimantic calls.

    Args:
        query_url: the SPARQL query endpoint. update_url: the SPARQL update endpoint.
        graph_store_url: the Graph Store HTTP Protocol endpoint, for bulk loads (None: loads become updates).
        timeout: seconds to wait for the store on internal requests.
    """

    def __init__(
        self, query_url: str, update_url: str, graph_store_url: str | None = None, *, timeout: float = 60.0, headers: Mapping[str, str] | None = None
    ) -> None:
        self.query_url = query_url
        self.update_url = update_url
        self.graph_store_url = graph_store_url
        self.timeout = timeout
        self._client = httpx.Client(timeout=timeout, headers=dict(headers or {}))

    @classmethod
    def oxigraph(cls, base_url: str, **options: Any) -> RemoteStore:
        """The endpoints of an `oxigraph serve` at `base_url`: /query, /update and /store."""
        base = base_url.rstrip("/")
        return cls(f"{base}/query", f"{base}/update", f"{base}/store", **options)

    @property
    def url(self) -> str:
        return self.query_url

    # ------------------------------------------------------------------ reads
    def query(
        self,
        sparql: str,
        *,
        use_default_graph_as_union: bool = False,
        default_graph: Any = None,
        named_graphs: Iterable[NamedNode] | None = None,
        substitutions: Mapping[Variable, Any] | None = None,
        timeout: float | None = None,
    ) -> Any:
        """Like `Store.query`: QuerySolutions, QueryBoolean, or an iterator of triples (read as they arrive).

        Raises:
            SyntaxError: the store refused the query (400), with its message.
            QueryTimeout: nothing came back within `timeout`. StoreUnavailable: the store cannot be reached.
        """
        if substitutions:
            sparql = substitute(sparql, {variable.value: term for variable, term in substitutions.items()})
        params: list[tuple[str, str]] = []
        if default_graph is not None:
            graphs = default_graph if isinstance(default_graph, (list, tuple)) else [default_graph]
            params += [("default-graph-uri", g.value) for g in graphs if isinstance(g, NamedNode)]
        if named_graphs is not None:
            params += [("named-graph-uri", g.value) for g in named_graphs]
        if use_default_graph_as_union and not params:
            params.append(("union-default-graph", ""))
        request = self._client.build_request(
            "POST",
            self.query_url,
            params=params,
            content=sparql.encode(),
            headers={"Content-Type": "application/sparql-query", "Accept": _ACCEPT},
            timeout=timeout if timeout is not None else self.timeout,
        )
        response = self._send(request, stream=True)
        media_type = response.headers.get("content-type", "").split(";")[0].strip()
        body = _Body(response)
        if media_type == "application/n-triples":
            return (quad.triple for quad in parse(body, format=RdfFormat.N_TRIPLES))
        if media_type != QueryResultsFormat.JSON.media_type:
            body.close()
            raise StoreUnavailable(f"the remote store answered a query with {media_type or 'no type'}, expected SPARQL JSON results or N-Triples")
        return parse_query_results(body, format=QueryResultsFormat.JSON)

    def quads_for_pattern(self, subject: Any, predicate: Any, object: Any, graph_name: Any = None) -> Iterator[Quad]:  # noqa: A002
        bound = {name: term for name, term in (("s", subject), ("p", predicate), ("o", object)) if term is not None}
        if isinstance(graph_name, DefaultGraph):
            for row in self.query(_DEFAULT_QUADS, substitutions={Variable(k): v for k, v in bound.items()}):
                yield Quad(row["s"], row["p"], row["o"], DefaultGraph())
            return
        if graph_name is not None:
            bound["g"] = graph_name
        sparql = _ALL_QUADS if graph_name is None else _GRAPH_QUADS
        for row in self.query(sparql, substitutions={Variable(k): v for k, v in bound.items()}):
            yield Quad(row["s"], row["p"], row["o"], row["g"] or DefaultGraph())

    def dump(self, output: Any = None, format: RdfFormat | None = None, *, from_graph: Any = None, **_: Any) -> bytes | None:  # noqa: A002
        """Like `Store.dump`: the statements of `from_graph` (or every graph, as quads), serialised in `format`."""
        if from_graph is None:
            statements: Iterable[Any] = self.quads_for_pattern(None, None, None)
        else:
            statements = (q.triple for q in self.quads_for_pattern(None, None, None, from_graph))
        return serialize(statements, output, format)

    def named_graphs(self) -> Iterator[NamedNode]:
        for row in self.query(_GRAPHS):
            yield row["g"]

    def contains_named_graph(self, graph: NamedNode) -> bool:
        return bool(self.query(_HAS_GRAPH, substitutions={Variable("g"): graph}))

    # ------------------------------------------------------------------ writes
    def update(self, sparql: str) -> None:
        """Run a SPARQL update (one request, one transaction in Oxigraph).

        Raises:
            SyntaxError: the store refused the update (400). StoreUnavailable: it failed or cannot be reached.
        """
        self._send(self._client.build_request("POST", self.update_url, content=sparql.encode(), headers={"Content-Type": "application/sparql-update"}))

    def load(self, input: bytes | str, format: RdfFormat, to_graph: NamedNode | None = None, **_: Any) -> None:  # noqa: A002
        """Add the statements of `input` (into `to_graph`, for triple formats)."""
        data = input.encode() if isinstance(input, str) else input
        if self.graph_store_url is None:
            quads = parse(data, format=format)
            if to_graph is not None:
                quads = (Quad(q.subject, q.predicate, q.object, to_graph) for q in quads)
            self._insert(quads)
            return
        params = {"graph": to_graph.value} if to_graph is not None else {"default": ""}
        if format in (RdfFormat.N_QUADS, RdfFormat.TRIG):
            params = {}
        self._send(self._client.build_request("POST", self.graph_store_url, params=params, content=data, headers={"Content-Type": format.media_type}))

    def bulk_load(self, input: bytes | str, format: RdfFormat, **options: Any) -> None:  # noqa: A002
        self.load(input, format, **options)

    def add(self, quad: Quad) -> None:
        self._insert([quad])

    def _insert(self, quads: Iterable[Quad]) -> None:
        by_graph: dict[str, list[str]] = {}
        for quad in quads:
            key = "" if isinstance(quad.graph_name, DefaultGraph) else str(quad.graph_name)
            by_graph.setdefault(key, []).append(f"{quad.subject} {quad.predicate} {quad.object} .")
        if not by_graph:
            return
        parts = ["\n".join(lines) if not graph else f"GRAPH {graph} {{\n" + "\n".join(lines) + "\n}" for graph, lines in by_graph.items()]
        self.update("INSERT DATA {\n" + "\n".join(parts) + "\n}")

    # ------------------------------------------------------------------ lifecycle
    def flush(self) -> None:
        """Nothing to do: the remote store owns its durability."""

    def optimize(self) -> None:
        """Nothing to do: the remote store owns its compaction."""

    def close(self) -> None:
        self._client.close()

    def _send(self, request: httpx.Request, *, stream: bool = False) -> httpx.Response:
        try:
            response = self._client.send(request, stream=stream)
        except httpx.TimeoutException as error:
            raise QueryTimeout(f"the remote store at {request.url.copy_with(query=None)} did not answer in time") from error
        except httpx.TransportError as error:
            raise StoreUnavailable(f"cannot reach the remote store at {request.url.copy_with(query=None)}: {error}") from error
        if response.status_code >= 400:
            text = response.read().decode("utf-8", errors="replace").strip()
            response.close()
            if response.status_code == 400:
                raise SyntaxError(text or "the remote store refused the request (400)")
            raise StoreUnavailable(f"the remote store answered {response.status_code}: {text[:500]}")
        return response

