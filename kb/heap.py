"""The garbage collector in a long-running server: the long-lived heap frozen, so that collections stay short.

A map's in-memory state (fusion tracks, the reasoner's closure and indexes) is millions of objects that live as long
as the process. CPython's cyclic collector rescans them at every full collection: with 50 robots streaming, 18 full
collections took 3.5 s of a 25 s run, the longest 381 ms, and acknowledgements waited behind them. `gc.freeze()`
moves every object alive now to a permanent generation that collections skip; objects freed by reference counting
(nearly all of them: the state holds no cycles) are still freed at once. What freezing costs is cyclic garbage that
was alive at a freeze: it waits for the next `gc.unfreeze()`, which `HeapFreezer` does every `reclaim_every` seconds,
followed by one full collection (one long pause, rarely).
"""

from __future__ import annotations

import gc
import threading
import time

FREEZE_EVERY = 1.0
"""Seconds between freezes: what survived a second is long-lived."""
RECLAIM_EVERY = 600.0
"""Seconds between thaws, each followed by a full collection of the whole heap."""


class HeapFreezer:
    """A daemon thread that freezes the heap every `freeze_every` seconds and thaws and collects it every
    `reclaim_every` seconds; `stop()` thaws it for good.

    >>> freezer = HeapFreezer(freeze_every=0.01, reclaim_every=0.05).start()
    >>> time.sleep(0.1); freezer.stop(); gc.get_freeze_count()
    0
    """

    def __init__(self, *, freeze_every: float = FREEZE_EVERY, reclaim_every: float = RECLAIM_EVERY) -> None:
        self.freeze_every = freeze_every
        self.reclaim_every = reclaim_every
        self._stopped = threading.Event()
        self._thread = threading.Thread(target=self._run, name="vimantic-heap", daemon=True)

    def start(self) -> HeapFreezer:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stopped.set()
        self._thread.join()
        gc.unfreeze()

    def _run(self) -> None:
        thawed = time.monotonic()
        while not self._stopped.wait(self.freeze_every):
            if time.monotonic() - thawed >= self.reclaim_every:
                gc.unfreeze()
                gc.collect()
                thawed = time.monotonic()
            gc.freeze()
