"""A replaced subject in a mirror: only the lines that changed are parsed and retracted or added, and the closure's
difference is exactly what retracting all of the subject's statements and adding the new ones gave.

The reference below is that simpler way (how `reasoning.mirrors._apply` worked before it kept the lines). Random
sequences of deletes, replacements and additions go through both, over objects in every form: IRIs, doubles with
and without a known canonical form (which go through a scratch store), two lines for one triple, and strings."""

from __future__ import annotations

from unittest import mock

from hypothesis import given, settings
from hypothesis import strategies as st

import reasoning.mirrors as mirrors_module
from reasoning.mirrors import GraphChanges, Mirrors, _Mirror
from reasoning.schema import compile_schema
from reasoning.terms import Triple3, canonical

SUB = "<http://www.w3.org/2000/01/rdf-schema#subClassOf>"
TYPE = "<http://www.w3.org/1999/02/22-rdf-syntax-ns#type>"
DOUBLE = "<http://www.w3.org/2001/XMLSchema#double>"
SCHEMA = [("<urn:Cup>", SUB, "<urn:Tableware>"), ("<urn:Tableware>", SUB, "<urn:Thing>")]
SUBJECTS = ["urn:o1", "urn:o2", "urn:o3"]
OBJECTS = [
    "<urn:Cup>",
    "<urn:Tableware>",
    f'"1.0"^^{DOUBLE}',
    f'"1"^^{DOUBLE}',  # the same value as "1.0": two lines, one triple
    f'"1.0e0"^^{DOUBLE}',  # no known canonical form: through the scratch store
    f'"0.25"^^{DOUBLE}',
    '"a label"',
    '"tab\\there"',
]
PREDICATES = [TYPE, "<urn:p>", "<urn:q>"]


def _line(subject: str, predicate: str, obj: str) -> str:
    return f"<{subject}> {predicate} {obj} ."


LINES = st.builds(_line, st.sampled_from(SUBJECTS), st.sampled_from(PREDICATES), st.sampled_from(OBJECTS))
BLOCK = st.lists(st.tuples(st.sampled_from(PREDICATES), st.sampled_from(OBJECTS)), max_size=5)
CHANGES = st.builds(
    lambda deletes, replaced, added: GraphChanges(deletes, {s: [_line(s, p, o) for p, o in b] for s, b in replaced.items()}, added),
    st.lists(LINES, max_size=3),
    st.dictionaries(st.sampled_from(SUBJECTS), BLOCK, max_size=2),
    st.lists(LINES, max_size=3),
)


def _reference(mirror: _Mirror, pending: list[GraphChanges]) -> tuple[set[Triple3], set[Triple3]]:
    """Every replaced subject's held statements retracted, every new one parsed and added."""
    by_subject, is_asserted = mirror.by_subject, mirror.engine.is_asserted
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
        for subject in changes.replaced:
            for t in list(by_subject.get(f"<{subject}>", ())):
                take(t)
        mirrored = canonical([x for block in changes.replaced.values() for x in block])
        for t in (*canonical(changes.added), *mirrored):
            if t in removed:
                removed.discard(t)
            elif t not in added and not is_asserted(t):
                added.add(t)
        for t in mirrored:
            by_subject.setdefault(t[0], set()).add(t)
    return removed, added


@settings(max_examples=150, deadline=None)
@given(st.lists(st.lists(CHANGES, min_size=1, max_size=3), min_size=1, max_size=6))
def test_replacing_only_what_changed_gives_what_replacing_everything_gave(steps: list[list[GraphChanges]]) -> None:
    schema = compile_schema(SCHEMA)
    dump = (_line("urn:o1", TYPE, "<urn:Cup>") + "\n").encode()
    kept, reference = Mirrors(schema, ()), Mirrors(schema, ())
    kept.load("m", dump, [], b"")
    reference.load("m", dump, [], b"")
    for changes in steps:
        here = kept.update("m", changes, set(), set())
        with mock.patch.object(mirrors_module, "_apply", _reference):
            there = reference.update("m", changes, set(), set())
        assert (here.added, here.removed) == (there.added, there.removed)
    assert kept._maps["m"].by_subject == reference._maps["m"].by_subject


def test_an_objects_new_count_is_the_only_line_parsed_again() -> None:
    mirrors = Mirrors(compile_schema(SCHEMA), ())
    mirrors.load("m", b"", [], b"")
    block = [_line("urn:o1", TYPE, "<urn:Cup>"), _line("urn:o1", "<urn:count>", '"1"^^<http://www.w3.org/2001/XMLSchema#integer>')]
    first = mirrors.update("m", [GraphChanges([], {"urn:o1": block}, [])], set(), set())
    assert ("<urn:o1>", TYPE, "<urn:Thing>") in first.added
    block[1] = _line("urn:o1", "<urn:count>", '"2"^^<http://www.w3.org/2001/XMLSchema#integer>')
    parsed: list[list[str]] = []
    real = mirrors_module.canonical_each
    with mock.patch.object(mirrors_module, "canonical_each", lambda lines: parsed.append(list(lines)) or real(lines)):
        second = mirrors.update("m", [GraphChanges([], {"urn:o1": block}, [])], set(), set())
    assert parsed == [[block[1]]]
    assert second.added == set() and second.removed == set()  # its type's entailments stay as they were
