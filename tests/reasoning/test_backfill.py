"""The backfill queue: a reasoning job's many new statements, inserted a chunk per transaction in a thread of its
own, through the real writer into an on-disk store."""

from __future__ import annotations

import threading
from collections.abc import Iterator
from concurrent.futures import Future

import pytest
from pyoxigraph import NamedNode

from kb import KnowledgeBase
from reasoning.backfill import Backfill, Lines
from tests.helpers import eventually

GRAPH = "https://w3id.org/vimantic/map/home/inferred"
OTHER = "https://w3id.org/vimantic/map/attic/inferred"


def lines(count: int, start: int = 0) -> list[str]:
    return [f"<urn:x:d{i}> <http://www.w3.org/ns/prov#wasAttributedTo> <urn:x:robot> ." for i in range(start, start + count)]


def stored(kb: KnowledgeBase, graph: str = GRAPH) -> set[str]:
    return {f"{q.subject} {q.predicate} {q.object} ." for q in kb.store.quads_for_pattern(None, None, None, NamedNode(graph))}


class Gated:
    """`Writer.insert_aside`, recording each chunk's size; while closed, each chunk waits in it before committing."""

    def __init__(self, kb: KnowledgeBase) -> None:
        self.kb = kb
        self.open = threading.Event()
        self.open.set()
        self.entered = threading.Event()
        self.sizes: list[int] = []
        self.loaded: list[int] = []
        self.fail = False

    def __call__(self, by_graph: Lines) -> None:
        self.entered.set()
        assert self.open.wait(10)
        if self.fail:
            raise OSError("disk full")
        self.sizes.append(sum(len(v) for v in by_graph.values()))
        self.kb.writer.insert_aside(by_graph)

    def load(self, by_graph: Lines) -> None:
        """`Writer.load_aside`, recording each load's size."""
        self.loaded.append(sum(len(v) for v in by_graph.values()))
        self.kb.writer.load_aside(by_graph)

    def hold(self) -> None:
        self.open.clear()
        self.entered.clear()

    def release(self) -> None:
        self.open.set()


@pytest.fixture
def gate(kb: KnowledgeBase) -> Gated:
    return Gated(kb)


@pytest.fixture
def lost() -> list[str]:
    return []


@pytest.fixture
def backfill(gate: Gated, lost: list[str]) -> Iterator[Backfill]:
    queue = Backfill(gate, gate.load, lost.append, chunk=100, bulk_from=10_000)
    yield queue
    queue.close()


def test_statements_are_inserted_a_chunk_per_transaction(kb: KnowledgeBase, backfill: Backfill, gate: Gated) -> None:
    commits = kb.writer.commits
    written = backfill.add("home", {GRAPH: lines(250)})
    written.result(10)
    assert stored(kb) == set(lines(250))
    assert gate.sizes == [100, 100, 50]
    assert not backfill.busy
    assert kb.writer.commits == commits  # beside the writer's queue: no group waited for them


def test_statements_wait_for_the_write_they_follow(kb: KnowledgeBase, backfill: Backfill, gate: Gated) -> None:
    # Queued after a reasoner's write that deletes them (a statement retracted, then entailed again): inserted
    # before that delete committed, they would be deleted by it.
    write: Future[object] = Future()
    written = backfill.add("home", {GRAPH: lines(50)}, after=write)
    assert not written.done() and not gate.entered.wait(0.3), "nothing is inserted before the write it follows"
    assert stored(kb) == set()
    write.set_result(None)
    written.result(10)
    assert stored(kb) == set(lines(50))


def test_a_withdrawn_statement_is_never_inserted_and_a_delete_waits_for_the_chunk_holding_it(kb: KnowledgeBase, backfill: Backfill, gate: Gated) -> None:
    # Two statements the reasoner deletes again: one in the chunk being inserted (the withdrawal returns only once
    # that chunk is committed, so the delete lands after it), one still queued (withdrawn, never inserted).
    gate.hold()
    queued = lines(150)
    written = backfill.add("home", {GRAPH: queued})
    assert gate.entered.wait(10)  # the first chunk, the first 100, is being inserted
    in_chunk, waiting = queued[10], queued[120]
    withdrawn = threading.Event()
    threading.Thread(target=lambda: (backfill.discard("home", GRAPH, [in_chunk, waiting]), withdrawn.set()), daemon=True).start()
    assert not withdrawn.wait(0.3), "the withdrawal waits for the chunk holding one of them"
    gate.release()
    assert withdrawn.wait(10)
    assert in_chunk in stored(kb)
    kb.writer.submit(lambda changes: changes.delete(GRAPH, [in_chunk, waiting])).result(10)
    written.result(10)
    later = lines(1, start=500)
    backfill.add("home", {GRAPH: later}).result(10)  # the queue goes on: nothing withdrawn was left in it
    assert stored(kb) == set(queued) - {in_chunk, waiting} | set(later)


def test_withdrawing_statements_the_chunk_being_inserted_lacks_does_not_wait(backfill: Backfill, gate: Gated) -> None:
    gate.hold()
    written = backfill.add("home", {GRAPH: lines(150)})
    assert gate.entered.wait(10)
    backfill.discard("home", GRAPH, lines(5, start=120))  # returns at once: they were still queued
    assert backfill.size == 45
    gate.release()
    written.result(10)


def test_a_statement_queued_twice_is_inserted_once_by_the_later_batch(kb: KnowledgeBase, backfill: Backfill, gate: Gated) -> None:
    gate.hold()
    first = backfill.add("home", {GRAPH: lines(150)})
    assert gate.entered.wait(10)
    second = backfill.add("home", {GRAPH: lines(60, start=140)})
    assert backfill.size == 100  # 50 of the first batch's and 60 of the second's, 10 of them the same
    gate.release()
    first.result(10)
    second.result(10)
    assert stored(kb) == set(lines(200))


def test_forgetting_a_map_withdraws_its_queue_but_not_another_maps(kb: KnowledgeBase, backfill: Backfill, gate: Gated) -> None:
    gate.hold()
    home = backfill.add("home", {GRAPH: lines(150)})
    assert gate.entered.wait(10)
    attic = backfill.add("attic", {OTHER: lines(30)})
    after_chunk = backfill.forget("home")
    assert not after_chunk.done()  # the chunk being inserted still commits: a reload reads the store after it
    assert backfill.size == 30
    gate.release()
    after_chunk.result(10)
    home.result(10)
    attic.result(10)
    assert stored(kb) == set(lines(100))
    assert stored(kb, OTHER) == set(lines(30))


def test_from_bulk_from_queued_statements_on_the_queue_is_bulk_loaded_at_once(kb: KnowledgeBase, gate: Gated, lost: list[str]) -> None:
    # Chunks that fall behind: once `bulk_from` statements wait, the thread takes them all in one bulk load.
    queue = Backfill(gate, gate.load, lost.append, chunk=100, bulk_from=1_000)
    try:
        gate.hold()
        first = queue.add("home", {GRAPH: lines(300)})
        assert gate.entered.wait(10)  # the first chunk of 100 is being inserted; 200 wait
        more = queue.add("home", {GRAPH: lines(1_200, start=300)})
        assert queue.size == 1_400
        loaded = kb.writer.bulk_loaded
        gate.release()
        first.result(10)
        more.result(10)
        assert gate.sizes == [100]
        assert gate.loaded == [1_400]
        assert kb.writer.bulk_loaded - loaded == 1_400
        assert stored(kb) == set(lines(1_500))
    finally:
        queue.close()


def test_closing_inserts_what_is_queued_first(kb: KnowledgeBase, gate: Gated, lost: list[str]) -> None:
    queue = Backfill(gate, gate.load, lost.append, chunk=100, bulk_from=10_000)
    gate.hold()
    written = queue.add("home", {GRAPH: lines(450)})
    assert gate.entered.wait(10)
    threading.Timer(0.2, gate.release).start()
    queue.close()
    assert written.done() and written.exception() is None
    assert stored(kb) == set(lines(450))


def test_a_chunk_that_fails_fails_its_batch_and_reports_its_maps_lost(kb: KnowledgeBase, backfill: Backfill, gate: Gated, lost: list[str]) -> None:
    gate.fail = True
    written = backfill.add("home", {GRAPH: lines(50)})
    with pytest.raises(OSError, match="disk full"):
        written.result(10)
    assert eventually(lambda: lost == ["home"])
    assert stored(kb) == set()
    gate.fail = False
    backfill.add("home", {GRAPH: lines(5)}).result(10)  # the thread goes on
    assert stored(kb) == set(lines(5))
