"""Compaction once writes pause after large bulk loads: when it starts, what it waits for, and on a real store."""

from __future__ import annotations

import threading
import time
from pathlib import Path

from pyoxigraph import NamedNode

from kb import KnowledgeBase
from kb import ntriples as nt
from kb.compaction import QuietCompaction
from tests.helpers import eventually

GRAPH = "https://example.org/g"


class CountingStore:
    def __init__(self) -> None:
        self.optimized = 0
        self.inside = threading.Event()
        self.release = threading.Event()
        self.release.set()

    def optimize(self) -> None:
        self.inside.set()
        assert self.release.wait(10)
        self.optimized += 1


def test_a_compaction_waits_for_enough_bulk_loads_and_then_for_writes_to_pause() -> None:
    store, loaded, commits = CountingStore(), [0], [0]
    compaction = QuietCompaction(store, lambda: loaded[0], lambda: commits[0], after=1000, quiet=0.2, poll=0.01)  # type: ignore[arg-type]
    try:
        loaded[0] = 999
        time.sleep(0.4)
        assert store.optimized == 0 and compaction.state == "idle"  # not enough loaded
        loaded[0] = 1500
        assert compaction.state == "due"
        for _ in range(30):  # a stream of commits: never quiet for 0.2 s
            commits[0] += 1
            time.sleep(0.02)
        assert store.optimized == 0
        assert eventually(lambda: store.optimized == 1)  # then the pause
        assert compaction.state == "idle" and compaction.compactions == 1
        time.sleep(0.4)
        assert store.optimized == 1  # nothing new loaded: once
    finally:
        compaction.close()


def test_state_is_running_during_a_compaction_and_close_waits_for_it() -> None:
    store, loaded = CountingStore(), [0]
    store.release.clear()
    compaction = QuietCompaction(store, lambda: loaded[0], lambda: 0, after=1000, quiet=0.05, poll=0.01)  # type: ignore[arg-type]
    loaded[0] = 5000
    assert store.inside.wait(10)
    assert compaction.state == "running"
    closing = threading.Thread(target=compaction.close)
    closing.start()
    closing.join(0.2)
    assert closing.is_alive(), "close returned while the store was being compacted"
    store.release.set()
    closing.join(10)
    assert not closing.is_alive() and store.optimized == 1


def test_an_on_disk_store_is_compacted_after_a_large_load_aside(tmp_path: Path) -> None:
    kb = KnowledgeBase.open(tmp_path / "store")
    try:
        assert kb.compaction is not None and kb.compaction.state == "idle"
        kb.compaction.after, kb.compaction.quiet = 500, 0.1
        lines = [nt.triple(nt.iri(f"https://example.org/s{i}"), nt.iri("https://example.org/p"), nt.integer(i)) for i in range(600)]
        kb.writer.load_aside({GRAPH: lines})
        assert kb.writer.bulk_loaded == 600
        assert eventually(lambda: kb.compaction.compactions == 1)  # type: ignore[union-attr]
        assert len(list(kb.store.quads_for_pattern(None, None, None, NamedNode(GRAPH)))) == 600
    finally:
        kb.close()
    assert KnowledgeBase.open(None).compaction is None  # in memory: nothing to compact
