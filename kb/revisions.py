"""When the writer last changed what: a clock that lets a reader keep what it read from the store until it changes.

The writer is the only way into an embedded store, so it knows every change. After each commit and bulk load has
reached the store, `Transactions` tells `Revisions` what it wrote, and the clock advances. A reader takes
`now()` *before* it reads; what it read is still what the store holds while `changed(graph, subject, since)`
says no. Recording after the store has the change is what makes that safe: a read that overlaps a commit sees a
clock from before the commit's record, so the commit counts as a change after it.

Subjects are tracked only in the graphs a reader has asked to `watch` (recording a bulk load of entailments
subject by subject would cost the reasoner time for nobody), and at most `max_subjects` per graph: beyond that
the graph's memory is dropped and everything read from it counts as changed. A raw SPARQL update may change
anything, so it changes every graph. Subjects also fall into *kinds*, the first path segment of IRIs minted
under the graph (`…/map/m/room/kitchen` is a "room"; the graph's own IRI is kind ""; anything else is "*"), so
that a reader of a map's layout can ask whether any room or door changed, including rooms it has not seen.

>>> from kb.changes import ChangeSet
>>> revisions = Revisions()
>>> revisions.watch("urn:g")
>>> since = revisions.now()
>>> changes = ChangeSet()
>>> changes.replace("urn:g", "urn:g/object/1", ["<urn:g/object/1> <urn:p> 1 ."])
>>> revisions.record(changes)
>>> revisions.changed("urn:g", "urn:g/object/1", since), revisions.changed("urn:g", "urn:g/object/2", since)
(True, False)
>>> revisions.kinds_changed("urn:g", {"object"}, since), revisions.kinds_changed("urn:g", {"room"}, since)
(True, False)
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field

from kb.changes import ChangeSet

OTHER = "*"
"""The kind of a subject not minted under its graph's IRI (or a blank node)."""


@dataclass
class _Graph:
    whole: int
    """The clock at which everything in the graph last counted as changed (watched, dropped, forgotten)."""
    subjects: dict[str, int] = field(default_factory=dict)
    kinds: dict[str, int] = field(default_factory=dict)


class Revisions:
    """The writer's change clock (see the module docstring); all methods are safe from any thread."""

    def __init__(self, max_subjects: int = 100_000) -> None:
        self.max_subjects = max_subjects
        self._lock = threading.Lock()
        self._clock = 0
        self._everything = 0
        """The clock of the last raw update: it may have changed any graph."""
        self._graphs: dict[str, _Graph] = {}

    def now(self) -> int:
        """The clock; take it before reading what you will compare later."""
        return self._clock

    def watch(self, graph: str) -> None:
        """Track the subjects of `graph` from now on (what was read from it before counts as changed)."""
        with self._lock:
            if graph not in self._graphs:
                self._clock += 1
                self._graphs[graph] = _Graph(whole=self._clock)

    def changed(self, graph: str, subject: str, since: int) -> bool:
        """Whether `subject` in `graph` may have changed after the clock read `since` (True when not watched)."""
        tracked = self._graphs.get(graph)
        if tracked is None or max(tracked.whole, self._everything) > since:
            return True
        return tracked.subjects.get(subject, 0) > since

    def kinds_changed(self, graph: str, kinds: Iterable[str], since: int) -> bool:
        """Whether any subject of these kinds (see the module docstring) in `graph` may have changed after `since`."""
        tracked = self._graphs.get(graph)
        if tracked is None or max(tracked.whole, self._everything) > since:
            return True
        return any(tracked.kinds.get(kind, 0) > since for kind in kinds)

    # ------------------------------------------------------------------ the writer's side
    def record(self, changes: ChangeSet, *, appends: bool = True) -> None:
        """A commit of `changes` reached the store (or failed part way: either way it counts as a change).

        `appends=False`: its appends went through the bulk loader, which recorded them (`record_load`).
        """
        by_lines = [changes.deletes, changes.inserts] + ([changes.appends] if appends else [])
        with self._lock:
            self._clock += 1
            if changes.updates:
                self._everything = self._clock
            for graph in changes.drops:
                if (tracked := self._graphs.get(graph)) is not None:
                    tracked.whole = self._clock
                    tracked.subjects.clear()
            for graph, subjects in changes.replacements.items():
                self._note(graph, lambda subjects=subjects: subjects)
            for by_graph in by_lines:
                for graph, lines in by_graph.items():
                    self._note(graph, lambda lines=lines: _subjects(lines))

    def record_load(self, by_graph: Mapping[str, Iterable[str]]) -> None:
        """A bulk load of these statements (N-Triples lines by graph) ended."""
        with self._lock:
            self._clock += 1
            for graph, lines in by_graph.items():
                self._note(graph, lambda lines=lines: _subjects(lines))

    def _note(self, graph: str, subjects: Callable[[], Iterable[str]]) -> None:
        """Record the subjects `subjects()` gives, only when `graph` is watched: a graph nobody reads (the reasoner's
        inferred graphs, 100k-line loads) costs no parsing, which took 39 ms per 100k lines under the lock."""
        tracked = self._graphs.get(graph)
        if tracked is None:
            return
        clock, base = self._clock, graph + "/"
        for subject in subjects():
            tracked.subjects[subject] = clock
            tracked.kinds[_kind(subject, graph, base)] = clock
        if len(tracked.subjects) > self.max_subjects:
            tracked.subjects.clear()
            tracked.whole = clock


def _subjects(lines: Iterable[str]) -> set[str]:
    """The subjects of N-Triples lines (IRIs without their brackets, blank nodes as written)."""
    subjects = set()
    for line in lines:
        if line.startswith("<"):
            subjects.add(line[1 : line.index(">")])
        else:
            subjects.add(line.split(" ", 1)[0])
    return subjects


def _kind(subject: str, graph: str, base: str) -> str:
    if subject == graph:
        return ""
    if subject.startswith(base):
        return subject[len(base) :].split("/", 1)[0]
    return OTHER
