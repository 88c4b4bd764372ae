"""Freshness: each map's inferred graph follows every committed change, incrementally.

`LiveReasoning` listens to the ingestion's change feed. A change event (heard in the writer's committer thread, right after a
commit) carries the statements the job committed; the listener only notes them and queues one reasoning job per map
(a burst of events while one is pending joins it). The job runs in the reasoner's own thread, so that ingestion's
write jobs go on meanwhile (they share the interpreter, but the writer is never held for a whole reasoning job):

1. if the changes touched objects, it re-reads the evidence (objects, rooms, settings) and recomputes the confirmed
   objects and the room model's scores;
2. it gives the noted changes and the materialised statements' difference to the map's in-memory mirror
   (`reasoning.mirrors`): retracted statements go through DRed, new ones through semi-naive evaluation;
3. it submits the inferred graph's difference to the writer (one small job, which commits with the next group), and
   keeps the consistency report.

The mirrors run in the reasoner's thread, or (`process=True`, as `vimantic serve` runs) in a child process of their
own, where the parsing and set algebra of step 2, most of a job, take the other core instead of ingestion's
interpreter.

Jobs run one at a time, in order, so their writes commit in order. A map is loaded (and its inferred graph rewritten
whole) the first time it changes, after a failed job or write, and after a raw write to its graph
(`Ingestion.invalidate`, through `invalidation_listeners`). A write is acknowledged when it is committed; its
inferences follow (`settled()` waits for them).
"""

from __future__ import annotations

import logging
import os
import threading
import time
from collections import deque
from collections.abc import Callable
from concurrent import futures
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass

from typing import TYPE_CHECKING, TypeVar

from kb import maps
from kb.changes import ChangeSet
from kb.errors import StoreUnavailable
from kb.iris import MapIris
from kb.records import LayoutRecord
from kb.store import KnowledgeBase
from reasoning.closure import inferred_lines, posteriors_of, tbox_ancestors
from reasoning.consistency import ConsistencyReport
from reasoning.evidence import read_evidence
from reasoning.materialise import materialised_statements
from reasoning.mirror_process import NICENESS, MirrorProcess
from reasoning.mirrors import GraphChanges, Mirrors, MirrorsLost
from reasoning.model import THRESHOLD
from reasoning.priors import Priors, load_priors
from reasoning.tbox import TBox, load_tbox
from reasoning.terms import Triple3, graph_dump

if TYPE_CHECKING:  # reasoning reads the ingestion's feed; it needs nothing else of the ingest layer
    from ingest.events import ChangeEvent
    from ingest.service import Ingestion

log = logging.getLogger(__name__)

PACE_STATEMENTS = 500
"""New entailments per transaction when a job has more (about 25 ms of commit CPU with 10 robots streaming; see
`LiveReasoning._pace`)."""
PACE_SECONDS = 3.0
"""How long a job's entailments go in such transactions before the rest is bulk-loaded (when many are left)."""

T = TypeVar("T")


@dataclass
class _LiveMap:
    """What the reasoner keeps of a map beside its mirror."""

    iris: MapIris
    materialised: set[Triple3]
    """The confirmed objects and room scores as statements, as last given to the mirror."""
    asserted: int = 0
    inferred: int = 0
    """Statements of the map graph and of the inferred graph when the map was loaded."""
    layout: LayoutRecord | None = None
    """The map's layout as last read (it changes only with a layout event)."""


class LiveReasoning:
    """Keeps the inferred graph of every map of a store fresh; attach one per service.

    >>> from ingest import Ingestion
    >>> kb = KnowledgeBase.open(None)
    >>> live = LiveReasoning(kb, Ingestion(kb))
    >>> live.close(); kb.close()
    """

    def __init__(
        self,
        kb: KnowledgeBase,
        ingestion: Ingestion,
        *,
        threshold: float = THRESHOLD,
        min_interval: float = 0.0,
        max_share: float = 0.25,
        process: bool = False,
    ) -> None:
        self.kb = kb
        self.process = process
        """Whether the mirrors run in a child process (`reasoning.mirror_process`) rather than the reasoner's thread."""
        self._mirrors: Mirrors | MirrorProcess | None = None
        self._last_write: Future[object] | None = None
        """The reasoner's last write to an inferred graph (set and read in the reasoner's thread)."""
        self.ingestion = ingestion
        self.threshold = threshold
        self.min_interval = min_interval
        self.max_share = max_share
        """While changes keep coming, a map's reasoning jobs take at most this share of the time: the next job
        starts no sooner than `job time × (1 − share) / share` after the last one started (3× a 14 ms job: 42 ms),
        and never sooner than `min_interval`. The first change after a quiet spell is reasoned over at once. So a
        map stays fresh within tens of milliseconds, and reasoning cannot take the interpreter from ingestion."""
        self._last_job: dict[str, float] = {}
        self._last_start: dict[str, float] = {}
        self._maps: dict[str, _LiveMap] = {}
        self._pending: dict[str, list[ChangeEvent | None]] = {}
        self._scheduled: dict[str, Future[object]] = {}
        """Per map, the job queued and not yet started (later changes join it)."""
        self._unfinished: set[Future[object]] = set()
        """Every job queued or running whose write is not committed yet."""
        self._reports: dict[str, ConsistencyReport] = {}
        self._lock = threading.Lock()
        self._tbox: TBox | None = None
        self._priors: Priors | None = None
        self._ancestors: dict[str, frozenset[str]] | None = None
        self.job_seconds: deque[float] = deque(maxlen=1000)
        """How long each reasoning job took (compute only, before its commit)."""
        self.fresh_seconds: deque[float] = deque(maxlen=1000)
        """For each reasoning job, from the commit it follows (the first, for a burst) to its own commit."""
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="vimantic-reasoning", initializer=_lower_priority)
        """Runs the reasoning jobs, one at a time, in the order they were queued."""
        self._unsubscribe = ingestion.changes.subscribe(self._heard)
        ingestion.invalidation_listeners.append(self._invalidated)

    def close(self) -> None:
        """Stop following changes; queued jobs still run and submit their writes (before the store closes)."""
        self._unsubscribe()
        if self._invalidated in self.ingestion.invalidation_listeners:
            self.ingestion.invalidation_listeners.remove(self._invalidated)
        self._worker.shutdown(wait=True)
        if self._mirrors is not None:
            self._mirrors.close()

    # --------------------------------------------------------------------------------------- public
    @property
    def tbox(self) -> TBox:
        """The store's T-box, closed (loaded on first use)."""
        if self._tbox is None:
            self._tbox = load_tbox(self.kb)
        return self._tbox

    @property
    def mirrors(self) -> Mirrors | MirrorProcess:
        """The maps' mirrors (made on first use, with the T-box)."""
        if self._mirrors is None:
            tbox = self.tbox
            self._mirrors = MirrorProcess(tbox.schema, tbox.closure) if self.process else Mirrors(tbox.schema, tbox.closure)
        return self._mirrors

    @property
    def priors(self) -> Priors:
        if self._priors is None:
            self._priors = load_priors(self.kb)
        return self._priors

    @property
    def pending(self) -> int:
        """Reasoning jobs queued or running whose writes are not committed yet (what `settled` waits for)."""
        with self._lock:
            return len(self._unfinished)

    def report(self, map_id: str) -> ConsistencyReport | None:
        """The consistency report of the map's last reasoning job, if one ran."""
        with self._lock:
            return self._reports.get(map_id)

    def refresh(self, map_id: str) -> Future[tuple[int, int]]:
        """Rebuild a map's closure and inferred graph from the store; resolves, once committed, to the number of
        statements of the map graph and of the inferred graph."""

        def counts(state: _LiveMap | None) -> tuple[int, int]:
            return (0, 0) if state is None else (state.asserted, state.inferred)

        def job() -> Future[tuple[int, int]]:
            self._maps.pop(map_id, None)
            self._pending.setdefault(map_id, []).append(None)
            return self._reason(map_id, counts)

        return self._relayed(self._worker.submit(job))

    def settled(self) -> Future[None]:
        """Resolves once the reasoning of every change committed so far is committed too.

        An empty write job comes first: once it is committed, the change listeners of every earlier commit have run
        (the committer calls them in order), so every job they queued is known; then those jobs' writes."""
        done: Future[None] = Future()

        def after_barrier(_: object) -> None:
            with self._lock:
                waiting = list(self._unfinished)
            if not waiting:
                done.set_result(None)
                return

            def finish(_: object = None) -> None:
                if all(f.done() for f in waiting) and not done.done():
                    done.set_result(None)

            for future in waiting:
                future.add_done_callback(finish)

        self.kb.writer.submit(lambda changes: None).add_done_callback(after_barrier)
        return done

    # --------------------------------------------------------------------------------------- committer thread
    def _heard(self, event: ChangeEvent) -> None:
        """Note a committed change and queue the map's reasoning job (unless one is pending: it takes this too).

        A deleted map is noted as a reload; its job finds the map gone and forgets it (in the reasoner's thread,
        which alone touches the mirrors)."""
        self._pending.setdefault(event.map_id, []).append(None if event.kind == "map-deleted" else event)
        self._schedule(event.map_id)

    def _invalidated(self, map_id: str | None) -> None:
        """A raw write to the map: reload it, once that write is committed.

        Invalidation comes from inside the write job that makes the raw write (or from a failed commit), before its
        commit; the reasoner's thread does not wait for the writer, so the reload is queued behind an empty write job:
        when that one is committed, so is the raw write."""
        targets = list(self._maps) if map_id is None else [map_id]

        def reload(_: object) -> None:
            for target in targets:
                self._pending.setdefault(target, []).append(None)  # the next job reloads the map
                self._schedule(target)

        try:
            self.kb.writer.submit(lambda changes: None).add_done_callback(reload)
        except StoreUnavailable:
            pass  # closing: the next reasoner to open the store rebuilds every map

    def _schedule(self, map_id: str) -> Future[object]:
        """The map's pending reasoning job, queued unless one is pending already (bursts join it); queued at once
        after a quiet spell, or once the map's last job has had its share otherwise (see `max_share`)."""
        with self._lock:
            pending = self._scheduled.get(map_id)
            if pending is not None:
                return pending
            heard = time.perf_counter()
            proxy: Future[object] = Future()
            self._scheduled[map_id] = proxy
            self._unfinished.add(proxy)
            spacing = max(self.min_interval, self._last_job.get(map_id, 0.0) * (1.0 - self.max_share) / self.max_share)
            wait = self._last_start.get(map_id, float("-inf")) + spacing - heard
        proxy.add_done_callback(self._finished)
        proxy.add_done_callback(lambda _: self.fresh_seconds.append(time.perf_counter() - heard))

        def submit() -> None:
            try:
                work = self._worker.submit(self._reason, map_id, lambda state: state)
            except BaseException as error:  # noqa: BLE001 - closed while the timer waited
                proxy.set_exception(error)
                return
            work.add_done_callback(lambda done: _relay(done, proxy))

        if wait <= 0:
            submit()
        else:
            timer = threading.Timer(wait, submit)
            timer.daemon = True
            timer.start()
        return proxy

    def _finished(self, proxy: Future[object]) -> None:
        with self._lock:
            self._unfinished.discard(proxy)

    # --------------------------------------------------------------------------------------- reasoner thread
    def _reason(self, map_id: str, result: Callable[[_LiveMap | None], T]) -> Future[T]:
        """Run the map's reasoning job and submit its write; the future resolves with `result(state)` once committed."""
        out = ChangeSet()
        state = self._run(map_id, out)
        return self._write(map_id, out, result(state))

    def _write(self, map_id: str, out: ChangeSet, result: T) -> Future[T]:
        """Submit a job's inferred-graph changes; the future resolves with `result` once they are committed.

        The write job only merges `out` (it reads nothing), so it may run while earlier groups commit. If its commit
        fails, the mirror is ahead of the store: the map is reloaded by the next job, queued at once.

        More new entailments than `PACE_STATEMENTS` go first in transactions of that many, one after the other (see
        `_pace`), so that no robot's commit waits behind thousands of them. What is left after `PACE_SECONDS` (a
        batch import's job covers 20,000 or more), if many, is bulk-loaded here, in the reasoner's thread, beside the
        writer's queue: in the job's write they held every robot's commit behind them for up to 1.2 s. They are about
        subjects that lost nothing (`_write_delta`), and only this thread writes the inferred graphs: once this
        reasoner's earlier writes are committed, nothing queued can delete them."""
        if out.append_count > PACE_STATEMENTS:
            self._pace(map_id, out)
        if out.append_count >= self.kb.writer.bulk_threshold:
            if self._last_write is not None:
                futures.wait([self._last_write])  # its deletes must not land after these
            try:
                self.kb.writer.load_aside(out.appends)
            except Exception:
                self._maps.pop(map_id, None)  # the mirror is ahead of the store: reload at the next job
                self._invalidated(map_id)
                raise
            out.appends.clear()
        if out.is_empty:
            done: Future[T] = Future()
            done.set_result(result)
            return done

        def merge(changes: ChangeSet) -> T:
            changes.merge(out)
            return result

        written = self.kb.writer.submit(merge, rollback=lambda: self._invalidated(map_id), overlap=True)
        self._last_write = written  # type: ignore[assignment]
        return written

    def _pace(self, map_id: str, out: ChangeSet) -> None:
        """Commit `out`'s appends `PACE_STATEMENTS` at a time, each chunk once the one before is committed, until fewer
        than that are left, or, after `PACE_SECONDS`, as many as the writer bulk-loads; what is left stays in `out`.

        A bulk load makes RocksDB flush its memtable and stalls every commit beside it (with 10 robots, commits of
        130-300 statements took 180-657 ms during the loads, with 1-5 ms of CPU), and a few thousand entailments in
        one transaction hold the robots' frames of their group nearly as long (75-139 ms). A chunk adds about 25 ms
        to one group. Waiting here paces the reasoner too: while its writes lag, its next job gathers more changes.

        Raises:
            StoreUnavailable, OSError, RuntimeError: a chunk's commit failed; the map is reloaded at the next job.
        """
        deadline = time.monotonic() + PACE_SECONDS
        lines = [(graph, line) for graph, block in out.appends.items() for line in block]
        done = 0
        try:
            if self._last_write is not None:
                futures.wait([self._last_write])  # in order after the earlier writes
            bulk = self.kb.writer.bulk_threshold
            while (left := len(lines) - done) > PACE_STATEMENTS and (left < bulk or time.monotonic() < deadline):
                chunk = ChangeSet()
                for graph, line in lines[done : done + PACE_STATEMENTS]:
                    chunk.appends.setdefault(graph, {})[line] = None
                self.kb.writer.submit(_merging(chunk), overlap=True).result()
                done += PACE_STATEMENTS
        except Exception:
            self._maps.pop(map_id, None)  # the mirror is ahead of the store: reload at the next job
            self._invalidated(map_id)
            raise
        finally:
            self._last_write = None
        out.appends.clear()
        for graph, line in lines[done:]:
            out.appends.setdefault(graph, {})[line] = None

    def _relayed(self, work: Future[Future[T]]) -> Future[T]:
        """A future of `work`'s write (what `settled` waits for, like a scheduled job)."""
        proxy: Future[T] = Future()
        with self._lock:
            self._unfinished.add(proxy)  # type: ignore[arg-type]
        proxy.add_done_callback(self._finished)  # type: ignore[arg-type]
        work.add_done_callback(lambda done: _relay(done, proxy))  # type: ignore[arg-type]
        return proxy

    def _run(self, map_id: str, changes: ChangeSet) -> _LiveMap | None:
        """One reasoning job over the map's pending changes; fills `changes` with the inferred graph's difference."""
        with self._lock:
            self._scheduled.pop(map_id, None)
        pending = self._pending.pop(map_id, [])
        started = time.perf_counter()
        self._last_start[map_id] = started
        try:
            if not maps.map_exists(self.kb, map_id):
                if self._maps.pop(map_id, None) is not None:
                    self.mirrors.forget(map_id)
                with self._lock:
                    self._reports.pop(map_id, None)
                return None
            state = self._maps.get(map_id)
            iris = MapIris.of(map_id)
            sets = [None if e is None else e.changes for e in pending]
            if state is None or any(c is None or c.drops or getattr(c, "updates", None) for c in sets):
                state, report = self._load(iris, changes)
            else:
                # Confirmed objects and room scores depend on objects, the layout and the settings only: a batch
                # of localizations, or of detections that changed no object, leaves them as they are.
                if any(e is None or e.kind != "ingest" or e.objects for e in pending):
                    if any(e is None or e.kind in ("layout", "map-created") for e in pending):
                        state.layout = None
                    m_out, m_in = self._rematerialise(state)
                else:
                    m_out, m_in = set(), set()
                graph_changes = [GraphChanges.of(c, iris.graph) for c in sets if c is not None]
                try:
                    updated = self.mirrors.update(map_id, graph_changes, m_out, m_in)
                except MirrorsLost:
                    self._maps.clear()  # every mirror is gone: the other maps load at their next jobs
                    state, report = self._load(iris, changes)
                else:
                    _write_delta(changes, iris.inferred, updated.added, updated.removed)
                    report = updated.report
            with self._lock:
                self._reports[map_id] = report
            self._maps[map_id] = state
            return state
        except Exception:
            # A half-applied mirror is worse than none: the next job loads the map again.
            self._maps.pop(map_id, None)
            log.exception("reasoning over map %r failed; it will be reloaded", map_id)
            raise
        finally:
            self._last_job[map_id] = time.perf_counter() - started
            self.job_seconds.append(self._last_job[map_id])

    def _load(self, iris: MapIris, changes: ChangeSet) -> tuple[_LiveMap, ConsistencyReport]:
        """Load the map into its mirror and record how its stored inferred graph differs from what it entails.

        Only the difference is written: after a restart a large map's inferred graph is usually right already
        (845k statements for a 100k-detection map took 53 s to write again, inside a transaction). The stored
        graph is read once this reasoner's earlier writes are committed: only they change it."""
        if self._last_write is not None:
            futures.wait([self._last_write])
        dump = graph_dump(self.kb.store, iris.graph)
        state = _LiveMap(iris, set())
        state.materialised = set(self._materialised(state))
        stored = graph_dump(self.kb.store, iris.inferred)
        try:
            loaded = self.mirrors.load(iris.map_id, dump, state.materialised, stored)
        except MirrorsLost:
            self._maps.clear()
            loaded = self.mirrors.load(iris.map_id, dump, state.materialised, stored)
        state.asserted, state.inferred = loaded.asserted, loaded.inferred
        if loaded.whole:
            changes.drop_graph(iris.inferred)
            changes.insert(iris.inferred, inferred_lines(loaded.added))
        else:
            _write_delta(changes, iris.inferred, loaded.added, loaded.removed)
        return state, loaded.report

    def _materialised(self, state: _LiveMap) -> list[Triple3]:
        if state.layout is None:
            state.layout = maps.read_layout(self.kb, state.iris)
        evidence = read_evidence(self.kb, state.iris.map_id, state.layout)
        if self._ancestors is None:
            self._ancestors = tbox_ancestors(self.tbox)
        posteriors = posteriors_of(evidence, self.priors, self._ancestors)
        return materialised_statements(evidence, posteriors, self.threshold)

    def _rematerialise(self, state: _LiveMap) -> tuple[set[Triple3], set[Triple3]]:
        now = set(self._materialised(state))
        gone, new = state.materialised - now, now - state.materialised
        state.materialised = now
        return gone, new


def _lower_priority() -> None:
    """The reasoner's thread at the niceness of the reasoner's child (Linux nice is per thread), and so the threads
    of its bulk loads, which inherit it: under load the robots' writes get the cores first."""
    try:
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), NICENESS)
    except (AttributeError, OSError):  # not Linux, or not allowed: the default priority
        pass


def _write_delta(changes: ChangeSet, graph: str, added: set[Triple3], removed: set[Triple3]) -> None:
    """The inferred graph's change: what left it deleted; what entered it appended when its subject lost nothing.

    Appends may go through the bulk loader, before the transaction (see `kb.writer`): that is safe here because a
    subject that also lost statements changes inside the transaction (no reader sees a room with its old and its new
    category), and because every map's inferred graph is rebuilt from the map when reasoning starts, so a crash
    between the two leaves nothing stale. Most of a batch's entailments are about its new detections."""
    if removed:
        changes.delete(graph, [f"{s} {p} {o} ." for s, p, o in removed])
    if added:
        touched = {t[0] for t in removed}
        changes.insert(graph, [f"{s} {p} {o} ." for s, p, o in added if s in touched])
        changes.append(graph, [f"{s} {p} {o} ." for s, p, o in added if s not in touched])


def _merging(chunk: ChangeSet) -> Callable[[ChangeSet], None]:
    """A writer job that adds `chunk` to its group's changes."""

    def job(changes: ChangeSet) -> None:
        changes.merge(chunk)

    return job


def _relay(done: Future[Future[T]], proxy: Future[T]) -> None:
    """Resolve `proxy` as the future that `done` resolved with resolves (or with `done`'s error)."""
    error = done.exception()
    if error is not None:
        proxy.set_exception(error)
        return
    def resolve(written: Future[T]) -> None:
        failure = written.exception()
        if failure is not None:
            proxy.set_exception(failure)
        else:
            proxy.set_result(written.result())

    done.result().add_done_callback(resolve)
