"""One group of write jobs, one transaction: a `ChangeSet` as the SPARQL update that commits it.

Replaced subjects (objects, robots, counters) are diffed against what this store was last given for them, so that
an object that changes a few values writes only those: the statements each replaced subject was given are kept
per (graph, subject). Used by `kb.writer`: `commit` in its committer thread only; `load` (the bulk loader, which
touches none of that) also from the thread that calls `Writer.load_aside`.
"""

from __future__ import annotations

import threading
from collections.abc import Collection, Iterable, Mapping

from pyoxigraph import RdfFormat, Store

from kb.changes import ChangeSet
from kb.ntriples import iri
from kb.revisions import Revisions


class Transactions:
    """Commits change sets to `store`, remembering what each replaced subject was given."""

    def __init__(self, store: Store, revisions: Revisions | None = None) -> None:
        self.store = store
        self.revisions = revisions
        """Told of every commit and load once it has reached the store (`kb.revisions`), when given."""
        self.loaded = 0
        """Statements bulk-loaded so far (read by `kb.compaction` from another thread)."""
        self._loaded_lock = threading.Lock()  # the committer and the reasoner's `load_aside` both load
        self._written: dict[tuple[str, str], frozenset[str]] = {}
        """The statements each replaced subject was last given, so that the next replacement of the subject
        deletes and inserts only the difference (objects change a few values per merge)."""

    def commit(self, changes: ChangeSet, *, bulk: bool = False) -> None:
        """Commit `changes`: its appends through the bulk loader first when `bulk`, its raw updates, then the rest
        as one SPARQL update, which Oxigraph applies as one transaction (all of it or nothing).

        Raises:
            SyntaxError, RuntimeError, OSError: what the store raised; nothing of the last update was written.
        """
        if changes.is_empty:
            return
        try:
            self._commit(changes, bulk)
        finally:
            if self.revisions is not None:
                self.revisions.record(changes, appends=not bulk)  # after the store has it (or failed part way): see kb.revisions

    def _commit(self, changes: ChangeSet, bulk: bool) -> None:
        inserts: dict[str, list[str]] = {graph: list(lines) for graph, lines in changes.inserts.items()}
        deletes: dict[str, list[str]] = {graph: list(lines) for graph, lines in changes.deletes.items()}
        if bulk and changes.append_count:
            self.load(changes.appends)
        else:
            for graph, block in changes.appends.items():
                inserts.setdefault(graph, []).extend(block)
        if changes.updates:
            self._written.clear()  # a raw update may have changed any subject: forget what was written
        for sparql in changes.updates:
            self.store.update(sparql)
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
                self.store.update(" ;\n".join(operations))
            except BaseException:
                self._written.clear()  # the store did not change, but to be safe about what it holds, forget
                raise
        for key, lines in written.items():
            if lines:
                self._written[key] = lines
            else:
                self._written.pop(key, None)

    def load(self, by_graph: Mapping[str, Collection[str]]) -> None:
        """Add statements with the bulk loader (not a transaction: see docs/durability.md, "The bulk loader")."""
        nquads = [f"{line[:-1]}{iri(graph)} .\n" for graph, block in by_graph.items() for line in block]
        if not nquads:
            return
        try:
            self.store.bulk_load("".join(nquads), format=RdfFormat.N_QUADS)
        finally:
            if self.revisions is not None:
                self.revisions.record_load(by_graph)
        with self._loaded_lock:
            self.loaded += len(nquads)


def _graph_blocks(by_graph: Mapping[str, Iterable[str]]) -> str:
    return " ".join(f"GRAPH {iri(graph)} {{\n" + "\n".join(lines) + "\n}" for graph, lines in by_graph.items() if lines)
