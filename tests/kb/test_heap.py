"""The heap freezer: long-lived objects leave the collector's generations, and frozen cyclic garbage is reclaimed."""

from __future__ import annotations

import gc
import time
import weakref

from kb.heap import HeapFreezer


class Node:
    def __init__(self) -> None:
        self.me = self  # a reference cycle: only the cyclic collector frees it


def test_a_frozen_cycle_is_reclaimed_at_the_next_thaw() -> None:
    freezer = HeapFreezer(freeze_every=0.02, reclaim_every=0.3).start()
    try:
        node = Node()
        alive = weakref.ref(node)
        deadline = time.monotonic() + 5
        while gc.get_freeze_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert gc.get_freeze_count() > 0, "the freezer should have frozen the heap"
        time.sleep(0.05)  # frozen with the rest now
        del node
        gc.collect()
        assert alive() is not None, "a frozen cycle is not collected before a thaw"
        while alive() is not None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert alive() is None, "the thaw's full collection frees it"
    finally:
        freezer.stop()
    assert gc.get_freeze_count() == 0
