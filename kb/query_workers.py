"""Client queries in worker processes, killed when they pass their deadline.

A worker is a child process (`python -m kb.query_workers`, talking over a socket pair) that opens a read-only
snapshot (`kb.snapshots`) and evaluates one request at a time (`kb.evaluation.evaluate`), answering with the
serialised bytes. The caller waits for the answer until
the request's deadline (plus a short grace, so that a query stopped cooperatively between rows can say so);
past it the worker is killed with SIGKILL, which stops any evaluation, also an ORDER BY or an aggregate over a
cartesian product that computes everything before its first row. A killed worker is replaced at once, in the
background.

Each worker's address space is limited (RLIMIT_AS), so a query that materialises a huge intermediate result
dies of it instead of taking the machine's memory; the caller reports it as stopped.
"""

from __future__ import annotations

import logging
import sys
import threading
import time
from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import Any

from kb import child_process, errors
from kb.errors import QueryStopped, QueryTimeout, StoreUnavailable, VimanticError
from kb.evaluation import QueryAnswer, QueryRequest, evaluate
from kb.snapshots import Snapshot, Snapshots

log = logging.getLogger(__name__)

GRACE = 0.25
"""Seconds past a deadline that a worker may take to report its own timeout before it is killed."""


def _worker_main(conn: Connection, memory_limit: int | None) -> None:
    """The loop of a worker process: (snapshot path, request) in, ("ok", answer) or ("error", kind, text) out."""
    import os
    import resource

    from pyoxigraph import Store

    # Client queries take what CPU ingestion leaves: a runaway query on a small machine must not slow the writer.
    os.nice(10)
    if memory_limit:
        resource.setrlimit(resource.RLIMIT_AS, (memory_limit, memory_limit))
    store: Any = None
    opened: str | None = None

    def answer(message: tuple[str, QueryRequest]) -> tuple[Any, ...]:
        nonlocal store, opened
        path, request = message
        try:
            if path != opened:
                store = None  # close the previous snapshot before opening the next
                store = Store.read_only(path)
                opened = path
            return ("ok", evaluate(store, request, time.monotonic() + request.timeout))
        except VimanticError as error:
            return ("error", type(error).__name__, str(error))
        except MemoryError:
            return ("error", "QueryStopped", "the query needed more memory than a query worker may use")
        except Exception as error:  # noqa: BLE001 - reported to the parent, which logs it
            return ("error", "internal", repr(error))

    child_process.serve(conn, answer)


@dataclass(eq=False)
class _Worker:
    process: Any
    conn: Connection
    snapshot: Snapshot | None = None


class WorkerPool:
    """At most `size` worker processes evaluating client queries over snapshots of one on-disk store.

    Args:
        snapshots: where the workers' read-only views come from.
        size: how many queries may run at once; more wait for a free worker (within their deadline).
        memory_limit_mb: each worker's address-space limit; 0 for none.
    """

    def __init__(self, snapshots: Snapshots, *, size: int = 2, memory_limit_mb: int = 4096) -> None:
        self._snapshots = snapshots
        self._size = max(1, size)
        self._memory_limit = memory_limit_mb * 1024 * 1024 if memory_limit_mb else None
        self._cond = threading.Condition()
        self._idle: list[_Worker] = []
        self._count = 0
        self._closed = False
        self.killed = 0
        """Workers killed at a deadline or found dead (for tests and the bench)."""

    def run(self, request: QueryRequest) -> QueryAnswer:
        """Evaluate `request` in a worker; blocks until the answer or the deadline.

        Raises:
            QueryTimeout: the deadline passed (the worker was killed) or no worker was free in time.
            QueryStopped: the worker died (its memory limit).
            QuerySyntaxError, InvalidInput: as `kb.evaluation.evaluate`.
        """
        deadline = time.monotonic() + request.timeout
        worker = self._acquire(deadline)
        try:
            snapshot = self._snapshots.current()  # held once for this request
        except BaseException:
            self._give_back(worker, healthy=True)
            raise
        previous = None
        if worker.snapshot is snapshot:
            self._snapshots.release(snapshot)  # the worker holds it already
        else:
            previous, worker.snapshot = worker.snapshot, snapshot
        healthy = False
        try:
            try:
                worker.conn.send((str(snapshot.path), request))
            except (OSError, ValueError) as error:
                raise QueryStopped("the query worker could not be reached; try again") from error
            if not worker.conn.poll(max(0.0, deadline - time.monotonic()) + GRACE):
                raise QueryTimeout(f"the query ran past its deadline of {request.timeout:g} s and was stopped")
            try:
                reply = worker.conn.recv()
            except (EOFError, OSError) as error:
                limit = f" of {self._memory_limit // (1024 * 1024)} MiB" if self._memory_limit else ""
                raise QueryStopped(f"the query was stopped: its worker ran out of memory (the limit{limit}) or died") from error
            healthy = True
        finally:
            self._give_back(worker, healthy)
            if previous is not None:
                # The worker has closed it to open `snapshot` (or the worker is gone).
                self._snapshots.release(previous)
        if reply[0] == "ok":
            answer: QueryAnswer = reply[1]
            return answer
        _, kind, message = reply
        if kind == "internal":
            log.error("query worker failed: %s", message)
            raise StoreUnavailable("the query failed inside the query worker; see the service log")
        kind_class = getattr(errors, kind, None)
        if not (isinstance(kind_class, type) and issubclass(kind_class, VimanticError)):
            kind_class = errors.InvalidInput
        raise kind_class(message)

    # ------------------------------------------------------------------ workers
    def _acquire(self, deadline: float) -> _Worker:
        with self._cond:
            while True:
                if self._closed:
                    raise StoreUnavailable("the query workers are stopped")
                if self._idle:
                    return self._idle.pop()
                if self._count < self._size:
                    self._count += 1
                    break
                if not self._cond.wait(max(0.0, deadline - time.monotonic())) and time.monotonic() >= deadline:
                    raise QueryTimeout(f"all {self._size} query workers stayed busy until the query's deadline")
        try:
            return self._spawn()
        except BaseException:
            with self._cond:
                self._count -= 1
                self._cond.notify()
            raise

    def _spawn(self) -> _Worker:
        process, conn = child_process.spawn("kb.query_workers", str(self._memory_limit or 0))
        return _Worker(process, conn)

    def _give_back(self, worker: _Worker, healthy: bool) -> None:
        if not healthy:
            self._discard(worker)
            # Replace it in the background, so that the next query does not wait for a new process.
            threading.Thread(target=self._replace, name="vimantic-query-worker-spawn", daemon=True).start()
        with self._cond:
            if healthy and not self._closed:
                self._idle.append(worker)
            else:
                self._count -= 1
            self._cond.notify()
        if healthy and self._closed:
            self._stop(worker)

    def _replace(self) -> None:
        with self._cond:
            if self._closed or self._count >= self._size:
                return
            self._count += 1
        try:
            worker = self._spawn()
        except OSError:
            log.exception("cannot start a query worker")
            with self._cond:
                self._count -= 1
            return
        with self._cond:
            if self._closed:
                self._count -= 1
            else:
                self._idle.append(worker)
                self._cond.notify()
                return
        self._stop(worker)

    def _discard(self, worker: _Worker) -> None:
        worker.process.kill()
        worker.process.wait(5)
        worker.conn.close()
        self.killed += 1
        if worker.snapshot is not None:
            self._snapshots.release(worker.snapshot)
            worker.snapshot = None

    def _stop(self, worker: _Worker) -> None:
        child_process.stop(worker.process, worker.conn, 2.0)
        if worker.snapshot is not None:
            self._snapshots.release(worker.snapshot)
            worker.snapshot = None

    def close(self) -> None:
        """Stop the idle workers; busy ones are stopped when their query ends."""
        with self._cond:
            self._closed = True
            idle, self._idle = self._idle, []
            self._cond.notify_all()
        for worker in idle:
            self._stop(worker)


if __name__ == "__main__":
    _worker_main(Connection(int(sys.argv[1])), int(sys.argv[2]) or None)
