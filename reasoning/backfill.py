"""New entailments written beside ingestion, a chunk at a time, in a thread of their own.

A busy map's reasoning job finds thousands of new statements: 50 robots at 10 Hz make 2,500 detections a second,
and each entails eight (`sosa:Observation`, `prov:Entity` and `owl:Thing` types, the inverse links from its object
and frame and their super-properties, its robot by the property chain). Bulk-loaded beside the writer's queue
(10k-100k statements every few seconds), they made RocksDB flush its memtable and take new files in while every
robot's commit waited; committed with the robots' groups instead, they doubled each group's commit.

So they are queued here and a thread of their own (at the reasoner's niceness) inserts them, `chunk` statements per
transaction (`Writer.insert_aside`), while the writer's groups go on committing. When that does not keep up and
`bulk_from` statements are queued, it bulk-loads the queue (`Writer.load_aside`) instead.

Order against deletes: statements are queued with the reasoner's last write (`after`) and inserted once it is
committed, so that a delete it holds cannot land after them. The reasoner withdraws (`discard`) the statements its
next write deletes before submitting that write, and waits for the chunk being inserted if it holds any of them.
So a statement is inserted after the deletes submitted before it and before those submitted after it, or never. A map whose graph is dropped or rewritten is `forget`-ten; a chunk inserted for it
meanwhile is undone by the map's reload (which writes how the stored graph differs from what it entails).
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable, Collection, Iterable, Mapping
from concurrent import futures
from concurrent.futures import Future
from dataclasses import dataclass, field
from itertools import islice

log = logging.getLogger(__name__)

CHUNK = 100
"""Statements per transaction: a couple of milliseconds to commit. With 10 robots, chunks of 100 took their ack
p99 from 88-119 ms (bulk loads) to 17-25 ms; chunks of 500 left stalls of up to half a second in some runs."""

BULK_FROM = 20_000
"""Queued statements from which the queue is bulk-loaded: a second of 50 robots' entailments. On 2 cores, chunks
fall behind from about 20 robots on; the inferred graph's lag stays bounded by this."""

Lines = Mapping[str, Collection[str]]
"""N-Triples lines by graph."""


@dataclass(eq=False)
class _Batch:
    """One job's statements: its future resolves once all of them are written or withdrawn."""

    outstanding: int
    done: Future[None] = field(default_factory=Future)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def settle(self, count: int, error: BaseException | None = None) -> None:
        with self.lock:
            self.outstanding -= count
            finish = not self.done.done() and (error is not None or self.outstanding <= 0)
        if finish:
            if error is not None:
                self.done.set_exception(error)
            else:
                self.done.set_result(None)


_Item = tuple[str, str, str, _Batch]
"""A queued statement: its map, graph, N-Triples line and batch."""


class Backfill:
    """Inserts queued statements with `insert` (one transaction per chunk) in its own thread; `lost(map_id)` is
    called when a chunk could not be inserted, so that the caller reloads the map whose statements did not land."""

    def __init__(
        self,
        insert: Callable[[Lines], None],
        load: Callable[[Lines], None],
        lost: Callable[[str], None],
        *,
        chunk: int = CHUNK,
        bulk_from: int = BULK_FROM,
        initializer: Callable[[], None] | None = None,
    ) -> None:
        self._insert = insert
        self._load = load
        self._lost = lost
        self.chunk = chunk
        self.bulk_from = bulk_from
        self._pending: dict[tuple[str, str], dict[str, _Batch]] = {}
        """Per (map, graph), the queued statements in order, each with the batch it came in."""
        self._size = 0
        self._after: Future[object] | None = None
        """The last write the queued statements must follow (see the module)."""
        self._inserting: set[tuple[str, str]] = set()
        """The (graph, line) of the chunk being inserted."""
        self._after_chunk: list[Future[None]] = []
        """Resolved once the chunk being inserted is committed (`forget`)."""
        self._closed = False
        self._changed = threading.Condition()
        """Guards the queue; signalled when statements are queued and when a chunk is done. Batches are settled
        outside it (their futures' callbacks run then)."""
        self._thread = threading.Thread(target=self._run, args=(initializer,), name="vimantic-backfill", daemon=True)
        self._thread.start()

    @property
    def size(self) -> int:
        """Statements queued, not yet being inserted."""
        with self._changed:
            return self._size

    @property
    def busy(self) -> bool:
        """Whether statements are queued or being inserted."""
        with self._changed:
            return bool(self._size or self._inserting)

    def add(self, map_id: str, by_graph: Lines, after: Future[object] | None = None) -> Future[None]:
        """Queue statements of a map, to insert once `after` (a write) is done; the future resolves once each is
        inserted or withdrawn."""
        batch = _Batch(sum(len(lines) for lines in by_graph.values()))
        replaced: list[_Batch] = []
        with self._changed:
            for graph, lines in by_graph.items():
                queued = self._pending.setdefault((map_id, graph), {})
                for line in lines:
                    earlier = queued.pop(line, None)
                    if earlier is None:
                        self._size += 1
                    else:
                        replaced.append(earlier)  # queued twice: the later batch writes it
                    queued[line] = batch
            if after is not None:
                self._after = after
            self._changed.notify_all()
        for earlier in replaced:
            earlier.settle(1)
        batch.settle(0)
        return batch.done

    def discard(self, map_id: str, graph: str, lines: Iterable[str]) -> None:
        """Withdraw statements that a write about to be submitted deletes; if the chunk being inserted holds any
        of them, return once it is committed (the delete must come after it)."""
        withdrawn: list[_Batch] = []
        with self._changed:
            queued = self._pending.get((map_id, graph), {})
            wait = False
            for line in lines:
                batch = queued.pop(line, None)
                if batch is not None:
                    withdrawn.append(batch)
                elif (graph, line) in self._inserting:
                    wait = True
            self._size -= len(withdrawn)
            while wait and self._inserting:
                self._changed.wait()
        for batch in withdrawn:
            batch.settle(1)

    def forget(self, map_id: str | None) -> Future[None]:
        """Withdraw everything queued for a map (every map when None); the future resolves once the chunk being
        inserted, if any, is committed (a reload reads the stored graph after it)."""
        withdrawn: list[_Batch] = []
        with self._changed:
            for key in [k for k in self._pending if map_id is None or k[0] == map_id]:
                queued = self._pending.pop(key)
                withdrawn.extend(queued.values())
                self._size -= len(queued)
            settled: Future[None] = Future()
            if self._inserting:
                self._after_chunk.append(settled)
            else:
                settled.set_result(None)
        for batch in withdrawn:
            batch.settle(1)
        return settled

    def close(self, timeout: float = 60.0) -> None:
        """Insert what is queued, then stop the thread."""
        with self._changed:
            self._closed = True
            self._changed.notify_all()
        self._thread.join(timeout)

    # ----------------------------------------------------------------------------------------- internals
    def _run(self, initializer: Callable[[], None] | None) -> None:
        if initializer is not None:
            initializer()
        while True:
            with self._changed:
                while not self._size and not self._closed:
                    self._changed.wait()
                if not self._size:
                    return
                after = self._after
            if after is not None:
                futures.wait([after])  # its deletes first (it resolves, failed or not, once committed or refused)
            with self._changed:
                bulk = self._size >= self.bulk_from
                taken = self._take(self._size if bulk else self.chunk)
                self._inserting = {(graph, line) for _, graph, line, _ in taken}
            error: BaseException | None = None
            try:
                (self._load if bulk else self._insert)(_by_graph(taken))
            except BaseException as failure:  # noqa: BLE001 - the maps are reloaded; the thread goes on
                log.warning("inserting %d inferred statements failed; their maps will be reloaded", len(taken), exc_info=failure)
                error = failure
            with self._changed:
                self._inserting = set()
                waiting, self._after_chunk = self._after_chunk, []
                self._changed.notify_all()
            for settled in waiting:
                settled.set_result(None)
            _settle_all(taken, error)
            if error is not None:
                for map_id in {item[0] for item in taken}:
                    self._lost(map_id)

    def _take(self, count: int) -> list[_Item]:
        taken: list[_Item] = []
        for key in list(self._pending):
            queued = self._pending[key]
            for line in list(islice(queued, count - len(taken))):
                taken.append((key[0], key[1], line, queued.pop(line)))
            if not queued:
                del self._pending[key]
            if len(taken) >= count:
                break
        self._size -= len(taken)
        return taken


def _by_graph(taken: list[_Item]) -> dict[str, list[str]]:
    by_graph: dict[str, list[str]] = {}
    for _, graph, line, _ in taken:
        by_graph.setdefault(graph, []).append(line)
    return by_graph


def _settle_all(taken: list[_Item], error: BaseException | None = None) -> None:
    counts: dict[_Batch, int] = {}
    for item in taken:
        counts[item[3]] = counts.get(item[3], 0) + 1
    for batch, count in counts.items():
        batch.settle(count, error)
