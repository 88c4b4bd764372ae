"""`canonical` splits the statements it can and sends the rest through a scratch store: both give Oxigraph's form."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pyoxigraph import RdfFormat, Store

from kb import ntriples as nt
from reasoning.terms import canonical

SUBJECT = "<https://w3id.org/vimantic/map/m/detection/1>"
PREDICATE = "<https://w3id.org/vimantic/ontology#value>"

objects = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False).map(nt.double),
    st.integers(min_value=-(2**62), max_value=2**62).map(nt.integer),
    st.integers(min_value=-(10**12), max_value=10**12).map(float).map(nt.double),  # "5.0": Oxigraph writes "5"
    st.text(max_size=20).map(nt.string),
    st.dictionaries(st.text(max_size=5), st.floats(allow_nan=False, allow_infinity=False), max_size=3).map(json.dumps).map(nt.string),
    st.booleans().map(nt.boolean),
    st.floats(min_value=0, max_value=4e9).map(nt.datetime_from_stamp),
    st.sampled_from(['"1.0"^^<http://www.w3.org/2001/XMLSchema#double>', '"007"^^<http://www.w3.org/2001/XMLSchema#integer>',
                     '"-0"^^<http://www.w3.org/2001/XMLSchema#integer>', '"0.10000000000000001"^^<http://www.w3.org/2001/XMLSchema#double>',
                     '"x"^^<http://www.w3.org/2001/XMLSchema#string>', '"chair"@en', "<https://w3id.org/vimantic/ontology#Chair>",
                     # a tie between two shortest forms (2**49 + 0.25): Python writes "….2", Oxigraph "….3"
                     '"562949953421312.2"^^<http://www.w3.org/2001/XMLSchema#double>']),
)


def through_store(lines: list[str]) -> set[tuple[str, str, str]]:
    scratch = Store()
    scratch.load("\n".join(lines), format=RdfFormat.N_TRIPLES)
    return {(str(q.subject), str(q.predicate), str(q.object)) for q in scratch}


@settings(max_examples=500, deadline=None)
@given(st.lists(objects, min_size=1, max_size=8))
def test_canonical_is_what_oxigraph_stores(values: list[str]) -> None:
    lines = [nt.triple(SUBJECT, PREDICATE, o) for o in values]
    found = canonical(lines)
    assert set(found) == through_store(lines)
    assert len(found) == len(set(found))


def test_non_canonical_forms_are_rewritten() -> None:
    lines = [nt.triple(SUBJECT, PREDICATE, '"1.0"^^<http://www.w3.org/2001/XMLSchema#double>'),
             nt.triple(SUBJECT, PREDICATE, '"007"^^<http://www.w3.org/2001/XMLSchema#integer>')]
    assert {o for _, _, o in canonical(lines)} == {'"1"^^<http://www.w3.org/2001/XMLSchema#double>', '"7"^^<http://www.w3.org/2001/XMLSchema#integer>'}


def test_what_ingest_writes_needs_no_scratch_store() -> None:
    # The fast path is what keeps live reasoning cheap: objects' doubles, flags, times and JSON values all take it.
    from reasoning.terms import _canonical_form

    written = [nt.double(1.0), nt.double(0.25), nt.integer(7), nt.boolean(True), nt.datetime_from_stamp(1_700_000_000.5),
               nt.string(json.dumps({"https://w3id.org/vimantic/ontology#Chair": 1.0})), nt.string("potted plant"), nt.iri("https://example.org/x")]
    assert all(_canonical_form(o) is not None for o in written)


@pytest.mark.parametrize("value", [562949953421312.25, -562949953421312.25, 2.0**50 + 0.75, 0.5, 2.0**52 + 0.5])
def test_a_double_halfway_between_two_shortest_forms_is_written_as_oxigraph_writes_it(value: float) -> None:
    line = f'<https://w3id.org/vimantic/map/m/detection/1> <https://w3id.org/vimantic/ontology#value> {nt.double(value)} .'
    assert set(canonical([line])) == through_store([line])
