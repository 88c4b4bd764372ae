"""The writer's groups: which jobs share a commit, what runs while a commit is under way, what a failed commit
takes with it, and the bulk loader kept for large jobs.

The store is a real pyoxigraph store wrapped so that a test can hold a commit (`update`) until it has checked what
ran meanwhile, or make one fail; the writer is the real one.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from concurrent.futures import Future
from typing import Any

import pytest

from kb import ntriples as nt
from kb.changes import ChangeSet
from kb.errors import StoreUnavailable
from kb.writer import Writer
from tests.kb.held_store import WAIT, HeldStore

GRAPH = "https://example.org/g"


@pytest.fixture
def held() -> Iterator[tuple[HeldStore, Writer]]:
    store = HeldStore()
    writer = Writer(store)  # type: ignore[arg-type]
    yield store, writer
    store.released.set()
    writer.close()


def _line(name: str, value: int = 0) -> str:
    return nt.triple(nt.iri(f"https://example.org/{name}"), nt.iri("https://example.org/p"), nt.integer(value))


def _stored(store: HeldStore, name: str) -> bool:
    return bool(store.store.query(f"ASK {{ GRAPH <{GRAPH}> {{ <https://example.org/{name}> ?p ?o }} }}"))


def _insert(name: str) -> Any:
    return lambda changes: changes.insert(GRAPH, [_line(name)])


def test_an_ingest_like_job_runs_while_the_previous_group_commits(held: tuple[HeldStore, Writer]) -> None:
    store, writer = held
    store.hold()
    first = writer.submit(_insert("a"))
    assert store.entered.wait(WAIT)  # the first group is being committed, and held there
    ran = threading.Event()

    def overlapping(changes: ChangeSet) -> bool:
        ran.set()
        changes.insert(GRAPH, [_line("b")])
        return _stored(store, "a")

    second = writer.submit(overlapping, overlap=True)
    assert ran.wait(WAIT), "an overlap job waited for the commit before it"
    assert not first.done() and not second.done()
    store.released.set()
    assert first.result(WAIT) is None
    assert second.result(WAIT) is False  # it ran before the first group was in the store
    assert _stored(store, "a") and _stored(store, "b")


def test_other_jobs_start_once_every_earlier_job_is_committed(held: tuple[HeldStore, Writer]) -> None:
    store, writer = held
    store.hold()
    writer.submit(_insert("a"))
    assert store.entered.wait(WAIT)
    later = writer.submit(lambda changes: _stored(store, "a"))
    threading.Timer(0.05, store.released.set).start()  # the later job may only run after this
    assert later.result(WAIT) is True


def test_barrier_lets_an_overlap_job_read_what_earlier_groups_wrote(held: tuple[HeldStore, Writer]) -> None:
    store, writer = held
    store.hold()
    writer.submit(_insert("a"))
    assert store.entered.wait(WAIT)

    def reads(changes: ChangeSet) -> bool:
        writer.barrier()
        return _stored(store, "a")

    reading = writer.submit(reads, overlap=True)
    threading.Timer(0.05, store.released.set).start()
    assert reading.result(WAIT) is True


def test_a_failed_commit_fails_and_rolls_back_the_jobs_that_ran_meanwhile(held: tuple[HeldStore, Writer]) -> None:
    store, writer = held
    rolled_back: list[str] = []
    store.hold()
    store.fail = True
    first = writer.submit(_insert("a"), rollback=lambda: rolled_back.append("a"))
    assert store.entered.wait(WAIT)
    ran = threading.Event()

    def overlapping(changes: ChangeSet) -> None:
        changes.insert(GRAPH, [_line("b")])
        ran.set()

    second = writer.submit(overlapping, rollback=lambda: rolled_back.append("b"), overlap=True)
    assert ran.wait(WAIT)
    store.released.set()
    with pytest.raises(StoreUnavailable, match="disk full"):
        first.result(WAIT)
    with pytest.raises(StoreUnavailable, match="earlier write could not be committed"):
        second.result(WAIT)  # it ran on what the failed group had changed
    assert sorted(rolled_back) == ["a", "b"]
    assert writer.submit(_insert("c")).result(WAIT) is None  # the writer goes on
    assert not _stored(store, "a") and not _stored(store, "b") and _stored(store, "c")


def test_many_small_appending_jobs_share_a_transaction_without_the_bulk_loader(held: tuple[HeldStore, Writer]) -> None:
    store, writer = held
    gate: Future[None] = Future()
    writer.submit(lambda changes: gate.result(WAIT))
    jobs = [writer.submit(lambda c, k=k: c.append(GRAPH, [_line(f"d{k}-{i}") for i in range(300)])) for k in range(20)]
    commits = writer.commits
    gate.set_result(None)
    for job in jobs:
        job.result(WAIT)
    assert store.bulk_loads == 0  # 6,000 appended statements, but none of the jobs had 4,000
    assert writer.commits - commits < len(jobs)
    big = writer.submit(lambda c: c.append(GRAPH, [_line(f"e{i}") for i in range(5000)]))
    big.result(WAIT)
    assert store.bulk_loads == 1
    count = store.store.query(f"SELECT (COUNT(*) AS ?n) WHERE {{ GRAPH <{GRAPH}> {{ ?s ?p ?o }} }}")
    assert int(next(iter(count))["n"].value) == 11000


def test_closing_hooks_add_their_jobs_to_the_last_commit(held: tuple[HeldStore, Writer]) -> None:
    store, writer = held
    hooked: list[Future[None]] = []
    writer.closing.append(lambda: hooked.append(writer.submit(_insert("last"), internal=True)))
    gate: Future[None] = Future()
    writer.submit(lambda changes: gate.result(WAIT))
    job = writer.submit(_insert("a"))
    threading.Timer(0.05, gate.set_result, (None,)).start()
    writer.close()
    assert job.result(WAIT) is None and len(hooked) == 1 and hooked[0].result(WAIT) is None
    assert _stored(store, "last")
    with pytest.raises(StoreUnavailable):
        writer.submit(_insert("b"))


def test_a_statement_deleted_then_appended_in_one_group_stays_though_the_appends_are_bulk_loaded(held: tuple[HeldStore, Writer]) -> None:
    # The live reasoner deletes an inferred statement in one job and appends it again in a later one; when both
    # jobs share a group whose appends go through the bulk loader (before the transaction that runs the deletes),
    # the later append must win.
    store, writer = held
    writer.submit(lambda c: c.insert(GRAPH, [_line("kept")])).result(WAIT)
    gate: Future[None] = Future()
    writer.submit(lambda changes: gate.result(WAIT))
    first = writer.submit(lambda c: c.delete(GRAPH, [_line("kept")]))
    second = writer.submit(lambda c: c.append(GRAPH, [_line("kept"), *(_line(f"f{i}") for i in range(5000))]))
    gate.set_result(None)
    first.result(WAIT)
    second.result(WAIT)
    assert store.bulk_loads == 1
    assert _stored(store, "kept") and _stored(store, "f4999")


def test_a_load_aside_goes_into_the_store_while_a_commit_is_held(held: tuple[HeldStore, Writer]) -> None:
    # The live reasoner's big entailment loads: they must not wait behind (nor hold up) the robots' commits.
    store, writer = held
    store.hold()
    first = writer.submit(_insert("a"))
    assert store.entered.wait(WAIT)
    writer.load_aside({GRAPH: [_line(f"n{i}") for i in range(3)]})
    assert store.bulk_loads == 1
    assert _stored(store, "n0") and _stored(store, "n2") and not _stored(store, "a")
    store.released.set()
    first.result(WAIT)
    assert _stored(store, "a")


def test_a_load_aside_is_refused_once_the_writer_is_closed(held: tuple[HeldStore, Writer]) -> None:
    store, writer = held
    writer.close()
    with pytest.raises(StoreUnavailable):
        writer.load_aside({GRAPH: [_line("late")]})
    assert not _stored(store, "late")
