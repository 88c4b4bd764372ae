"""Compaction once a store is quiet after bulk loads.

Bulk loads (large ingest batches, the live reasoner's entailments) hand RocksDB new sorted files that overlap the
ones already there, and reads must look into each of them: on a map of 100k detections just imported, the finder's
query over the objects took 3.3 ms, and 2.3 ms once `Store.optimize` (RocksDB's manual compaction, 0.6 s there)
had merged them. RocksDB compacts on its own too, but lazily. So once enough has been bulk-loaded and no write has
come for a while, the store is compacted in a thread of its own (pyoxigraph releases the interpreter meanwhile, and
writes that arrive go on: RocksDB compacts beside them). A busy stream never pauses long enough: it is never
compacted under it.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from typing import Literal

from pyoxigraph import Store

log = logging.getLogger(__name__)

AFTER_STATEMENTS = 100_000
"""Bulk-loaded statements since the last compaction that make one due."""
QUIET_SECONDS = 2.0
"""How long no write must have come before a due compaction starts."""

State = Literal["idle", "due", "running"]


class QuietCompaction:
    """Compacts `store` when `loaded()` (statements bulk-loaded so far) has grown by `after` and neither it nor
    `commits()` has changed for `quiet` seconds; checked every `poll` seconds in a daemon thread."""

    def __init__(
        self,
        store: Store,
        loaded: Callable[[], int],
        commits: Callable[[], int],
        *,
        after: int = AFTER_STATEMENTS,
        quiet: float = QUIET_SECONDS,
        poll: float = 0.5,
    ) -> None:
        self._store = store
        self._loaded = loaded
        self._commits = commits
        self.after = after
        self.quiet = quiet
        self._poll = poll
        self._compacted_at = loaded()
        self._running = False
        self.compactions = 0
        """Compactions done so far."""
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="vimantic-compaction", daemon=True)
        self._thread.start()

    @property
    def state(self) -> State:
        """'running', 'due' (enough was bulk-loaded: it starts once writes pause), or 'idle'."""
        if self._running:
            return "running"
        return "due" if self._due(self._loaded()) else "idle"

    def close(self) -> None:
        """Stop checking; a compaction under way is waited for (the store must outlive it)."""
        self._stop.set()
        self._thread.join()
        self._store = None  # type: ignore[assignment]  # the RocksDB lock goes with the store's last reference

    def _run(self) -> None:
        seen, since = (self._loaded(), self._commits()), time.monotonic()
        while not self._stop.wait(self._poll):
            now = (self._loaded(), self._commits())
            if now != seen:
                seen, since = now, time.monotonic()
                continue
            if self._due(now[0]) and time.monotonic() - since >= self.quiet:
                self._compact(now[0])

    def _due(self, loaded: int) -> bool:
        return loaded - self._compacted_at >= self.after

    def _compact(self, loaded: int) -> None:
        self._running = True
        started = time.perf_counter()
        try:
            self._store.optimize()
        except (OSError, RuntimeError) as error:  # a failed compaction loses nothing; try again after the next loads
            log.warning("compacting the store failed: %s", error)
        else:
            self.compactions += 1
            log.info("store compacted after %d bulk-loaded statements in %.1f s", loaded - self._compacted_at, time.perf_counter() - started)
        finally:
            self._compacted_at = loaded
            self._running = False
