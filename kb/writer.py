"""The single writer of a store.

All writes to a store go through one thread, so that read-modify-write jobs (fusing detections into objects)
never race and a write is acknowledged only once it is in the store. Jobs waiting in the queue are grouped
into one transaction (group commit): under load, many small ingest requests cost one commit.

The transaction itself runs in a second thread, the committer (pyoxigraph releases the GIL while it writes),
so that the next group's jobs run while the previous group commits: a machine's second core takes the store's
work. Only jobs submitted with `overlap=True` run before the previous commit is done (ingestion, whose reads of
the store call `Writer.barrier` first); any other job starts once every earlier job is committed, as if the
writer were one thread.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable, Collection, Mapping
from concurrent.futures import Future
from dataclasses import dataclass, field
from typing import Any, TypeVar

from pyoxigraph import Store

from kb.changes import ChangeSet
from kb.errors import Conflict, QuerySyntaxError, StoreUnavailable
from kb.revisions import Revisions
from kb.transaction import Transactions

log = logging.getLogger(__name__)

T = TypeVar("T")
Job = Callable[[ChangeSet], T]
Rollback = Callable[[], None]


@dataclass
class _Pending:
    job: Callable[[ChangeSet], Any]
    future: Future[Any]
    rollback: Rollback | None
    overlap: bool = False


@dataclass(eq=False)
class _Segment:
    """Jobs committed together, handed from the writer thread to the committer."""

    changes: ChangeSet
    members: list[tuple[_Pending, Any]]
    bulk: bool
    done: threading.Event = field(default_factory=threading.Event)
    failure: BaseException | None = None
    """Why the commit failed (every member failed): the jobs run since on what it changed must fail too."""
    rollbacks: list[Rollback] = field(default_factory=list)
    """To run in the writer thread, which owns the in-memory state they reset."""


_STOP = object()


class Writer:
    """Runs write jobs one after another in a dedicated thread, and commits them in groups in a second one.

    A job is a function that receives a fresh `ChangeSet`, records what to delete and insert, and returns a
    result; the result is delivered through the job's future once the changes are committed. When a job raises,
    its changes are discarded and its future carries the exception; the other jobs of the group still commit.
    When the commit itself fails, every job of the group fails and its `rollback` (if given) runs in the writer
    thread, so that in-memory state derived from the store can be reloaded; so do the jobs that ran meanwhile on
    that state (the group being built while the failed one committed).

    A group takes the jobs waiting in the queue, and those that arrive while it runs, until it holds `max_group`
    jobs, or the queue is empty or its jobs have run for `max_group_seconds`, once the previous group is committed
    (until then it keeps taking the jobs that arrive, since it could not be handed over anyway): under load a
    commit carries many jobs, and the first job of a group waits for about one commit before its own.

    Args:
        store: the pyoxigraph store to write.
        max_group: the most jobs committed in one transaction.
        max_group_seconds: the time the jobs of one group may run before the group is committed (while nothing
            is being committed).
        bulk_threshold: appended statements of one job at or above which the group's appends go through the bulk
            loader (it writes new files, tens of milliseconds however small the load: worth it for large batches
            only, never for many small jobs that add up).
        revisions: told of every commit and load once it is in the store (`kb.revisions`).
    """

    def __init__(
        self,
        store: Store,
        *,
        max_group: int = 256,
        max_group_seconds: float = 0.01,
        bulk_threshold: int = 4000,
        revisions: Revisions | None = None,
    ) -> None:
        self._transactions = Transactions(store, revisions)
        self._queue: queue.Queue[Any] = queue.Queue()
        self._commits: queue.Queue[Any] = queue.Queue()
        self._max_group = max_group
        self._max_group_seconds = max_group_seconds
        self._bulk_threshold = bulk_threshold
        self._closed = False
        self.commits = 0
        """Transactions committed so far (read from any thread: a count that changed means a write happened)."""
        self.segment = 0
        """The number of the group being built (a new one after each hand-over): a job's store reads (after
        `barrier`) see every job of earlier groups, and none of the jobs of its own group that ran before it."""
        self._inflight: _Segment | None = None
        """The group the committer has, until the writer thread learns how its commit went (`_settle`)."""
        self._building: list[tuple[_Pending, Any]] = []
        """The jobs of the group being built (run, not yet handed over), with their results ..."""
        self._changes = ChangeSet()
        """... and their changes, merged."""
        self._bulk = False
        self.closing: list[Callable[[], None]] = []
        """Hooks called in the writer thread when it closes, before its last commit; the jobs they submit with
        `internal=True` join that commit (ingestion writes whole the objects it held back under load)."""
        self._in_closing = False
        self._joining: list[_Pending] = []
        self._thread = threading.Thread(target=self._run, name="vimantic-writer", daemon=True)
        self._committer = threading.Thread(target=self._commit_loop, name="vimantic-committer", daemon=True)
        self._committer.start()
        self._thread.start()

    def submit(self, job: Job[T], rollback: Rollback | None = None, *, overlap: bool = False, internal: bool = False) -> Future[T]:
        """Queue `job`; the returned future resolves with its result after the commit.

        With `overlap`, the job may run while earlier jobs are still being committed: it must call `barrier`
        before it reads the store, and leave alone what the change listeners of earlier jobs touch. `internal`
        is for the writer's `closing` hooks: such a job joins the writer's last commit.
        """
        from_hook = internal and self._in_closing and threading.current_thread() is self._thread
        if self._closed and not from_hook:
            raise StoreUnavailable("the store is closed; no more writes are accepted")
        future: Future[T] = Future()
        pending = _Pending(job, future, rollback, overlap)
        if from_hook:
            self._joining.append(pending)  # into the last commit
        else:
            self._queue.put(pending)
        return future

    def run(self, job: Job[T], timeout: float | None = None) -> T:
        """Submit `job` and wait for its result (for callers without an event loop).

        Called from inside a job (the writer thread itself: recovery when a job loads a map), `job` runs and
        commits at once in its own transaction, after every earlier group, since waiting for the queue would
        wait for the caller.
        """
        if threading.current_thread() is self._committer:
            # A change listener (they run here, after each commit) waiting for a job would wait for itself.
            raise RuntimeError("a change listener must not wait for a write job; submit it instead")
        if threading.current_thread() is self._thread:
            self.barrier()
            changes = ChangeSet()
            result = job(changes)
            self._transactions.commit(changes, bulk=changes.append_count >= self._bulk_threshold)
            self.commits += 1
            return result
        return self.submit(job).result(timeout)

    @property
    def bulk_threshold(self) -> int:
        """Appended statements at or above which the bulk loader is worth its fixed cost (see the class)."""
        return self._bulk_threshold

    @property
    def bulk_loaded(self) -> int:
        """Statements bulk-loaded so far (by commits' bulk path and `load_aside`)."""
        return self._transactions.loaded

    def load_aside(self, by_graph: Mapping[str, Collection[str]]) -> None:
        """Bulk-load statements now, in the caller's thread, beside the queue: the groups go on committing
        meanwhile instead of waiting behind the load (a large one takes a second or more).

        Only for statements that no job in the queue deletes, whose order against the caller's own later deletes
        the caller keeps (it waits for its earlier writes first, and loads before it submits what depends on it):
        the live reasoner's new entailments. Like the bulk path of a commit, not atomic (docs/durability.md).

        Raises:
            StoreUnavailable: the writer is closed.
            OSError, RuntimeError: what the store raised (part of the statements may be stored).
        """
        if self._closed:
            raise StoreUnavailable("the store is closed; no more writes are accepted")
        self._transactions.load(by_graph)

    def barrier(self) -> None:
        """From inside a job: return once every earlier group is committed, so that the store shows it (the jobs
        of the running group that came before stay invisible, as always). Elsewhere it does nothing.

        Raises:
            StoreUnavailable: an earlier group's commit failed; the calling job ran on state it had changed.
        """
        if threading.current_thread() is not self._thread:
            return
        failure = self._settle()
        if failure is not None:
            raise StoreUnavailable(f"an earlier write could not be committed: {failure}")

    def close(self, timeout: float = 30.0) -> None:
        """Commit what is queued, then stop the threads."""
        if self._closed:
            return
        self._closed = True
        self._queue.put(_STOP)
        self._thread.join(timeout)
        self._transactions.store = None  # type: ignore[assignment]  # release the RocksDB lock with the last reference

    # ------------------------------------------------------------------ the writer thread
    def _run(self) -> None:
        try:
            stop = False
            while not stop:
                first = self._queue.get()
                if first is _STOP:
                    break
                stop = self._run_group(first)
            # What was queued after the stop (submitters that raced `close`), then what the closing hooks add.
            while (item := self._next()) is not None:
                if item is not _STOP:
                    self._run_group(item)
            self._in_closing = True
            for hook in list(self.closing):
                try:
                    hook()
                except Exception:  # noqa: BLE001 - a hook's bug must not lose the last commit
                    log.exception("closing hook %r failed", hook)
            for pending in self._joining:
                if not pending.overlap:
                    self._settle()
                self._run_into_group(pending)
            self._hand_over()
            self._settle()
        finally:
            self._commits.put(_STOP)
            self._committer.join()

    def _run_group(self, first: _Pending) -> bool:
        """Run `first` and the jobs queued after it (see the class docstring), hand them over; True when asked to stop."""
        if self._inflight is not None and self._inflight.done.is_set():
            self._settle()  # learn of a failed commit before running jobs on what it changed
        started = time.perf_counter()
        pending, count, stop = first, 0, False
        while True:
            count += 1
            if not pending.overlap:
                self._settle()
            self._run_into_group(pending)
            if count >= self._max_group:
                break
            committing = self._inflight is not None and not self._inflight.done.is_set()
            if not committing and time.perf_counter() - started >= self._max_group_seconds:
                break
            item = self._next()
            if item is None and committing:
                item = self._next_while_committing()
            if item is None:
                break
            if item is _STOP:
                stop = True
                break
            pending = item
        self._hand_over()
        return stop

    def _run_into_group(self, pending: _Pending) -> None:
        """Run a job; its changes join the group being built (a drop or a raw update makes a group of its own)."""
        ran = self._run_job(pending)
        if ran is None:
            return
        result, changes = ran
        if changes.drops or changes.updates:
            # A drop or a raw update must not overtake earlier jobs' inserts, and later jobs must see its effect:
            # hand the earlier jobs over first, then this one alone.
            self._hand_over()
            self._changes, self._building = changes, [(pending, result)]
            self._bulk = changes.append_count >= self._bulk_threshold
            self._hand_over()
            return
        self._changes.merge(changes)
        self._building.append((pending, result))
        self._bulk = self._bulk or changes.append_count >= self._bulk_threshold

    def _next(self) -> Any:
        try:
            return self._queue.get_nowait()
        except queue.Empty:
            return None

    def _next_while_committing(self) -> Any:
        """The next queued item, if one arrives before the group being committed is done (else None): while the
        committer is busy the group may as well grow, since it could not be handed over anyway."""
        inflight = self._inflight
        while inflight is not None and not inflight.done.is_set():
            try:
                return self._queue.get(timeout=0.002)
            except queue.Empty:
                continue
        return None

    def _run_job(self, pending: _Pending) -> tuple[Any, ChangeSet] | None:
        """Run one job: its result and changes, or None when it was cancelled or raised (its future says so)."""
        if not pending.future.set_running_or_notify_cancel():
            return None
        changes = ChangeSet()
        try:
            return pending.job(changes), changes
        except BaseException as error:  # noqa: BLE001 - delivered to the submitter, never swallowed
            pending.future.set_exception(error)
            return None

    def _hand_over(self) -> None:
        """Give the group built so far to the committer, once the previous one is committed (commits keep order)."""
        self._settle()
        members, changes, bulk = self._building, self._changes, self._bulk
        self._building, self._changes, self._bulk = [], ChangeSet(), False
        self.segment += 1
        if not members:
            return
        segment = _Segment(changes, members, bulk)
        self._inflight = segment
        self._commits.put(segment)

    def _settle(self) -> BaseException | None:
        """Wait for the group being committed. If its commit failed, run its rollbacks, fail the jobs built since
        (they ran on what it changed) and drop their changes, and return why."""
        segment = self._inflight
        if segment is None:
            return None
        segment.done.wait()
        self._inflight = None
        for rollback in segment.rollbacks:
            rollback()
        if segment.failure is None:
            return None
        failure = StoreUnavailable(f"an earlier write could not be committed: {segment.failure}")
        for pending, _ in self._building:
            if pending.rollback is not None:
                pending.rollback()
            pending.future.set_exception(failure)
        self._building, self._changes, self._bulk = [], ChangeSet(), False
        return segment.failure

    # ------------------------------------------------------------------ the committer thread
    def _commit_loop(self) -> None:
        while True:
            segment = self._commits.get()
            if segment is _STOP:
                return
            try:
                self._finish(segment)
            finally:
                segment.done.set()

    def _finish(self, segment: _Segment) -> None:
        """Commit a group, then resolve the futures of its jobs. Their callbacks (the change listeners) run here,
        one group after another, and all of them before any job submitted without `overlap` starts."""
        changes, members = segment.changes, segment.members
        try:
            self._transactions.commit(changes, bulk=segment.bulk)
        except (SyntaxError, RuntimeError) as error:
            if not (changes.updates and len(members) == 1):
                self._fail(segment, error)
                return
            # A client's SPARQL update that the store refused (bad syntax, a graph that does not exist): its
            # own error, and the store is unchanged (one update, one transaction).
            pending = members[0][0]
            if pending.rollback is not None:
                segment.rollbacks.append(pending.rollback)
            pending.future.set_exception(QuerySyntaxError(str(error)) if isinstance(error, SyntaxError) else Conflict(str(error)))
            return
        except BaseException as error:  # noqa: BLE001 - every job of the group learns of the failure
            self._fail(segment, error)
            return
        self.commits += 1
        for pending, result in members:
            pending.future.set_result(result)

    def _fail(self, segment: _Segment, error: BaseException) -> None:
        """Every job of a group whose commit failed learns of it; its rollbacks run in the writer thread."""
        log.error("commit of %d jobs failed", len(segment.members), exc_info=error)
        segment.failure = error
        failure = StoreUnavailable(f"the write could not be committed: {error}")
        segment.rollbacks.extend(p.rollback for p, _ in segment.members if p.rollback is not None)
        for pending, _ in segment.members:
            pending.future.set_exception(failure)
