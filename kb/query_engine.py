"""Where client queries run, so that a slow one stops at its deadline and never stalls ingestion.

Three cases, chosen from the knowledge base:
- an on-disk store: in worker processes over read-only snapshots (`kb.query_workers`), killed at the deadline;
  the writer and every other query go on meanwhile, as does the event loop of the HTTP front.
- a remote store (`kb.remote`): over HTTP with the deadline as the request timeout; the remote server is asked
  to stop too (Oxigraph: `oxigraph serve --timeout-s`, see `kb.remote`).
- an in-memory store (tests, demos): in the calling thread, the deadline checked between rows only, since
  another process cannot see an in-memory store; a query that computes everything before its first row
  runs to its end there.
"""

from __future__ import annotations

import time

from kb.evaluation import QueryAnswer, QueryRequest, evaluate
from kb.query_workers import WorkerPool
from kb.snapshots import Snapshots
from kb.sparql_text import refuse_forbidden
from kb.store import KnowledgeBase


class QueryEngine:
    """Runs client SPARQL queries over `kb` within their limits.

    Args:
        kb: the open knowledge base.
        workers: worker processes for an on-disk store (queries that may run at once).
        memory_limit_mb: each worker's address-space limit.

    >>> engine = QueryEngine(KnowledgeBase.open(None))
    >>> engine.run(QueryRequest("ASK { ?s ?p ?o }")).body
    b'{"head": {}, "boolean": true}'
    """

    def __init__(self, kb: KnowledgeBase, *, workers: int = 2, memory_limit_mb: int = 4096) -> None:
        self.kb = kb
        self.snapshots: Snapshots | None = None
        self.pool: WorkerPool | None = None
        if kb.remote_url is None and kb.path is not None:
            self.snapshots = Snapshots(kb.store, kb.path, lambda: kb.writer.commits)
            self.pool = WorkerPool(self.snapshots, size=workers, memory_limit_mb=memory_limit_mb)

    @property
    def mode(self) -> str:
        """"workers", "remote" or "inline"."""
        if self.pool is not None:
            return "workers"
        return "remote" if self.kb.remote_url is not None else "inline"

    def run(self, request: QueryRequest) -> QueryAnswer:
        """Evaluate `request` and serialise its answer; blocks, so call it from a worker thread.

        Raises:
            QuerySyntaxError: the parser's message. InvalidInput: SERVICE or LOAD, too many rows, a format the
            answer cannot take. QueryTimeout: the deadline passed; the query was stopped.
        """
        refuse_forbidden(request.query)
        if self.pool is not None:
            return self.pool.run(request)
        deadline = time.monotonic() + request.timeout
        if self.kb.remote_url is not None:
            return evaluate(self.kb.store, request, deadline, timeout=request.timeout)
        return evaluate(self.kb.store, request, deadline)

    def close(self) -> None:
        if self.pool is not None:
            self.pool.close()
        if self.snapshots is not None:
            self.snapshots.close()
