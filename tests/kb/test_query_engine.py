"""Client queries in killable worker processes over snapshots: deadlines that really stop a query, while the
writer goes on; memory limits; a view that includes every acknowledged write; the in-memory and remote cases."""

from __future__ import annotations

import json
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest

from kb import KnowledgeBase
from kb import ntriples as nt
from kb.errors import InvalidInput, QueryStopped, QuerySyntaxError, QueryTimeout
from kb.evaluation import QueryRequest
from kb.query_engine import QueryEngine

GRAPH = "https://example.org/g"
# Aggregates and ORDER BY over a cartesian product compute everything before their first row: nothing
# between rows can stop them, only killing the process that evaluates them.
CARTESIAN_COUNT = "SELECT (COUNT(*) AS ?n) WHERE { ?a ?b ?c . ?d ?e ?f }"
CARTESIAN_SORT = "SELECT * WHERE { ?a ?b ?c . ?d ?e ?f } ORDER BY ?c ?f LIMIT 1"


def _fill(kb: KnowledgeBase, count: int) -> None:
    lines = [nt.triple(nt.iri(f"https://example.org/s{i}"), nt.iri("https://example.org/p"), nt.integer(i)) for i in range(count)]
    kb.writer.run(lambda changes: changes.append(GRAPH, lines))


@pytest.fixture
def engine(kb: KnowledgeBase) -> Iterator[QueryEngine]:
    _fill(kb, 20_000)
    query_engine = QueryEngine(kb, workers=2)
    yield query_engine
    query_engine.close()


def _count(engine: QueryEngine, query: str) -> int:
    body = json.loads(engine.run(QueryRequest(query)).body)
    return int(body["results"]["bindings"][0]["n"]["value"])


def test_an_on_disk_store_runs_client_queries_in_worker_processes(engine: QueryEngine) -> None:
    assert engine.mode == "workers"
    assert _count(engine, f"SELECT (COUNT(*) AS ?n) WHERE {{ GRAPH <{GRAPH}> {{ ?s ?p ?o }} }}") == 20_000


@pytest.mark.parametrize("query", [CARTESIAN_COUNT, CARTESIAN_SORT], ids=["count", "order-by"])
def test_a_cartesian_product_is_stopped_at_its_deadline_while_the_writer_commits(kb: KnowledgeBase, engine: QueryEngine, query: str) -> None:
    committed: list[int] = []
    running = threading.Event()
    stop = threading.Event()

    def write() -> None:
        number = 0
        while not stop.is_set():
            line = nt.triple(nt.iri(f"https://example.org/w{number}"), nt.iri("https://example.org/p"), nt.integer(number))
            kb.writer.run(lambda changes, line=line: changes.insert("https://example.org/writes", [line]), timeout=10)
            committed.append(number)
            number += 1
            running.set()

    writer = threading.Thread(target=write)
    writer.start()
    running.wait(10)
    try:
        with pytest.raises(QueryTimeout, match="deadline of 1 s"):
            engine.run(QueryRequest(query, timeout=1.0))
        during = len(committed)
    finally:
        stop.set()
        writer.join(10)
    assert during > 10  # the writer went on committing while the query ran
    assert engine.pool is not None and engine.pool.killed == 1
    # The next query runs (on a replacement worker) and sees every write acknowledged before it.
    assert _count(engine, "SELECT (COUNT(*) AS ?n) WHERE { GRAPH <https://example.org/writes> { ?s ?p ?o } }") == len(committed)


def test_a_query_over_its_memory_limit_is_stopped_and_the_next_one_runs(kb: KnowledgeBase) -> None:
    _fill(kb, 20_000)
    engine = QueryEngine(kb, workers=1, memory_limit_mb=1200)
    try:
        with pytest.raises(QueryStopped, match="memory"):
            engine.run(QueryRequest(CARTESIAN_SORT, timeout=30))
        assert engine.run(QueryRequest("ASK { ?s ?p ?o }")).body == b'{"head": {}, "boolean": true}'
    finally:
        engine.close()


def test_every_acknowledged_write_is_visible_to_the_next_query(kb: KnowledgeBase, engine: QueryEngine) -> None:
    for number in range(3):
        line = nt.triple(nt.iri(f"https://example.org/n{number}"), nt.iri("https://example.org/p"), nt.integer(number))
        kb.writer.run(lambda changes, line=line: changes.insert("https://example.org/new", [line]))
        assert _count(engine, "SELECT (COUNT(*) AS ?n) WHERE { GRAPH <https://example.org/new> { ?s ?p ?o } }") == number + 1
    assert engine.snapshots is not None
    snapshots = [p for p in engine.snapshots.root.iterdir()]
    assert len(snapshots) <= 3  # old snapshots are deleted once no worker holds them


def test_errors_come_back_from_the_worker_as_themselves(engine: QueryEngine) -> None:
    with pytest.raises(QuerySyntaxError, match="error at 1:"):
        engine.run(QueryRequest("SELEC * WHERE { }"))
    with pytest.raises(InvalidInput, match="more than the limit of 10 rows"):
        engine.run(QueryRequest("SELECT * WHERE { GRAPH ?g { ?s ?p ?o } }", row_limit=10))
    with pytest.raises(InvalidInput, match="SERVICE"):
        engine.run(QueryRequest("SELECT * WHERE { SERVICE <http://127.0.0.1:1/sparql> { ?s ?p ?o } }"))
    assert engine.pool is not None and engine.pool.killed == 0


def test_closing_the_engine_removes_its_snapshots(kb: KnowledgeBase) -> None:
    engine = QueryEngine(kb)
    engine.run(QueryRequest("ASK { ?s ?p ?o }"))
    assert engine.snapshots is not None
    root = engine.snapshots.root
    assert root.exists()
    engine.close()
    assert not root.exists()


def test_an_in_memory_store_answers_in_the_calling_thread_within_the_row_limit() -> None:
    kb = KnowledgeBase.open(None)
    try:
        engine = QueryEngine(kb)
        assert engine.mode == "inline"
        with pytest.raises(InvalidInput, match="more than the limit of 5 rows"):
            engine.run(QueryRequest("SELECT * WHERE { GRAPH ?g { ?s ?p ?o } }", row_limit=5))
    finally:
        kb.close()


def test_a_remote_store_answers_over_http_with_the_deadline_as_timeout(remote_kb: KnowledgeBase) -> None:
    engine = QueryEngine(remote_kb)
    assert engine.mode == "remote"
    answer = engine.run(QueryRequest("SELECT (COUNT(*) AS ?n) WHERE { GRAPH <https://w3id.org/vimantic/ontology> { ?s ?p ?o } }"))
    assert int(json.loads(answer.body)["results"]["bindings"][0]["n"]["value"]) > 1000


def test_the_snapshot_directory_is_beside_the_store(kb: KnowledgeBase, tmp_path: Path) -> None:
    engine = QueryEngine(kb)
    try:
        assert engine.snapshots is not None and engine.snapshots.root == tmp_path / "store.snapshots"
    finally:
        engine.close()
