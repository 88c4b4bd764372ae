"""When ingestion coalesces object writes, and when the objects it held back are written whole.

Coalescing (`ingest.object_writes`) pays off when several clients stream into one map at once: then a batch's
objects are written whole at most every `WRITE_INTERVAL` and only their counts in between. A client that sends a
batch, waits for its answer and sends the next is never coalesced, so it always reads back the objects as fusion has
them. Objects still lagging when the map's batches stop coming are written whole by a flush job, once the map has
had no unanswered batch for `WRITE_INTERVAL` (and when the store closes).
"""

from __future__ import annotations

import threading
import time
from collections import Counter
from collections.abc import Callable

from ingest.object_writes import WRITE_INTERVAL


class WriteBack:
    """Counts each map's unanswered ingest batches, and schedules the flush jobs (`flush(map_id)` submits one).

    Thread-safe: batches are submitted and answered on other threads than the writer's.
    """

    def __init__(self, flush: Callable[[str], None], interval: float = WRITE_INTERVAL) -> None:
        self._flush = flush
        self._interval = interval
        self._lock = threading.Lock()
        self._unanswered: Counter[str] = Counter()
        self._last_seen: dict[str, float] = {}
        self._timers: dict[str, threading.Timer] = {}
        self._submitting = 0
        self._closed = False

    @property
    def pending(self) -> bool:
        """Whether a flush job is due and not yet submitted (once False, a writer job submitted after it commits
        after every flush so far)."""
        with self._lock:
            return bool(self._timers) or self._submitting > 0

    def submitted(self, map_id: str) -> None:
        """An ingest batch of the map was submitted."""
        with self._lock:
            self._unanswered[map_id] += 1
            self._last_seen[map_id] = time.monotonic()

    def answered(self, map_id: str) -> None:
        """The batch was committed (or failed); call it before its submitter hears of it."""
        with self._lock:
            self._unanswered[map_id] -= 1
            if not self._unanswered[map_id]:
                del self._unanswered[map_id]
            self._last_seen[map_id] = time.monotonic()

    def coalesce(self, map_id: str) -> bool:
        """In the batch's job: whether other batches of the map are unanswered (several clients at once)."""
        with self._lock:
            return self._unanswered[map_id] > 1

    def behind(self, map_id: str) -> None:
        """In a job that left objects of the map lagging: make sure a flush comes once the map is quiet."""
        with self._lock:
            if self._closed or map_id in self._timers:
                return
            self._arm(map_id, self._interval)

    def close(self) -> None:
        """Cancel the pending timers (the store is closing: its last commit writes what lags)."""
        with self._lock:
            self._closed = True
            timers, self._timers = list(self._timers.values()), {}
        for timer in timers:
            timer.cancel()

    def _arm(self, map_id: str, delay: float) -> None:
        timer = threading.Timer(delay, self._due, (map_id,))
        timer.daemon = True
        self._timers[map_id] = timer
        timer.start()

    def _due(self, map_id: str) -> None:
        with self._lock:
            if self._closed:
                return
            quiet = time.monotonic() - self._last_seen.get(map_id, 0.0)
            if self._unanswered[map_id] or quiet < self._interval:
                self._arm(map_id, max(self._interval - quiet, 0.01) if not self._unanswered[map_id] else self._interval)
                return
            del self._timers[map_id]
            self._submitting += 1
        try:
            self._flush(map_id)
        finally:
            with self._lock:
                self._submitting -= 1
