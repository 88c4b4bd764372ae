"""A map's objects as `objects.rq` reads them, kept between task queries for as long as the writer leaves them alone.

Reading an object's sixteen properties costs Oxigraph about 0.1 ms (an index lookup each), so a finder over a class
of 30 objects spent 3–4 ms re-reading objects that had not changed since the last question. Here each question
still asks the store which objects are of the class (`object_candidates.rq`: two index walks), but an object's
properties are read again only when `kb.revisions` says that the object, or the room whose label its row carries,
changed since they were read: under a live stream that is the few objects the last frames merged into. A few stale
objects are read one by one (`object_properties.rq`), more than that with one query over the class (`objects.rq`).

A store without revisions (a remote one, which others may write) is read in full every time.
"""

from __future__ import annotations

import threading
import weakref
from dataclasses import dataclass
from typing import Any

from pyoxigraph import Literal, NamedNode

from kb.iris import MapIris
from kb.revisions import Revisions
from kb.store import KnowledgeBase
from queries.explain import Trace

Row = dict[str, Any]

ONE_BY_ONE = 6
"""Stale objects up to which each is read on its own (~0.5 ms each; a read of the whole class costs 3–4 ms for 30)."""

_INPUTS = frozenset({"graph", "class", "type", "minDetections", "minScore", "onlyShown"})
"""Columns of the queries' rows that are bound inputs (or, ?type, the candidate's), not the object's own values."""

_EVERY_OBJECT = {"minDetections": Literal(0), "minScore": Literal(float("-inf")), "onlyShown": Literal(False)}


@dataclass(frozen=True)
class _Kept:
    since: int
    """The revision clock before the read."""
    rows: tuple[Row, ...]
    """Its properties (no row: it lacks a required one; two: two rooms), without ?type."""

    def stale(self, revisions: Revisions, graph: str, name: str) -> bool:
        """Whether the object, or a room whose label a row carries, may have changed since the read."""
        rooms = (row["room"] for row in self.rows if row["room"] is not None)
        return revisions.changed(graph, name, self.since) or any(revisions.changed(graph, room, self.since) for room in rooms)


class KeptObjects:
    """The kept rows of one store's objects, by (graph, object IRI); safe to share between threads."""

    def __init__(self, max_objects: int = 200_000) -> None:
        self.max_objects = max_objects
        self._kept: dict[tuple[str, str], _Kept] = {}
        self._lock = threading.Lock()
        self.reads = 0
        """Objects whose properties were read from the store (the rest came from what was kept)."""

    def rows(self, kb: KnowledgeBase, iris: MapIris, trace: Trace, class_iri: str) -> list[Row]:
        """The rows `objects.rq` gives for every object of `class_iri` (or a subclass) in the map, unfiltered."""
        graph = iris.graph
        revisions = kb.revisions
        if revisions is None:
            return trace.select(kb, "queries", "objects", {"graph": NamedNode(graph), "class": NamedNode(class_iri), **_EVERY_OBJECT})
        revisions.watch(graph)
        since = revisions.now()  # before reading: a commit that lands during the reads counts as after them
        candidates = trace.select(kb, "queries", "object_candidates", {"graph": NamedNode(graph), "class": NamedNode(class_iri)})
        kept: dict[str, _Kept] = {}
        stale: list[str] = []
        for candidate in candidates:
            name = candidate["object"]
            entry = self._kept.get((graph, name))
            if entry is None or entry.stale(revisions, graph, name):
                stale.append(name)
            else:
                kept[name] = entry
        if stale:
            kept.update(self._read(kb, iris, trace, class_iri, stale, since))
        out: list[Row] = []
        for candidate in candidates:
            entry = kept.get(candidate["object"])
            if entry is not None:
                out += [{**row, "type": candidate["type"]} for row in entry.rows]
        return out

    def _read(self, kb: KnowledgeBase, iris: MapIris, trace: Trace, class_iri: str, stale: list[str], since: int) -> dict[str, _Kept]:
        graph = NamedNode(iris.graph)
        by_object: dict[str, list[Row]] = {name: [] for name in stale}
        if len(stale) <= ONE_BY_ONE:
            for name in stale:
                by_object[name] = trace.select(kb, "queries", "object_properties", {"graph": graph, "object": NamedNode(name)})
        else:
            seen: set[tuple[str, Any]] = set()
            for row in trace.select(kb, "queries", "objects", {"graph": graph, "class": NamedNode(class_iri), **_EVERY_OBJECT}):
                name = row["object"]
                if name in by_object and (name, row["room"]) not in seen:  # one row per room, whatever its types
                    seen.add((name, row["room"]))
                    by_object[name].append(row)
        fresh = {
            name: _Kept(since, tuple({k: value for k, value in row.items() if k not in _INPUTS} for row in rows))
            for name, rows in by_object.items()
        }
        with self._lock:
            if len(self._kept) + len(fresh) > self.max_objects:
                self._kept.clear()
            self._kept.update(((iris.graph, name), entry) for name, entry in fresh.items())
            self.reads += len(fresh)
        return fresh


_BY_STORE: weakref.WeakKeyDictionary[KnowledgeBase, KeptObjects] = weakref.WeakKeyDictionary()
_BY_STORE_LOCK = threading.Lock()


def kept_objects(kb: KnowledgeBase) -> KeptObjects:
    """The kept rows of `kb`'s objects (one set per open store, gone with it)."""
    with _BY_STORE_LOCK:
        kept = _BY_STORE.get(kb)
        if kept is None:
            kept = _BY_STORE[kb] = KeptObjects()
        return kept
