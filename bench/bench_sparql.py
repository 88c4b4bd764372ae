"""Client SPARQL queries on a 1M-triple on-disk store (100k with --quick): what isolation costs, and that a
cartesian-product query stopped at its deadline does not stall the writer.

- snapshot: `Store.backup` (a RocksDB checkpoint of hard links) after a write, which a query that follows a
  write pays; peer: the cost of reopening it read-only in a worker, paid once per snapshot.
- cheap query: a point query through the worker pool (snapshot current) against the same query in process.
- runaway: `COUNT(*)` over a two-way cartesian product (10^12 rows at 1M: never finishes), 2 s deadline; the
  time until the client has its error, and the writer's commit latency (p50, p99) meanwhile, against the same
  writes with no query running.
"""

from __future__ import annotations

import shutil
import statistics
import tempfile
import threading
import time
from pathlib import Path

from pyoxigraph import Store

from bench.common import Result
from kb import KnowledgeBase
from kb import ntriples as nt
from kb.errors import QueryTimeout
from kb.evaluation import QueryRequest
from kb.query_engine import QueryEngine

TOPIC = "sparql"
GRAPH = "https://example.org/bench"
RUNAWAY = "SELECT (COUNT(*) AS ?n) WHERE { ?a ?b ?c . ?d ?e ?f }"
POINT = "SELECT ?o WHERE { GRAPH <https://example.org/bench> { <https://example.org/s42> ?p ?o } }"


def _fill(kb: KnowledgeBase, triples: int) -> None:
    batch = 200_000
    for start in range(0, triples, batch):
        lines = [
            nt.triple(nt.iri(f"https://example.org/s{i // 10}"), nt.iri(f"https://example.org/p{i % 10}"), nt.integer(i))
            for i in range(start, min(triples, start + batch))
        ]
        kb.writer.run(lambda changes, lines=lines: changes.append(GRAPH, lines))


def _write_latencies(kb: KnowledgeBase, stop: threading.Event, out: list[float]) -> None:
    number = 0
    while not stop.is_set():
        lines = [nt.triple(nt.iri(f"https://example.org/w{number}"), nt.iri(f"https://example.org/q{k}"), nt.double(k)) for k in range(12)]
        start = time.perf_counter()
        kb.writer.run(lambda changes, lines=lines: changes.insert("https://example.org/writes", lines), timeout=30)
        out.append(time.perf_counter() - start)
        number += 1


def _percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def _writes_for(kb: KnowledgeBase, seconds: float) -> list[float]:
    stop, latencies = threading.Event(), []
    thread = threading.Thread(target=_write_latencies, args=(kb, stop, latencies))
    thread.start()
    time.sleep(seconds)
    stop.set()
    thread.join()
    return latencies


def run(quick: bool) -> list[Result]:
    triples = 100_000 if quick else 1_000_000
    size = f"{triples // 1000}k triples" if triples < 1_000_000 else "1M triples"
    root = Path(tempfile.mkdtemp(prefix="vimantic-bench-sparql-"))
    results: list[Result] = []
    kb = KnowledgeBase.open(root / "store")
    engine = QueryEngine(kb, workers=2)
    try:
        _fill(kb, triples)
        kb.store.flush()

        backups, opens = [], []
        for k in range(5):
            kb.writer.run(lambda changes, k=k: changes.insert("https://example.org/writes", [nt.triple(nt.iri(f"https://example.org/b{k}"), nt.iri("https://example.org/p"), nt.integer(k))]))
            target = root / f"backup{k}"
            start = time.perf_counter()
            kb.store.backup(str(target))
            backups.append(time.perf_counter() - start)
            start = time.perf_counter()
            Store.read_only(str(target))
            opens.append(time.perf_counter() - start)
            shutil.rmtree(target)
        results.append(Result(TOPIC, f"snapshot after a write ({size})", statistics.median(backups) * 1000, "ms", peer="read-only open", peer_value=statistics.median(opens) * 1000, higher_is_better=False))

        engine.run(QueryRequest(POINT))  # start the workers
        pooled, inline = [], []
        for _ in range(30):
            start = time.perf_counter()
            engine.run(QueryRequest(POINT))
            pooled.append(time.perf_counter() - start)
            start = time.perf_counter()
            list(kb.query(POINT))
            inline.append(time.perf_counter() - start)
        results.append(Result(TOPIC, "point query via worker (no write between)", statistics.median(pooled) * 1000, "ms", peer="in process", peer_value=statistics.median(inline) * 1000, higher_is_better=False))

        idle = _writes_for(kb, 2.0)
        stop, during = threading.Event(), []
        writer = threading.Thread(target=_write_latencies, args=(kb, stop, during))
        writer.start()
        start = time.perf_counter()
        try:
            engine.run(QueryRequest(RUNAWAY, timeout=2.0))
            stopped = False
        except QueryTimeout:
            stopped = True
        elapsed = time.perf_counter() - start
        stop.set()
        writer.join()
        results.append(Result(TOPIC, f"cartesian COUNT, 2 s deadline ({size})", elapsed, "s", target="≈ 2 s", note="stopped" if stopped else "NOT stopped", higher_is_better=False))
        results.append(Result(TOPIC, "write p50 during the runaway", _percentile(during, 0.5) * 1000, "ms", peer="no query", peer_value=_percentile(idle, 0.5) * 1000, higher_is_better=False, note=f"{len(during)} commits"))
        results.append(Result(TOPIC, "write p99 during the runaway", _percentile(during, 0.99) * 1000, "ms", peer="no query", peer_value=_percentile(idle, 0.99) * 1000, higher_is_better=False))
        results.append(Result(TOPIC, "writes/s during the runaway", len(during) / elapsed, "/s", peer="no query", peer_value=len(idle) / 2.0))
    finally:
        engine.close()
        kb.close()
        shutil.rmtree(root, ignore_errors=True)
    return results


if __name__ == "__main__":
    import sys

    from bench.common import render

    render(run("--quick" in sys.argv))
