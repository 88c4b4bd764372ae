"""Ingestion: map lifecycle and batches of messages, each a job for the store's single writer.

Every public method returns a `concurrent.futures.Future` that resolves once the change is committed, so
callers acknowledge a robot only after its data is in the store. The per-map state lives in the writer
thread alone.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable
from concurrent.futures import Future
from dataclasses import dataclass, replace
from typing import TypeVar

from pyoxigraph import NamedNode

from ingest.events import ChangeEvent, ChangeFeed
from ingest.fusion import FusionContext
from ingest.layout import LayoutIn, SettingsIn, layout_record
from ingest.map_state import MapState
from ingest.observation import REMOVED
from ingest.parse import IngestMessage, Rejected
from ingest.pipeline import BatchRejected, BatchReport, apply_batch, catch_up_objects, flush_objects
from ingest.refuse import RefuseReport, refuse_map
from ingest.write_back import WriteBack
from kb import maps, mapping
from kb import vocabulary as v
from kb.changes import ChangeSet
from kb.errors import NotFound, StoreUnavailable
from kb.iris import MapIris, validate_map_id
from kb.ontology import load_vocabulary
from kb.queryfiles import load_query
from kb.records import MapSettings, ObjectRecord
from kb.store import KnowledgeBase

log = logging.getLogger(__name__)
T = TypeVar("T")


@dataclass(frozen=True)
class PutResult:
    created: bool
    rooms: int
    doors: int


class Ingestion:
    """The write side of vimantic over one knowledge base."""

    def __init__(self, kb: KnowledgeBase) -> None:
        self.kb = kb
        self.objects = load_vocabulary(kb, v.OBJECT)
        self.room_categories = load_vocabulary(kb, v.ROOM)
        self.fusion = FusionContext.load(kb, self.objects)
        """The confusion model and constants of the default fusion, shared by every map."""
        self._states: dict[str, MapState] = {}
        self.changes = ChangeFeed()
        """Subscribe here to hear of every committed change (see `ingest.events`)."""
        self.invalidation_listeners: list[Callable[[str | None], None]] = []
        """Called (in the writer thread) with the map id, or None for all maps, whenever `invalidate` is."""
        self.write_back = WriteBack(self._flush_later)
        """When object writes are coalesced, and when what lags is written (see `ingest.write_back`)."""
        kb.writer.closing.append(self._closing)

    # ---------------------------------------------------------------- maps
    def put_map(self, map_id: str, layout: LayoutIn) -> Future[PutResult]:
        """Create a map, or replace its layout and settings (objects and detections stay, rooms are reassigned).

        Raises (through the future or at once):
            InvalidInput: an invalid map id or layout.
        """
        validate_map_id(map_id)
        record = layout_record(layout, self.room_categories)
        iris = MapIris.of(map_id)

        def job(changes: ChangeSet) -> PutResult:
            exists = maps.map_exists(self.kb, map_id)
            current = maps.read_settings(self.kb, iris) if exists else MapSettings()
            settings = layout.settings.to_record() if layout.settings is not None else current
            if not exists:
                maps.create_map(changes, iris, record, settings)
                self._states.pop(map_id, None)
                return PutResult(True, len(record.rooms), len(record.doors))
            maps.replace_layout(self.kb, changes, iris, record, settings)
            state = self._state(map_id)
            flush_objects(state, changes)
            state.manager.touched.clear()
            state.change(settings, record)
            for number in state.manager.touched:
                obj = state.manager.objects[number]
                changes.replace(iris.graph, iris.object(number), mapping.object_statements(iris, obj))
            return PutResult(False, len(record.rooms), len(record.doors))

        return self._submit(job, map_id, lambda r: ChangeEvent(map_id, "map-created" if r.created else "layout"))

    def delete_map(self, map_id: str) -> Future[None]:
        validate_map_id(map_id)

        def job(changes: ChangeSet) -> None:
            if not maps.map_exists(self.kb, map_id):
                raise NotFound(f"there is no map {map_id!r}")
            maps.delete_map(changes, MapIris.of(map_id))
            self._states.pop(map_id, None)

        return self._submit(job, map_id, lambda _: ChangeEvent(map_id, "map-deleted"))

    # ---------------------------------------------------------------- messages
    def ingest(
        self,
        map_id: str,
        messages: list[tuple[int, IngestMessage]],
        *,
        rejected: list[Rejected] | None = None,
        partial: bool = False,
    ) -> Future[BatchReport]:
        """Apply a batch of messages to a map; the future resolves with the counts once it is committed.

        Raises (through the future):
            NotFound: no such map.
            BatchRejected: a message was refused and `partial` is False; nothing was written.
        """
        validate_map_id(map_id)
        self.write_back.submitted(map_id)

        def job(changes: ChangeSet) -> BatchReport:
            state = self._state(map_id)
            try:
                report = apply_batch(
                    state, self.objects, messages, changes, rejected=rejected, partial=partial, kb=self.kb,
                    coalesce=self.write_back.coalesce(map_id),
                )
                if state.writes.behind:
                    self.write_back.behind(map_id)
                return report
            except BatchRejected:
                raise
            except BaseException:
                # The in-memory state may be half-changed while the change set is discarded: reload it.
                self._forget(map_id)
                raise

        try:
            return self._submit(
                job, map_id, lambda r: ChangeEvent(map_id, "ingest", frozenset(r.objects_touched), frozenset(r.robots_touched), r.detections),
                overlap=True,  # its reads of the store (a map's first load, merges) wait for earlier commits
                answered=lambda: self.write_back.answered(map_id),
            )
        except BaseException:
            self.write_back.answered(map_id)  # refused at once (the store is closed)
            raise

    def delete_object(self, map_id: str, number: int) -> Future[ObjectRecord]:
        """Remove an object (a person says it is wrong); its detections stay, marked `filteredOut "removed"`."""
        validate_map_id(map_id)
        iris = MapIris.of(map_id)

        def job(changes: ChangeSet) -> ObjectRecord:
            state = self._state(map_id)
            if number not in state.manager.objects:
                raise NotFound(f"map {map_id!r} has no object {number}")
            flush_objects(state, changes)
            removed = state.manager.remove(number)
            state.manager.touched.discard(number)
            links = self.kb.select(
                load_query("kb", "object_detection_links"),
                {"graph": NamedNode(iris.graph), "object": NamedNode(iris.object(number))},
            )
            for row in links:
                robot, seq, index = iris.detection_key(str(row["detection"]))
                changes.delete(iris.graph, [mapping.detection_link_statement(iris, robot, seq, index, number, None)])
                changes.insert(iris.graph, [mapping.detection_link_statement(iris, robot, seq, index, None, REMOVED)])
            changes.replace(iris.graph, iris.object(number), [])
            return removed

        return self._submit(job, map_id, lambda r: ChangeEvent(map_id, "object-removed", frozenset({r.number})))

    def put_settings(self, map_id: str, settings: SettingsIn) -> Future[MapSettings]:
        """Replace a map's object-manager settings; later detections are filtered and fused with them.

        Raises (through the future or at once):
            InvalidInput: an invalid map id. NotFound: no such map.
        """
        validate_map_id(map_id)
        record = settings.to_record()

        def job(changes: ChangeSet) -> MapSettings:
            state = self._state(map_id)
            flush_objects(state, changes)
            changes.replace(state.iris.graph, state.iris.settings, mapping.settings_statements(state.iris, record))
            state.manager.touched.clear()
            state.change(record)
            for number in state.manager.touched:
                obj = state.manager.objects[number]
                changes.replace(state.iris.graph, state.iris.object(number), mapping.object_statements(state.iris, obj))
            return record

        return self._submit(job, map_id, lambda _: ChangeEvent(map_id, "settings"))

    def refuse(self, map_id: str, mode: str | None = None) -> Future[RefuseReport]:
        """Rebuild a map's objects from its stored detections, with its settings or in `mode` (see `ingest.refuse`).

        Raises (through the future or at once):
            InvalidInput: an invalid map id or mode. NotFound: no such map.
        """
        validate_map_id(map_id)

        def job(changes: ChangeSet) -> RefuseReport:
            state = self._state(map_id)
            flush_objects(state, changes)
            return refuse_map(self.kb, state, changes, mode)

        # A re-fusion follows a change of settings, and listeners treat it as one (the page reloads the map).
        return self._submit(job, map_id, lambda _: ChangeEvent(map_id, "settings"))

    # ---------------------------------------------------------------- plumbing
    def _submit(
        self, job: Callable[[ChangeSet], T], map_id: str, event: Callable[[T], ChangeEvent], *, overlap: bool = False,
        internal: bool = False, answered: Callable[[], None] | None = None,
    ) -> Future[T]:
        """Queue a job (see `Writer.submit` for `overlap` and `internal`); once it is committed, publish its change
        event, then (after `answered`) resolve its future."""
        recorded: list[ChangeSet] = []

        def recording(changes: ChangeSet) -> T:
            recorded.append(changes)
            return job(changes)

        inner = self.kb.writer.submit(recording, rollback=lambda: self._forget(map_id), overlap=overlap, internal=internal)
        outer: Future[T] = Future()

        def done(future: Future[T]) -> None:
            if answered is not None:
                answered()
            error = future.exception()
            if error is not None:
                outer.set_exception(error)
                return
            result = future.result()
            self.changes.publish(replace(event(result), changes=recorded[0] if recorded else None))
            outer.set_result(result)

        inner.add_done_callback(done)
        return outer

    # ---------------------------------------------------------------- state
    def _state(self, map_id: str) -> MapState:
        state = self._states.get(map_id)
        if state is None:
            state = self._states[map_id] = MapState.load(self.kb, map_id, self.fusion)
            if state.recovered:
                # Loading repaired the map in a write of its own (see `MapState.load`): followers re-read it.
                for listener in list(self.invalidation_listeners):
                    listener(map_id)
        return state

    def _flush_later(self, map_id: str) -> None:
        """Queue a job that writes whole the objects of the map that lag (it has been quiet: `WriteBack`)."""
        try:
            self._submit(lambda changes: self._flush(map_id, changes), map_id, lambda flushed: ChangeEvent(map_id, "ingest", flushed), overlap=True)
        except StoreUnavailable:
            pass  # closing: its last commit writes them (`_closing`)

    def _closing(self) -> None:
        """The writer is closing (`Writer.closing`): its last commit writes whole every object that lags."""
        self.write_back.close()
        for map_id, state in list(self._states.items()):
            if state.writes.behind:
                self._submit(
                    lambda changes, m=map_id: self._flush(m, changes), map_id, lambda flushed, m=map_id: ChangeEvent(m, "ingest", flushed),
                    overlap=True, internal=True,
                )

    def _flush(self, map_id: str, changes: ChangeSet) -> frozenset[int]:
        state = self._states.get(map_id)
        return frozenset() if state is None else frozenset(catch_up_objects(state, changes))

    def invalidate(self, map_id: str | None = None) -> None:
        """Forget the in-memory state of `map_id` (of every map when None): the next job reloads it from the store.

        For raw writes to map graphs (SPARQL updates, the graph store, imports). Call it from inside the write
        job that makes the raw write (`ChangeSet.update`), so that it runs in the writer thread and the next
        job, which runs after that commit, loads the new state.
        """
        if map_id is None:
            self._states.clear()
        else:
            self._states.pop(map_id, None)
        for listener in list(self.invalidation_listeners):
            listener(map_id)

    def rewritten(self, map_ids: Iterable[str] | None = None, *, also: Iterable[str] = ()) -> Future[list[str]]:
        """Tell the change listeners that map graphs were written directly: a "rewritten" event for each map of
        `map_ids` (None: every map in the store) and of `also` (say, the maps that existed before the write, which
        it may have dropped), without changes, so that each listener re-reads the map.

        Call it once the raw write is committed: the job is queued after it, so it runs after that commit, in the
        writer thread, where it calls the listeners as for any change. The future resolves with the maps told.
        """
        named = None if map_ids is None else list(map_ids)
        extra = list(also)

        def job(changes: ChangeSet) -> list[str]:
            told = sorted({*(maps.list_maps(self.kb) if named is None else named), *extra})
            # Published here rather than in a done callback, which may run in the caller's thread; the job writes
            # nothing, so the write the listeners hear of is already committed.
            for map_id in told:
                self.changes.publish(ChangeEvent(map_id, "rewritten"))
            return told

        return self.kb.writer.submit(job)

    def _forget(self, map_id: str) -> None:
        self._states.pop(map_id, None)
