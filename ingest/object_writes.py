"""Writing a map's objects back to the store, coalesced under load.

An object seen by several robots at 10 Hz changes dozens of times a second, and each change rewrites about a dozen
of its statements (position, size, score, existence, the fusion state): most of what ingestion writes. While several
clients stream into the map at once (`ingest.write_back` decides), a touched object that was written whole less than
`WRITE_INTERVAL` ago gets only its `vm:nDetections` rewritten; its other values follow at its next whole write: the
first batch after the interval, whether it touches the object or not; any batch that is not coalesced (it writes every
lagging object); or a flush job once the map is quiet, or the store closes.

What a crash leaves: every acknowledged detection, with its `vm:isPartOf` link, and object counts equal to their
links (the count is written with the links, in the same transaction); the values of objects written whole at most
`WRITE_INTERVAL` before the crash. While any object lags, the map's counters carry `vm:objectsBehind true`: a map
stored with it is rebuilt from its detections when it is next loaded (`ingest.map_state`), replaying the frames in
the order they arrived, which gives the objects live fusion had (see `ingest.refuse`).

A change that shows in queries is never coalesced: a new or removed object, a change of class, of room or of the
shown flag is written whole at once.
"""

from __future__ import annotations

from dataclasses import dataclass

from kb import mapping
from kb.changes import ChangeSet
from kb.iris import MapIris
from kb.records import ObjectRecord

WRITE_INTERVAL = 0.5
"""Seconds: under load, an object is written whole at most this often (its count every time). With 50 robots at
10 Hz the objects' whole writes were a third of what each frame committed at 0.2 s; at 0.5 s, 10 % more frames per
second commit (in-process, three interleaved runs: 396-407 vs 357-366 frames/s)."""


@dataclass(frozen=True, slots=True)
class WrittenObject:
    """An object as last written whole: its statements, when (monotonic seconds), and what queries see of it."""

    lines: list[str]
    at: float
    visible: tuple[str, str | None, bool]
    """(class, room, shown): a change of any of these is written whole at once."""


def visible(obj: ObjectRecord) -> tuple[str, str | None, bool]:
    return obj.class_iri, obj.room, obj.shown


@dataclass
class ObjectWrites:
    """What ingestion last wrote of one map's objects (in the writer thread only, like the rest of `MapState`)."""

    written: dict[int, WrittenObject]
    behind: set[int]
    """Objects whose stored values lag their detections (their count is current)."""
    marked: bool = False
    """Whether the stored counters say `vm:objectsBehind` (as last committed)."""

    @classmethod
    def empty(cls, marked: bool = False) -> ObjectWrites:
        return cls({}, set(), marked)

    def record(
        self, iris: MapIris, changes: ChangeSet, objects: dict[int, ObjectRecord], touched: set[int], *, coalesce: bool, now: float
    ) -> set[int]:
        """Record the statements of the `touched` objects (coalesced when `coalesce`), and write whole the lagging
        objects that are due (all of them unless `coalesce`); returns the numbers written whole that were not touched."""
        graph = iris.graph
        for number in touched:
            obj = objects.get(number)
            if obj is None:
                changes.replace(graph, iris.object(number), [])
                self.written.pop(number, None)
                self.behind.discard(number)
                continue
            last = self.written.get(number)
            if coalesce and last is not None and now - last.at < WRITE_INTERVAL and last.visible == visible(obj):
                changes.replace(graph, iris.object(number), mapping.object_count_statements(iris, last.lines, number, obj.detections))
                self.behind.add(number)
            else:
                self._whole(iris, changes, obj, now)
        caught_up: set[int] = set()
        for number in list(self.behind):
            obj = objects.get(number)
            if obj is None:
                self.behind.discard(number)
            elif not coalesce or now - self.written[number].at >= WRITE_INTERVAL:
                self._whole(iris, changes, obj, now)
                caught_up.add(number)
        return caught_up - touched

    def flush(self, iris: MapIris, changes: ChangeSet, objects: dict[int, ObjectRecord], now: float) -> set[int]:
        """Write every lagging object whole, and forget what was written (a job that writes objects by other means
        follows: a settings or layout change, a removal, a re-fusion). Returns the numbers written."""
        flushed = set(self.behind)
        for number in flushed:
            if number in objects:
                self._whole(iris, changes, objects[number], now)
        self.written.clear()
        self.behind.clear()
        return flushed

    def _whole(self, iris: MapIris, changes: ChangeSet, obj: ObjectRecord, now: float) -> None:
        lines = mapping.object_statements(iris, obj)
        changes.replace(iris.graph, iris.object(obj.number), lines)
        self.written[obj.number] = WrittenObject(lines, now, visible(obj))
        self.behind.discard(obj.number)
