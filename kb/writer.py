"""The single writer of a store.

All writes to a store go through one thread, so that read-modify-write jobs (fusing detections into objects)
never race and a write is acknowledged only once it is in the store. Jobs waiting in the queue are grouped
into one transaction (group commit): under load, many small ingest requests cost one commit.
"""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Callable, Iterable, Mapping
from concurrent.futures import Future
from dataclasses import dataclass
from typing import Any, TypeVar

from pyoxigraph import RdfFormat, Store

from kb.changes import ChangeSet
from kb.errors import Conflict, QuerySyntaxError, StoreUnavailable
from kb.ntriples import iri

log = logging.getLogger(__name__)

T = TypeVar("T")
Job = Callable[[ChangeSet], T]
Rollback = Callable[[], None]


@dataclass
class _Pending:
    job: Callable[[ChangeSet], Any]
    future: Future[Any]
    rollback: Rollback | None


_STOP = object()


class Writer:
    """Runs write jobs one after another in a dedicated thread.

    A job is a function that receives a fresh `ChangeSet`, records what to delete and insert, and returns a
    result; the result is delivered through the job's future once the changes are committed. When a job raises,
    its changes are discarded and its future carries the exception; the other jobs of the group still commit.
    When the commit itself fails, every job of the group fails and its `rollback` (if given) runs, so that
    in-memory state derived from the store can be reloaded.

    Args:
        store: the pyoxigraph store to write.
        max_group: the most jobs committed in one transaction.
        bulk_threshold: appended statements at or above which they go through the bulk loader.
    """

    def __init__(self, store: Store, *, max_group: int = 256, bulk_threshold: int = 4000) -> None:
        self._store = store
        self._queue: queue.Queue[Any] = queue.Queue()
        self._max_group = max_group
        self._bulk_threshold = bulk_threshold
        self._closed = False
        self.commits = 0
        self._written: dict[tuple[str, str], frozenset[str]] = {}
        """The statements each replaced subject was last given by this writer, so that the next replacement of
        the subject deletes and inserts only the difference (objects change a few values per merge)."""
        self._thread = threading.Thread(target=self._run, name="vimantic-writer", daemon=True)
        self._thread.start()

    def submit(self, job: Job[T], rollback: Rollback | None = None) -> Future[T]:
        """Queue `job`; the returned future resolves with its result after the commit."""
        if self._closed:
            raise StoreUnavailable("the store is closed; no more writes are accepted")
        future: Future[T] = Future()
        self._queue.put(_Pending(job, future, rollback))
        return future

    def run(self, job: Job[T], timeout: float | None = None) -> T:
        """Submit `job` and wait for its result (for callers without an event loop).

        Called from inside a job (the writer thread itself: recovery when a job loads a map), `job` runs and
        commits at once in its own transaction, since waiting for the queue would wait for the caller.
        """
        if threading.current_thread() is self._thread:
            changes = ChangeSet()
            result = job(changes)
            self._commit(changes)
            self.commits += 1
            return result
        return self.submit(job).result(timeout)

    def close(self, timeout: float = 30.0) -> None:
        """Commit what is queued, then stop the thread."""
        if self._closed:
            return
        self._closed = True
        self._queue.put(_STOP)
        self._thread.join(timeout)
        self._store = None  # type: ignore[assignment]  # release the RocksDB lock with the last reference

    def _run(self) -> None:
        while True:
            first = self._queue.get()
            if first is _STOP:
                return
            group = [first]
            stop = False
            while len(group) < self._max_group:
                try:
                    item = self._queue.get_nowait()
                except queue.Empty:
                    break
                if item is _STOP:
                    stop = True
                    break
                group.append(item)
            self._run_group(group)
            if stop:
                return

    def _run_group(self, group: list[_Pending]) -> None:
        segment = ChangeSet()
        members: list[tuple[_Pending, Any]] = []
        for pending in group:
            if not pending.future.set_running_or_notify_cancel():
                continue
            changes = ChangeSet()
            try:
                result = pending.job(changes)
            except BaseException as error:  # noqa: BLE001 - delivered to the submitter, never swallowed
                pending.future.set_exception(error)
                continue
            if changes.drops or changes.updates:
                # A drop or a raw update must not overtake earlier jobs' inserts, and later jobs must see its
                # effect: commit the earlier jobs first, then this one alone.
                self._finish(segment, members)
                segment, members = ChangeSet(), []
                self._finish(changes, [(pending, result)])
                continue
            segment.merge(changes)
            members.append((pending, result))
        self._finish(segment, members)

    def _finish(self, changes: ChangeSet, members: list[tuple[_Pending, Any]]) -> None:
        """Commit `changes`, then resolve the futures of the jobs that made them."""
        if not members:
            return
        try:
            self._commit(changes)
        except (SyntaxError, RuntimeError) as error:
            if not (changes.updates and len(members) == 1):
                self._fail(members, error)
                return
            # A client's SPARQL update that the store refused (bad syntax, a graph that does not exist): its
            # own error, and the store is unchanged (one update, one transaction).
            pending = members[0][0]
            if pending.rollback is not None:
                pending.rollback()
            pending.future.set_exception(QuerySyntaxError(str(error)) if isinstance(error, SyntaxError) else Conflict(str(error)))
            return
        except BaseException as error:  # noqa: BLE001 - every job of the group learns of the failure
            self._fail(members, error)
            return
        self.commits += 1
        for pending, result in members:
            pending.future.set_result(result)

    def _fail(self, members: list[tuple[_Pending, Any]], error: BaseException) -> None:
        """Every job of a group whose commit failed learns of it, and rolls back its in-memory state."""
        log.error("commit of %d jobs failed", len(members), exc_info=error)
        failure = StoreUnavailable(f"the write could not be committed: {error}")
        for pending, _ in members:
            if pending.rollback is not None:
                pending.rollback()
            pending.future.set_exception(failure)

    def _commit(self, changes: ChangeSet) -> None:
        if changes.is_empty:
            return
        inserts: dict[str, list[str]] = {graph: list(lines) for graph, lines in changes.inserts.items()}
        deletes: dict[str, list[str]] = {graph: list(lines) for graph, lines in changes.deletes.items()}
        if changes.append_count >= self._bulk_threshold:
            nquads = [f"{line[:-1]}{iri(graph)} .\n" for graph, block in changes.appends.items() for line in block]
            self._store.bulk_load("".join(nquads), format=RdfFormat.N_QUADS)
        else:
            for graph, block in changes.appends.items():
                inserts.setdefault(graph, []).extend(block)
        if changes.updates:
            self._written.clear()  # a raw update may have changed any subject: forget what was written
        for sparql in changes.updates:
            self._store.update(sparql)
        for graph in changes.drops:
            for key in [k for k in self._written if k[0] == graph]:
                del self._written[key]
        operations = [f"DROP SILENT GRAPH {iri(graph)}" for graph in changes.drops]
        patterns: list[str] = []
        written: dict[tuple[str, str], frozenset[str]] = {}
        for graph, subjects in changes.replacements.items():
            g = iri(graph)
            for subject, lines in subjects.items():
                new = frozenset(lines)
                old = self._written.get((graph, subject))
                if old is None:
                    # Not written by this writer yet (loaded from the store): remove whatever the subject has.
                    # Subjects are IRIs minted by kb.iris and checked by iri(); no client text reaches this line.
                    patterns.append(f"DELETE WHERE {{ GRAPH {g} {{ {iri(subject)} ?p ?o }} }}")
                    inserts.setdefault(graph, []).extend(new)
                else:
                    # Written by this writer: only what changed is deleted and inserted (an object merging a
                    # detection keeps its type, room and first-seen time; a robot keeps its name).
                    deletes.setdefault(graph, []).extend(old - new)
                    inserts.setdefault(graph, []).extend(new - old)
                written[(graph, subject)] = new
        if any(deletes.values()):
            operations.append("DELETE DATA { " + _graph_blocks(deletes) + " }")
        operations.extend(patterns)
        if any(inserts.values()):
            operations.append("INSERT DATA { " + _graph_blocks(inserts) + " }")
        if operations:
            try:
                # One update request is one transaction in Oxigraph: all of it or nothing.
                self._store.update(" ;\n".join(operations))
            except BaseException:
                self._written.clear()  # the store did not change, but to be safe about what it holds, forget
                raise
        for key, lines in written.items():
            if lines:
                self._written[key] = lines
            else:
                self._written.pop(key, None)


def _graph_blocks(by_graph: Mapping[str, Iterable[str]]) -> str:
    return " ".join(f"GRAPH {iri(graph)} {{\n" + "\n".join(lines) + "\n}" for graph, lines in by_graph.items() if lines)
