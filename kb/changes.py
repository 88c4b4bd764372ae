"""A change set: what write jobs remove and add, grouped by named graph."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

# Statements are kept as insertion-ordered sets (dicts with None values), so that merging the jobs of a
# group can cancel an earlier job's insert with a later job's delete in O(1).
Statements = dict[str, None]


@dataclass
class ChangeSet:
    """Statements (N-Triples lines, see `kb.ntriples`) to delete and insert, per graph IRI.

    Three kinds of change, for three kinds of resource:
    - `replace(graph, subject, lines)`: after the commit, `subject` has exactly these statements in `graph`
      (objects, robots, map settings: small resources that change as a whole). Every statement with that
      subject is removed first, whatever its lexical form, so a replacement can never leave a stale value.
    - `delete` / `insert`: single statements (a detection's link to its object, layout statements).
    - `append`: statements about resources minted once and never rewritten as a whole (frames, detections).
      The writer may load a large batch of them with pyoxigraph's bulk loader, several times faster than a
      transaction, before the transaction that commits the rest (see `kb.writer`).

    A subject is managed either by `replace` or by single statements, never both.

    `update(sparql)` records a raw SPARQL update (the SPARQL endpoint's and the graph store's writes). Like a
    graph drop it is committed on its own, after the jobs before it and before the jobs after it, so that a
    job that runs after it sees its effect in the store.
    """

    deletes: dict[str, Statements] = field(default_factory=dict)
    inserts: dict[str, Statements] = field(default_factory=dict)
    appends: dict[str, Statements] = field(default_factory=dict)
    replacements: dict[str, dict[str, list[str]]] = field(default_factory=dict)
    drops: list[str] = field(default_factory=list)
    updates: list[str] = field(default_factory=list)

    def replace(self, graph: str, subject: str, statements: list[str]) -> None:
        """Make `statements` the only statements of `subject` in `graph` (none: remove the subject)."""
        self.replacements.setdefault(graph, {})[subject] = statements

    def delete(self, graph: str, statements: Iterable[str]) -> None:
        """Remove `statements` from `graph`, also when an earlier job of the same group added them."""
        target = self.deletes.setdefault(graph, {})
        inserted = self.inserts.get(graph)
        appended = self.appends.get(graph)
        for line in statements:
            target[line] = None
            if inserted:
                inserted.pop(line, None)
            if appended:
                appended.pop(line, None)

    def insert(self, graph: str, statements: Iterable[str]) -> None:
        """Add `statements` to `graph`, also when an earlier job of the same group deleted them."""
        self._add(self.inserts, graph, statements)

    def append(self, graph: str, statements: Iterable[str]) -> None:
        """Like `insert`, for statements about resources never replaced as a whole (see the class)."""
        self._add(self.appends, graph, statements)

    def _add(self, into: dict[str, Statements], graph: str, statements: Iterable[str]) -> None:
        added = dict.fromkeys(statements)
        into.setdefault(graph, {}).update(added)
        deleted = self.deletes.get(graph)
        if deleted:
            # A later add wins over an earlier delete; it matters for appends, which may be bulk-loaded before
            # the transaction that runs the deletes.
            for text in added:
                deleted.pop(text, None)

    def drop_graph(self, graph: str) -> None:
        self.drops.append(graph)

    def update(self, sparql: str) -> None:
        """Run a SPARQL update, on its own, when the job commits (it must be valid: the job fails otherwise)."""
        self.updates.append(sparql)

    def merge(self, later: ChangeSet) -> None:
        """Add the changes of a job that ran after this one, as if they were committed after it.

        A graph drop cannot be ordered inside one transaction after other jobs' inserts, so callers commit a
        change set with drops on its own (the writer does).
        """
        for graph, lines in later.deletes.items():
            self.delete(graph, lines)
        for graph, lines in later.inserts.items():
            self.insert(graph, lines)
        for graph, lines in later.appends.items():
            self.append(graph, lines)
        for graph, subjects in later.replacements.items():
            self.replacements.setdefault(graph, {}).update(subjects)
        self.drops.extend(later.drops)
        self.updates.extend(later.updates)

    @property
    def append_count(self) -> int:
        return sum(len(v) for v in self.appends.values())

    @property
    def is_empty(self) -> bool:
        return not (self.drops or self.updates or self.replacements or any(self.deletes.values()) or any(self.inserts.values()) or self.append_count)
