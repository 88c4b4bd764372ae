"""The writer's change clock: every kind of write counts as a change of what it wrote, and only once the store has it."""

from __future__ import annotations

import doctest
import threading

import pytest
from pyoxigraph import Store

import kb.revisions
from kb import ntriples as nt
from kb.changes import ChangeSet
from kb.revisions import Revisions
from kb.store import KnowledgeBase
from kb.writer import Writer
from tests.kb.held_store import WAIT, HeldStore

GRAPH = "https://example.org/map/m"
OBJECT = GRAPH + "/object/1"
OTHER_OBJECT = GRAPH + "/object/2"
ROOM = GRAPH + "/room/kitchen"


def _line(subject: str, value: int = 0) -> str:
    return nt.triple(nt.iri(subject), nt.iri("https://example.org/p"), nt.integer(value))


@pytest.fixture
def writer() -> tuple[Writer, Revisions]:
    revisions = Revisions()
    revisions.watch(GRAPH)
    writer = Writer(Store(), revisions=revisions)
    yield writer, revisions  # type: ignore[misc]
    writer.close()


def test_the_docstring_example() -> None:
    result = doctest.testmod(kb.revisions)
    assert result.attempted > 0 and result.failed == 0


@pytest.mark.parametrize(
    "write",
    [
        lambda c: c.replace(GRAPH, OBJECT, [_line(OBJECT, 1)]),
        lambda c: c.insert(GRAPH, [_line(OBJECT, 1)]),
        lambda c: c.delete(GRAPH, [_line(OBJECT)]),
        lambda c: c.append(GRAPH, [_line(OBJECT, 1)]),
    ],
    ids=["replace", "insert", "delete", "append"],
)
def test_each_kind_of_write_changes_its_subject_and_no_other(writer: tuple[Writer, Revisions], write) -> None:  # type: ignore[no-untyped-def]
    w, revisions = writer
    since = revisions.now()
    w.run(write)
    assert revisions.changed(GRAPH, OBJECT, since)
    assert not revisions.changed(GRAPH, OTHER_OBJECT, since)
    assert revisions.kinds_changed(GRAPH, {"object"}, since) and not revisions.kinds_changed(GRAPH, {"room", ""}, since)
    assert not revisions.changed(GRAPH, OBJECT, revisions.now())


def test_a_raw_update_changes_everything_and_a_drop_its_graph(writer: tuple[Writer, Revisions]) -> None:
    w, revisions = writer
    revisions.watch("https://example.org/map/n")
    since = revisions.now()
    w.run(lambda c: c.update(f"INSERT DATA {{ GRAPH <https://example.org/elsewhere> {{ {_line('https://example.org/x')} }} }}"))
    assert revisions.changed(GRAPH, OBJECT, since) and revisions.kinds_changed("https://example.org/map/n", {"room"}, since)
    since = revisions.now()
    w.run(lambda c: c.drop_graph(GRAPH))
    assert revisions.changed(GRAPH, OBJECT, since) and revisions.kinds_changed(GRAPH, {"room"}, since)
    assert not revisions.changed("https://example.org/map/n", OBJECT, since)


def test_a_new_room_changes_the_room_kind_and_a_bulk_load_its_subjects(writer: tuple[Writer, Revisions]) -> None:
    w, revisions = writer
    since = revisions.now()
    w.run(lambda c: c.insert(GRAPH, [_line(ROOM)]))
    assert revisions.kinds_changed(GRAPH, {"room"}, since)
    since = revisions.now()
    w.load_aside({GRAPH: [_line(OTHER_OBJECT)]})
    assert revisions.changed(GRAPH, OTHER_OBJECT, since) and not revisions.changed(GRAPH, OBJECT, since)
    since = revisions.now()
    w.run(lambda c: c.append(GRAPH, [_line(GRAPH + f"/detection/r/{i}/0") for i in range(5000)]))  # the bulk path
    assert revisions.kinds_changed(GRAPH, {"detection"}, since) and not revisions.kinds_changed(GRAPH, {"object"}, since)


def test_a_graph_not_watched_counts_as_changed_and_so_does_one_past_its_subject_limit() -> None:
    revisions = Revisions(max_subjects=3)
    assert revisions.changed(GRAPH, OBJECT, revisions.now())  # nobody recorded its subjects
    revisions.watch(GRAPH)
    since = revisions.now()
    changes = ChangeSet()
    changes.insert(GRAPH, [_line(GRAPH + f"/detection/r/{i}/0") for i in range(4)])
    revisions.record(changes)
    assert revisions.changed(GRAPH, OBJECT, since)  # its memory was dropped: everything counts as changed


def test_a_commit_counts_only_once_the_store_has_it() -> None:
    # A reader that takes the clock while a commit is under way must see that commit as a change afterwards.
    store = HeldStore()
    revisions = Revisions()
    revisions.watch(GRAPH)
    writer = Writer(store, revisions=revisions)  # type: ignore[arg-type]
    try:
        store.hold()
        done = threading.Event()
        writer.submit(lambda c: c.replace(GRAPH, OBJECT, [_line(OBJECT, 7)])).add_done_callback(lambda _: done.set())
        assert store.entered.wait(WAIT)  # the commit is being written
        during = revisions.now()
        assert not revisions.changed(GRAPH, OBJECT, during)  # not recorded yet: the store does not have it
        store.released.set()
        assert done.wait(WAIT)
        assert revisions.changed(GRAPH, OBJECT, during)  # recorded before the job was acknowledged
    finally:
        store.released.set()
        writer.close()


def test_an_embedded_store_keeps_revisions_and_records_its_commits(tmp_path) -> None:  # type: ignore[no-untyped-def]
    kb_ = KnowledgeBase.open(tmp_path / "store")
    try:
        assert kb_.revisions is not None
        kb_.revisions.watch(GRAPH)
        since = kb_.revisions.now()
        kb_.writer.run(lambda c: c.insert(GRAPH, [_line(OBJECT)]))
        assert kb_.revisions.changed(GRAPH, OBJECT, since)
    finally:
        kb_.close()
