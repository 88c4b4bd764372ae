"""One client query, evaluated over a store and written as bytes within its limits.

The same function runs in a query worker process (over a read-only snapshot), in the calling thread (an
in-memory store), or against a remote store; requests and answers are plain picklable values.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

from pyoxigraph import NamedNode, QueryBoolean, QuerySolutions

from kb.errors import InvalidInput, QueryStopped, QuerySyntaxError
from kb.sparql_text import names_dataset
from kb.results import BOOLEAN_FORMATS, GRAPH_FORMATS, RESULT_FORMATS, boolean_bytes, graph_bytes, solutions_bytes


@dataclass(frozen=True)
class QueryRequest:
    """A SPARQL query and how to answer it.

    `default_graphs` / `named_graphs` are the protocol's `default-graph-uri` / `named-graph-uri` (SPARQL 1.1
    Protocol §2.1.4): when either is given, the dataset is exactly those graphs. Otherwise the default graph
    is the union of all graphs (`union`, the service's documented default) or the store's default graph.
    """

    query: str
    default_graphs: tuple[str, ...] = ()
    named_graphs: tuple[str, ...] = ()
    union: bool = True
    results_format: str = "json"
    graph_format: str = "turtle"
    row_limit: int = 100_000
    timeout: float = 10.0

    @property
    def has_dataset(self) -> bool:
        return bool(self.default_graphs or self.named_graphs)


@dataclass(frozen=True)
class QueryAnswer:
    body: bytes
    media_type: str
    kind: str = field(default="solutions")
    """"solutions", "boolean" or "graph"."""


def _graphs(values: tuple[str, ...], parameter: str) -> list[NamedNode]:
    try:
        return [NamedNode(v) for v in values]
    except ValueError as error:
        raise InvalidInput(f"{parameter} must be absolute IRIs, got {list(values)!r}") from error


def dataset_options(request: QueryRequest) -> dict[str, Any]:
    """The keyword arguments of `Store.query` that give the request's dataset."""
    if request.has_dataset:
        return {
            "default_graph": _graphs(request.default_graphs, "default-graph-uri"),
            "named_graphs": _graphs(request.named_graphs, "named-graph-uri"),
        }
    # pyoxigraph's union default graph would hide the query's own FROM clauses: they win when present.
    return {"use_default_graph_as_union": request.union and not names_dataset(request.query)}


def evaluate(store: Any, request: QueryRequest, deadline: float, **query_options: Any) -> QueryAnswer:
    """Run `request` over `store` (a pyoxigraph Store or a `kb.remote.RemoteStore`) and serialise the answer.

    Raises:
        QuerySyntaxError: the parser's message. InvalidInput: too many rows, an unusable format.
        QueryTimeout: `deadline` (monotonic) passed between rows.
    """
    try:
        result = store.query(request.query, **dataset_options(request), **query_options)
    except SyntaxError as error:
        raise QuerySyntaxError(str(error)) from error
    try:
        if isinstance(result, QuerySolutions):
            fmt = RESULT_FORMATS[request.results_format]
            return QueryAnswer(solutions_bytes(result, fmt.name, row_limit=request.row_limit, deadline=deadline), fmt.media_type)
        if isinstance(result, (QueryBoolean, bool)):
            if request.results_format not in BOOLEAN_FORMATS:
                raise InvalidInput(f"an ASK answer can be JSON or XML, not {request.results_format}")
            fmt = RESULT_FORMATS[request.results_format]
            return QueryAnswer(boolean_bytes(bool(result), fmt.name), fmt.media_type, "boolean")
        fmt = GRAPH_FORMATS[request.graph_format]
        body = graph_bytes(result, fmt.name, row_limit=request.row_limit, deadline=deadline)
        return QueryAnswer(body, fmt.media_type, "graph")
    except SyntaxError as error:
        # Only a remote store's answer is parsed while it is read; a cut-off one is what Oxigraph sends when it
        # cancels a query after its header went out (`oxigraph serve --timeout-s`).
        raise QueryStopped(f"the store's answer was cut off (the store may have stopped the query at its own timeout): {error}") from error


def remaining(deadline: float) -> float:
    return max(0.0, deadline - time.monotonic())
