"""The fast path: OWL 2 RL rules over an A-box, compiled from a closed T-box and evaluated a set at a time.

`Materialization` holds one map's closure in memory: class members by class, property statements indexed by
subject and by object. New statements are added semi-naively (each round joins only the statements new in the
previous round with everything known), whole sets at a time, so most of the work is Python set algebra. Removed
statements are retracted with DRed (delete and re-derive: over-delete everything derivable from them, then put
back what still has a derivation), so a map's closure follows ingest and object removal without being rebuilt.

What it derives is exactly what owlrl derives for the rule families of `reasoning.schema`, minus the statements
owlrl emits that vimantic drops (`x owl:sameAs x`, literal subjects, blank-node predicates); the tests in
`tests/reasoning/test_owlrl_equivalence.py` check that on generated maps.
"""

from __future__ import annotations

import gc
from collections import defaultdict
from collections.abc import Iterable, Iterator
from itertools import product
from typing import Any

from reasoning.schema import THING, Schema
from reasoning.terms import TYPE, Triple3

Pairs = dict[str, set[tuple[str, str]]]
"""Property statements grouped by property: {p: {(s, o)}}."""
Types = dict[str, set[str]]
"""Type statements grouped by class: {c: {s}}."""

_EMPTY: frozenset[str] = frozenset()
_NO_PAIRS: tuple[tuple[str, str], ...] = ()
_NO_STEPS: tuple[tuple[int, int], ...] = ()


def _literal(term: str) -> bool:
    return term[0] == '"'


class Materialization:
    """The OWL 2 RL closure of background facts (the T-box closure) plus asserted and materialised statements.

    Asserted statements are a map's A-box; materialised ones are the room model's results and the confirmed
    objects, recomputed from the A-box. Both are inputs to the rules; only derived and materialised statements
    are output (`output`), asserted and background ones are already in their own graphs.

    >>> from reasoning.schema import compile_schema
    >>> sub = "<http://www.w3.org/2000/01/rdf-schema#subClassOf>"
    >>> m = Materialization(compile_schema([("<urn:Cup>", sub, "<urn:Thing>")]))
    >>> added, removed = m.update(asserted_in=[("<urn:c1>", TYPE, "<urn:Cup>")])
    >>> sorted(added)
    [('<urn:c1>', '<http://www.w3.org/1999/02/22-rdf-syntax-ns#type>', '<urn:Thing>')]
    """

    def __init__(self, schema: Schema, background: Iterable[Triple3] = ()) -> None:
        self.schema = schema
        self.members: dict[str, set[str]] = defaultdict(set)
        self.pairs: dict[str, set[tuple[str, str]]] = defaultdict(set)
        # Subject and object indexes, built for a property the first time a rule needs one, then kept up to date.
        self._out: dict[str, dict[str, set[str]]] = {}
        self._inn: dict[str, dict[str, set[str]]] = {}
        self.asserted_pairs: Pairs = defaultdict(set)
        self.asserted_types: Types = defaultdict(set)
        self.materialised: set[Triple3] = set()
        self._literal_predicates = schema.literal_subject_predicates
        self._literal_classes = schema.literal_subject_classes
        self._type_rules = schema.property_rules_on_type
        self._journal: tuple[Pairs, Types] | None = None
        self._current_pairs: Pairs | None = None
        self._current_types: Types | None = None
        # The background is closed already (owlrl's closure of the T-box): it enters the state without rules.
        self.background = set(background)
        self.background_pairs, self.background_types = _group(self.background)
        self.background_subjects = frozenset(s for s, _, _ in self.background)
        self._admit(self.background_pairs, self.background_types)

    # ------------------------------------------------------------------------------------------- queries
    def __contains__(self, t: Triple3) -> bool:
        s, p, o = t
        if p == TYPE:
            return s in self.members.get(o, _EMPTY)
        return (s, o) in self.pairs.get(p, _EMPTY)

    def is_asserted(self, t: Triple3) -> bool:
        s, p, o = t
        if p == TYPE:
            return s in self.asserted_types.get(o, _EMPTY)
        return (s, o) in self.asserted_pairs.get(p, _EMPTY)

    def is_base(self, t: Triple3) -> bool:
        return t in self.background or self.is_asserted(t) or t in self.materialised

    def statements(self) -> Iterator[Triple3]:
        """Every statement of the closure (background included)."""
        for c, subjects in self.members.items():
            for s in subjects:
                yield s, TYPE, c
        for p, ps in self.pairs.items():
            for s, o in ps:
                yield s, p, o

    def output(self) -> set[Triple3]:
        """What goes into the inferred graph: derived and materialised statements about named resources.

        Left out: statements with a literal subject, and statements with a blank node anywhere (membership of an
        anonymous class expression, say). SPARQL Update cannot name an existing blank node — `INSERT DATA`
        would mint new ones — so such a statement could not be written faithfully, nor ever deleted; every
        class that matters (`vm:ContainsConfirmedToilet`, the room categories) is named.
        """
        found: set[Triple3] = set()
        for c, subjects in self.members.items():
            rest = subjects - self.asserted_types.get(c, _EMPTY) - self.background_types.get(c, _EMPTY)
            if c[0] == "_":
                continue
            if c in self._literal_classes:
                found.update((s, TYPE, c) for s in rest if not _literal(s))
            else:
                found.update((s, TYPE, c) for s in rest if s[0] != "_")
        for p, ps in self.pairs.items():
            if p.startswith("_:"):
                continue
            rest = ps - self.asserted_pairs.get(p, _EMPTY) - self.background_pairs.get(p, _EMPTY)
            found.update((s, p, o) for s, o in rest if s[0] == "<" and o[0] != "_")
        return found

    def out(self, p: str) -> dict[str, set[str]]:
        """{subject: objects} of a property (built on first use)."""
        index = self._out.get(p)
        if index is None:
            index = self._out[p] = defaultdict(set)
            for s, o in self.pairs.get(p, _EMPTY):
                index[s].add(o)
        return index

    def inn(self, p: str) -> dict[str, set[str]]:
        """{object: subjects} of a property (built on first use)."""
        index = self._inn.get(p)
        if index is None:
            index = self._inn[p] = defaultdict(set)
            for s, o in self.pairs.get(p, _EMPTY):
                index[o].add(s)
        return index

    # ------------------------------------------------------------------------------------------- updates
    def update(
        self,
        *,
        asserted_out: Iterable[Triple3] = (),
        asserted_in: Iterable[Triple3] = (),
        materialised_out: Iterable[Triple3] = (),
        materialised_in: Iterable[Triple3] = (),
    ) -> tuple[set[Triple3], set[Triple3]]:
        """Retract, then add, base statements; returns the output statements added and removed.

        Without `track`, "removed" holds every touched statement that is not output (a superset of what left it).
        """
        # The journal: every statement whose presence changed, grouped like the state so that the output delta is
        # set algebra per property and class rather than a test per statement.
        journal_pairs: Pairs = defaultdict(set)
        journal_types: Types = defaultdict(set)
        self._journal = (journal_pairs, journal_types)
        try:
            gone: list[Triple3] = []
            for t in asserted_out:
                if self.is_asserted(t):
                    self._unassert(t)
                    _note(journal_pairs, journal_types, t)
                    if not self.is_base(t):
                        gone.append(t)
            for t in materialised_out:
                if t in self.materialised:
                    self.materialised.discard(t)
                    _note(journal_pairs, journal_types, t)
                    if not self.is_base(t):
                        gone.append(t)
            if gone:
                self._retract(gone)
            fresh_pairs, fresh_types = _group(asserted_in)
            _keep_new(fresh_pairs, self.asserted_pairs, journal_pairs)
            _keep_new(fresh_types, self.asserted_types, journal_types)
            for t in materialised_in:
                if t not in self.materialised:
                    self.materialised.add(t)
                    _note(journal_pairs, journal_types, t)
                    _note(fresh_pairs, fresh_types, t)
            if fresh_pairs or fresh_types:
                self._saturate(fresh_pairs, fresh_types)
        finally:
            self._journal = None
        return self._delta(journal_pairs, journal_types)

    def _delta(self, journal_pairs: Pairs, journal_types: Types) -> tuple[set[Triple3], set[Triple3]]:
        """The output statements that entered and left among the journalled ones: a statement is output when it
        holds, is neither asserted nor background, has an IRI subject and no blank node."""
        added: set[Triple3] = set()
        removed: set[Triple3] = set()
        tracking = self._current_pairs is not None and self._current_types is not None
        for p, touched in journal_pairs.items():
            now = touched & self.pairs.get(p, _EMPTY)
            now -= self.asserted_pairs.get(p, _EMPTY)
            now -= self.background_pairs.get(p, _EMPTY)
            now = {x for x in now if x[0][0] == "<" and x[1][0] != "_"} if p[0] != "_" else set()
            if tracking:
                current = self._current_pairs.setdefault(p, set())  # type: ignore[union-attr]
                plus, minus = now - current, (touched - now) & current
                current |= plus
                current -= minus
            else:
                plus, minus = now, touched - now
            added.update((s, p, o) for s, o in plus)
            removed.update((s, p, o) for s, o in minus)
        for c, touched in journal_types.items():
            now = touched & self.members.get(c, _EMPTY)
            now -= self.asserted_types.get(c, _EMPTY)
            now -= self.background_types.get(c, _EMPTY)
            now = {x for x in now if x[0] == "<"} if c[0] != "_" else set()
            if tracking:
                current = self._current_types.setdefault(c, set())  # type: ignore[union-attr]
                plus, minus = now - current, (touched - now) & current
                current |= plus
                current -= minus
            else:
                plus, minus = now, touched - now
            added.update((s, TYPE, c) for s in plus)
            removed.update((s, TYPE, c) for s in minus)
        return added, removed

    @property
    def output_count(self) -> int:
        """How many statements the tracked output holds (0 before `track`)."""
        return sum(map(len, (self._current_pairs or {}).values())) + sum(map(len, (self._current_types or {}).values()))

    def track(self) -> set[Triple3]:
        """Start keeping the output set, so that `update` returns exact differences; returns the output."""
        output = self.output()
        self._current_pairs, self._current_types = _group(output)
        return output

    def _assert(self, t: Triple3) -> None:
        if t[1] == TYPE:
            self.asserted_types[t[2]].add(t[0])
        else:
            self.asserted_pairs[t[1]].add((t[0], t[2]))

    def _unassert(self, t: Triple3) -> None:
        if t[1] == TYPE:
            self.asserted_types[t[2]].discard(t[0])
        else:
            self.asserted_pairs[t[1]].discard((t[0], t[2]))

    def load(self, asserted: Iterable[Triple3], materialised: Iterable[Triple3] = ()) -> None:
        """Add a whole A-box at once (no output delta is tracked)."""
        pairs, types = _group(asserted)
        for p, ps in pairs.items():
            self.asserted_pairs[p] |= ps
        for c, ss in types.items():
            self.asserted_types[c] |= ss
        materialised = list(materialised)
        self.materialised.update(materialised)
        extra_pairs, extra_types = _group(materialised)
        for p, ps in extra_pairs.items():
            pairs.setdefault(p, set()).update(ps)
        for c, ss in extra_types.items():
            types.setdefault(c, set()).update(ss)
        # Millions of new tuples and no cycles among them: the cyclic collector would only rescan them, over and
        # over (half the time of a large load), so it pauses while they are built.
        collecting = gc.isenabled()
        gc.disable()
        try:
            self._saturate(pairs, types)
        finally:
            if collecting:
                gc.enable()

    def add(self, triples: Iterable[Triple3]) -> None:
        """Add statements to the state and everything they entail (semi-naive, a set at a time)."""
        self._saturate(*_group(triples))

    def _saturate(self, pairs: Pairs, types: Types) -> None:
        pairs, types = self._admit(pairs, types)
        while pairs or types:
            pairs, types = self._admit(*self._consequences(pairs, types))

    def _retract(self, gone: list[Triple3]) -> None:
        """DRed: over-delete what `gone` supports, then re-derive what still has a derivation."""
        pairs, types = _group(t for t in gone if t in self)
        over_pairs: Pairs = {p: set(ps) for p, ps in pairs.items()}
        over_types: Types = {c: set(ss) for c, ss in types.items()}
        while pairs or types:
            cand_pairs, cand_types = self._consequences(pairs, types)
            pairs, types = {}, {}
            for p, ps in cand_pairs.items():
                done = over_pairs.setdefault(p, set())
                fresh = (ps & self.pairs.get(p, _EMPTY)) - done
                fresh -= self.asserted_pairs.get(p, _EMPTY)
                fresh -= self.background_pairs.get(p, _EMPTY)
                fresh = {(s, o) for s, o in fresh if (s, p, o) not in self.materialised}
                if fresh:
                    done |= fresh
                    pairs[p] = fresh
            for c, ss in cand_types.items():
                done = over_types.setdefault(c, set())
                fresh = (ss & self.members.get(c, _EMPTY)) - done
                fresh -= self.asserted_types.get(c, _EMPTY)
                fresh -= self.background_types.get(c, _EMPTY)
                fresh = {s for s in fresh if (s, TYPE, c) not in self.materialised}
                if fresh:
                    done |= fresh
                    types[c] = fresh
        self._remove(over_pairs, over_types)
        self._saturate(*self._rederivable(over_pairs, over_types))

    # ------------------------------------------------------------------------------------------- state
    def _admit(self, pairs: Pairs, types: Types) -> tuple[Pairs, Types]:
        """Add the candidates not yet known to the state; returns those (the next round's delta)."""
        new_pairs: Pairs = {}
        new_types: Types = {}
        journal = self._journal
        if TYPE in pairs:
            for s, c in pairs.pop(TYPE):
                types.setdefault(c, set()).add(s)
        for c, subjects in types.items():
            known = self.members[c]
            fresh = subjects - known
            if fresh:
                known |= fresh
                new_types[c] = fresh
                if journal is not None:
                    journal[1][c] |= fresh
        for p, ps in pairs.items():
            known = self.pairs[p]
            fresh = ps - known
            if not fresh:
                continue
            known |= fresh
            new_pairs[p] = fresh
            out, inn = self._out.get(p), self._inn.get(p)
            if out is not None:
                for s, o in fresh:
                    out[s].add(o)
            if inn is not None:
                for s, o in fresh:
                    inn[o].add(s)
            if journal is not None:
                journal[0][p] |= fresh
        return new_pairs, new_types

    def _remove(self, pairs: Pairs, types: Types) -> None:
        journal = self._journal
        for c, subjects in types.items():
            if subjects:
                self.members[c] -= subjects
                if journal is not None:
                    journal[1][c] |= subjects
        for p, ps in pairs.items():
            if not ps:
                continue
            self.pairs[p] -= ps
            out, inn = self._out.get(p), self._inn.get(p)
            for s, o in ps:
                if out is not None:
                    out[s].discard(o)
                    if not out[s]:
                        del out[s]
                if inn is not None:
                    inn[o].discard(s)
                    if not inn[o]:
                        del inn[o]
            if journal is not None:
                journal[0][p] |= ps

    # ------------------------------------------------------------------------------------------- rules
    def _consequences(self, pairs: Pairs, types: Types) -> tuple[Pairs, Types]:
        """Everything one rule application derives from `pairs`/`types` joined with the whole state."""
        schema = self.schema
        members = self.members
        literal_predicates = self._literal_predicates
        new_pairs: Pairs = defaultdict(set)
        new_types: Types = defaultdict(set)
        if self._type_rules and types:
            pairs = dict(pairs)
            pairs[TYPE] = {(s, c) for c, subjects in types.items() for s in subjects}
        for p, ps in pairs.items():
            # prp-dom, prp-rng
            domain = schema.domain.get(p)
            if domain:
                subjects = {s for s, _ in ps}
                for c in domain:
                    new_types[c] |= subjects
            range_ = schema.range.get(p)
            if range_:
                objects = {o for _, o in ps}
                resources = {o for o in objects if o[0] != '"'} if any(o[0] == '"' for o in objects) else objects
                for c in range_:
                    new_types[c] |= objects if c in self._literal_classes else resources
            # prp-spo1, prp-eqp1/2
            for q in schema.sup_property.get(p, _EMPTY):
                new_pairs[q] |= ps
            # prp-inv1/2 (a literal object becomes a subject: kept only where it can matter)
            for q in schema.inverse.get(p, _EMPTY):
                if q in literal_predicates:
                    new_pairs[q].update((o, s) for s, o in ps)
                else:
                    new_pairs[q].update((o, s) for s, o in ps if o[0] != '"')
            # prp-symp
            if p in schema.symmetric:
                new_pairs[p].update((o, s) for s, o in ps)
            # prp-trp
            if p in schema.transitive:
                out, inn = self.out(p), self.inn(p)
                target = new_pairs[p]
                for s, o in ps:
                    for z in out.get(o, _EMPTY):
                        target.add((s, z))
                    for w in inn.get(s, _EMPTY):
                        target.add((w, o))
            # prp-spo2
            for index, position in schema.chain_steps.get(p, _NO_STEPS):
                q, steps = schema.chains[index]
                before, after = steps[:position][::-1], steps[position + 1 :]
                target = new_pairs[q]
                lefts: dict[str, set[str]] = {}
                rights: dict[str, set[str]] = {}
                for s, o in ps:
                    left = lefts.get(s)
                    if left is None:
                        left = lefts[s] = self._walk({s}, before, backward=True) if before else {s}
                    if not left:
                        continue
                    right = rights.get(o)
                    if right is None:
                        right = rights[o] = self._walk({o}, after, backward=False) if after else {o}
                    target.update(product(left, right))
            # cls-svf1/2
            for filler, restriction in schema.svf_by_property.get(p, _NO_PAIRS):
                if filler == THING:
                    new_types[restriction].update(s for s, _ in ps)
                else:
                    typed = members.get(filler, _EMPTY)
                    if typed:
                        new_types[restriction].update(s for s, o in ps if o in typed)
            # cls-avf
            for restriction, filler in schema.avf_by_property.get(p, _NO_PAIRS):
                typed = members.get(restriction, _EMPTY)
                if typed:
                    new_types[filler].update(o for s, o in ps if s in typed)
            # cls-hv2
            for value, restriction in schema.hv_by_property.get(p, _NO_PAIRS):
                new_types[restriction].update(s for s, o in ps if o == value)
        for c, subjects in types.items():
            # cax-sco, cax-eqc1/2
            for d in schema.sup.get(c, _EMPTY):
                new_types[d] |= subjects
            # cls-int1
            for intersection in schema.intersections_with.get(c, ()):
                candidates = subjects
                for part in schema.intersections[intersection]:
                    if part != c:
                        candidates = candidates & members.get(part, _EMPTY)
                        if not candidates:
                            break
                if candidates:
                    new_types[intersection] |= candidates
            # cls-svf1 (the filler's new members)
            for p, restriction in schema.svf_by_filler.get(c, _NO_PAIRS):
                if self.pairs.get(p):
                    inn = self.inn(p)
                    target = new_types[restriction]
                    for o in subjects:
                        target.update(inn.get(o, _EMPTY))
            # cls-avf (the restriction's new members)
            for p, filler in schema.avf_by_restriction.get(c, _NO_PAIRS):
                if self.pairs.get(p):
                    out = self.out(p)
                    target = new_types[filler]
                    for s in subjects:
                        target.update(out.get(s, _EMPTY))
            # cls-hv1
            for p, value in schema.hv_by_restriction.get(c, _NO_PAIRS):
                new_pairs[p].update((s, value) for s in subjects)
        return new_pairs, new_types

    def _walk(self, start: set[str], steps: tuple[str, ...], *, backward: bool) -> set[str]:
        frontier = start
        for p in steps:
            if not self.pairs.get(p):
                return set()
            index = self.inn(p) if backward else self.out(p)
            frontier = {n for node in frontier for n in index.get(node, _EMPTY)}
            if not frontier:
                return frontier
        return frontier

    def _objects(self, p: str, s: str) -> set[str] | frozenset[str]:
        return self.out(p).get(s, _EMPTY) if self.pairs.get(p) else _EMPTY

    def _subjects(self, p: str, o: str) -> set[str] | frozenset[str]:
        return self.inn(p).get(o, _EMPTY) if self.pairs.get(p) else _EMPTY

    def _rederivable(self, pairs: Pairs, types: Types) -> tuple[Pairs, Types]:
        """The over-deleted statements that one rule still derives from the state (DRed's re-derivation step)."""
        schema = self.schema
        members = self.members
        objects, subjects_of = self._objects, self._subjects
        back_pairs: Pairs = defaultdict(set)
        back_types: Types = defaultdict(set)
        for c, candidates in types.items():
            for s in candidates:
                if (
                    any(s in members.get(b, _EMPTY) for b in schema.sub.get(c, _EMPTY))
                    or any(objects(p, s) for p in schema.domain_of.get(c, _EMPTY))
                    or any(subjects_of(p, s) for p in schema.range_of.get(c, _EMPTY))
                    or any(
                        (filler == THING and objects(p, s)) or any(o in members.get(filler, _EMPTY) for o in objects(p, s))
                        for p, filler in schema.svf_by_restriction.get(c, _NO_PAIRS)
                    )
                    or (c in schema.intersections and all(s in members.get(part, _EMPTY) for part in schema.intersections[c]))
                    or any(
                        any(x in members.get(restriction, _EMPTY) for x in subjects_of(p, s))
                        for restriction, p in schema.avf_by_filler.get(c, _NO_PAIRS)
                    )
                    or any(value in objects(p, s) for p, value in schema.hv_by_restriction.get(c, _NO_PAIRS))
                    or (self._type_rules and self._pair_derivable(s, TYPE, c))
                ):
                    back_types[c].add(s)
        for p, candidates in pairs.items():
            for s, o in candidates:
                if self._pair_derivable(s, p, o):
                    back_pairs[p].add((s, o))
        return back_pairs, back_types

    def _pair_derivable(self, s: str, p: str, o: str) -> bool:
        schema = self.schema
        if any((s, q, o) in self for q in schema.sub_property.get(p, _EMPTY)):
            return True
        if any((o, q, s) in self for q in schema.inverse.get(p, _EMPTY)):
            return True
        if p in schema.symmetric and (o, p, s) in self:
            return True
        if p in schema.transitive and any((z, p, o) in self for z in self._objects(p, s)):
            return True
        for index in schema.chains_into.get(p, ()):
            if o in self._walk({s}, schema.chains[index][1], backward=False):
                return True
        for value, restriction in schema.hv_by_property.get(p, _NO_PAIRS):
            if value == o and s in self.members.get(restriction, _EMPTY):
                return True
        return False


def _keep_new(candidates: dict[str, set[Any]], known: dict[str, set[Any]], journal: dict[str, set[Any]]) -> None:
    """Reduce `candidates` (grouped by property or class) to what `known` lacks, and add that to `known` and `journal`."""
    for key, items in list(candidates.items()):
        new = items - known[key]
        if new:
            known[key] |= new
            journal[key] |= new
            candidates[key] = new
        else:
            del candidates[key]


def _note(pairs: Pairs, types: Types, t: Triple3) -> None:
    if t[1] == TYPE:
        types[t[2]].add(t[0])
    else:
        pairs[t[1]].add((t[0], t[2]))


def _group(triples: Iterable[Triple3]) -> tuple[Pairs, Types]:
    pairs: Pairs = defaultdict(set)
    types: Types = defaultdict(set)
    for s, p, o in triples:
        if p == TYPE:
            types[o].add(s)
        else:
            pairs[p].add((s, o))
    return pairs, types
