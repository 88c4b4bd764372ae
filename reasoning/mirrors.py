"""Each map's closure in memory, fed the committed change sets, in the reasoner's thread or in a process of its own.

A mirror is one map's `Materialization` plus the statements of its replaced subjects (objects, robots, settings: a
replacement retracts the subject's old statements). `LiveReasoning` decides when and over what to reason and writes
the results; the mirrors do the parsing and set algebra, which is most of a reasoning job's time. `Mirrors` runs
them in the caller's thread; `reasoning.mirror_process.MirrorProcess` runs the same `Mirrors` in a child process,
so that reasoning takes the machine's second core rather than the interpreter that ingestion needs. What goes to a
mirror is the change sets' N-Triples lines; what comes back is the inferred graph's difference.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

from kb.changes import ChangeSet
from reasoning.consistency import ConsistencyReport, check
from reasoning.engine import Materialization
from reasoning.schema import Schema
from reasoning.terms import Triple3, canonical, canonical_each, parse_dump


class MirrorsLost(RuntimeError):
    """The mirrors' process died (and was restarted empty): every map must be loaded again."""


@dataclass(frozen=True, slots=True)
class GraphChanges:
    """What one committed change set did to a map graph, as N-Triples lines (applied in the writer's order:
    deletes, then the replaced subjects' old statements out, then the added statements)."""

    deletes: list[str]
    replaced: dict[str, list[str]]
    """Subject IRI -> its statements now."""
    added: list[str]
    """Inserted and appended statements."""

    @classmethod
    def of(cls, changes: ChangeSet, graph: str) -> GraphChanges:
        return cls(
            list(changes.deletes.get(graph, ())),
            dict(changes.replacements.get(graph, {})),
            [*changes.inserts.get(graph, ()), *changes.appends.get(graph, ())],
        )


@dataclass(frozen=True)
class Loaded:
    """A map loaded into its mirror: how its inferred graph differs from the one stored, and the graph's sizes."""

    added: set[Triple3]
    removed: set[Triple3]
    asserted: int
    """Statements of the map graph."""
    inferred: int
    """Statements of the inferred graph, as it should be."""
    report: ConsistencyReport
    whole: bool = False
    """The stored graph holds blank nodes (a client wrote them), which SPARQL cannot delete by name: replace the
    graph with `added`, which is then all of it."""


@dataclass(frozen=True)
class Updated:
    """The inferred graph's difference after an update, and the closure's consistency."""

    added: set[Triple3]
    removed: set[Triple3]
    report: ConsistencyReport


@dataclass
class _Mirror:
    engine: Materialization
    by_subject: dict[str, set[Triple3]]
    """The map graph's statements by subject as loaded, and replaced subjects' since."""
    replaced_lines: dict[str, dict[str, Triple3]] = field(default_factory=dict)
    """Each replaced subject's lines as last replaced, with their triples: a replacement changes a few of an
    object's lines (its count, its last-seen time), and only the new ones are parsed."""


class Mirrors:
    """The mirrors of a store's maps, all under one T-box (its compiled rules and closed background).

    >>> from reasoning.schema import compile_schema
    >>> sub = "<http://www.w3.org/2000/01/rdf-schema#subClassOf>"
    >>> mirrors = Mirrors(compile_schema([("<urn:Cup>", sub, "<urn:Thing>")]), ())
    >>> mirrors.load("m", b"", [], b"").inferred
    0
    >>> cup = GraphChanges([], {}, ["<urn:c1> <http://www.w3.org/1999/02/22-rdf-syntax-ns#type> <urn:Cup> ."])
    >>> sorted(mirrors.update("m", [cup], set(), set()).added)
    [('<urn:c1>', '<http://www.w3.org/1999/02/22-rdf-syntax-ns#type>', '<urn:Thing>')]
    """

    def __init__(self, schema: Schema, background: Iterable[Triple3]) -> None:
        self.schema = schema
        self.background = frozenset(background)
        self._maps: dict[str, _Mirror] = {}

    def load(self, map_id: str, dump: bytes, materialised: Iterable[Triple3], stored: bytes) -> Loaded:
        """(Re)load a map from its graph's N-Triples dump (as Oxigraph writes it) and its materialised statements;
        `stored` is its inferred graph's dump, to which the difference is computed (after a restart, usually none:
        a large map's inferred graph is hundreds of thousands of statements, a minute to write again)."""
        self._maps.pop(map_id, None)
        asserted = parse_dump(dump)
        engine = Materialization(self.schema, self.background)
        by_subject: dict[str, set[Triple3]] = {}
        for t in asserted:
            by_subject.setdefault(t[0], set()).add(t)
        engine.load(asserted, materialised)
        output = engine.track()
        before = set(parse_dump(stored))
        self._maps[map_id] = _Mirror(engine, by_subject)
        report = check(engine)
        if any(s[0] == "_" or o[0] == "_" for s, _, o in before - output):
            return Loaded(output, set(), len(asserted), len(output), report, whole=True)
        return Loaded(output - before, before - output, len(asserted), len(output), report)

    def update(
        self, map_id: str, changes: list[GraphChanges], materialised_out: set[Triple3], materialised_in: set[Triple3]
    ) -> Updated:
        """Apply committed change sets (in order) and a change of the materialised statements.

        Raises:
            KeyError: the map is not loaded.
        """
        mirror = self._maps[map_id]
        try:
            removed, added = _apply(mirror, changes)
            out_added, out_removed = mirror.engine.update(
                asserted_out=removed, asserted_in=added, materialised_out=materialised_out, materialised_in=materialised_in
            )
        except BaseException:
            del self._maps[map_id]  # half applied is worse than none: the caller loads the map again
            raise
        return Updated(out_added, out_removed, check(mirror.engine))

    def forget(self, map_id: str) -> None:
        self._maps.pop(map_id, None)

    def close(self) -> None:
        self._maps.clear()


def _apply(mirror: _Mirror, pending: list[GraphChanges]) -> tuple[set[Triple3], set[Triple3]]:
    """Apply committed change sets, in order, to the mirror; returns the net (removed, added) statements.

    Only replaced subjects (objects, robots, settings) need their statements by subject, to retract the old ones;
    the others (frames, detections, the layout) are looked up in the engine's asserted statements. A replaced
    subject's statements that the new ones repeat are left alone (retracting and adding one again nets nothing).
    """
    by_subject = mirror.by_subject
    is_asserted = mirror.engine.is_asserted
    removed: set[Triple3] = set()
    added: set[Triple3] = set()

    def take(t: Triple3) -> None:
        if t in added:
            added.discard(t)
        elif t not in removed and is_asserted(t):
            removed.add(t)
        else:
            return
        held = by_subject.get(t[0])
        if held is not None:
            held.discard(t)

    for changes in pending:
        for t in canonical(changes.deletes):
            take(t)
        now: dict[str, set[Triple3]] = {}
        for subject, block in changes.replaced.items():
            now[subject] = triples = _replaced(mirror, subject, block)
            for t in [t for t in by_subject.get(f"<{subject}>", ()) if t not in triples]:
                take(t)
        fresh = [t for subject, triples in now.items() for t in triples - by_subject.get(f"<{subject}>", set())]
        for t in (*canonical(changes.added), *fresh):
            if t in removed:
                removed.discard(t)
            elif t not in added and not is_asserted(t):
                added.add(t)
        for triples in now.values():
            for t in triples:
                by_subject.setdefault(t[0], set()).add(t)
    return removed, added


def _replaced(mirror: _Mirror, subject: str, block: list[str]) -> set[Triple3]:
    """The triples of a replaced subject's new lines, parsing only the lines it was not last replaced with."""
    known = mirror.replaced_lines.get(subject, {})
    parsed = canonical_each([line for line in block if line not in known])
    lines = {line: known.get(line) or parsed[line] for line in block}
    if lines:
        mirror.replaced_lines[subject] = lines
    else:
        mirror.replaced_lines.pop(subject, None)  # removed (an object deleted from the map)
    return set(lines.values())
