"""Query answers in every format, read back by pyoxigraph's and Python's parsers; row limits and deadlines."""

from __future__ import annotations

import csv
import io
import json
import time

import pytest
from pyoxigraph import QueryResultsFormat, QuerySolutions, RdfFormat, Store, parse, parse_query_results

from kb.errors import InvalidInput, QueryTimeout
from kb.results import boolean_bytes, graph_bytes, solutions_bytes

DATA = """
PREFIX ex: <http://example.org/>
INSERT DATA {
  ex:a ex:p "plain", "tab\\there, \\"quoted\\"\\nnewline"@en, 42, ex:b .
  ex:b ex:p _:blank .
}
"""


@pytest.fixture
def store() -> Store:
    s = Store()
    s.update(DATA)
    return s


def _solutions(store: Store) -> QuerySolutions:
    return store.query("SELECT ?s ?o ?missing WHERE { ?s ?p ?o } ORDER BY ?s ?o")


def _rows(store: Store) -> list[tuple[object, object]]:
    return [(r["s"], r["o"]) for r in _solutions(store)]


FOREVER = time.monotonic() + 3600


@pytest.mark.parametrize("fmt", ["json", "xml", "tsv"])
def test_solutions_read_back_with_pyoxigraph_in_json_xml_and_tsv(store: Store, fmt: str) -> None:
    body = solutions_bytes(_solutions(store), fmt, row_limit=100, deadline=FOREVER)
    parsed = parse_query_results(body, format={"json": QueryResultsFormat.JSON, "xml": QueryResultsFormat.XML, "tsv": QueryResultsFormat.TSV}[fmt])
    assert [v.value for v in parsed.variables] == ["s", "o", "missing"]
    rows = [(r["s"], r["o"]) for r in parsed]
    expected = _rows(store)
    assert len(rows) == len(expected) == 5
    # Blank node labels are the writer's to choose; every other term comes back exactly.
    assert [r for r in rows if "_:" not in str(r[1])] == [r for r in expected if "_:" not in str(r[1])]


def test_csv_holds_lexical_forms_with_rfc4180_quoting(store: Store) -> None:
    body = solutions_bytes(_solutions(store), "csv", row_limit=100, deadline=FOREVER)
    assert body.endswith(b"\r\n")
    rows = list(csv.reader(io.StringIO(body.decode(), newline="")))
    assert rows[0] == ["s", "o", "missing"]
    values = {row[1] for row in rows[1:]}
    assert 'tab\there, "quoted"\nnewline' in values and "42" in values and "http://example.org/b" in values
    assert any(v.startswith("_:") for v in values)


def test_booleans_in_json_and_xml() -> None:
    assert json.loads(boolean_bytes(True, "json")) == {"head": {}, "boolean": True}
    assert bool(parse_query_results(boolean_bytes(False, "xml"), format=QueryResultsFormat.XML)) is False
    with pytest.raises(InvalidInput, match="JSON or XML"):
        boolean_bytes(True, "csv")


@pytest.mark.parametrize("fmt", ["turtle", "ntriples", "rdfxml", "jsonld"])
def test_graphs_read_back_with_pyoxigraph(store: Store, fmt: str) -> None:
    triples = list(store.query("CONSTRUCT WHERE { ?s ?p ?o }"))
    body = graph_bytes(iter(triples), fmt, row_limit=100, deadline=FOREVER)
    rdf = {"turtle": RdfFormat.TURTLE, "ntriples": RdfFormat.N_TRIPLES, "rdfxml": RdfFormat.RDF_XML, "jsonld": RdfFormat.JSON_LD}[fmt]
    assert len(list(parse(body, format=rdf))) == len(triples) == 5


def test_the_row_limit_stops_solutions_and_graphs(store: Store) -> None:
    with pytest.raises(InvalidInput, match="more than the limit of 4 rows"):
        solutions_bytes(_solutions(store), "json", row_limit=4, deadline=FOREVER)
    with pytest.raises(InvalidInput, match="more than the limit of 4 triples"):
        graph_bytes(store.query("CONSTRUCT WHERE { ?s ?p ?o }"), "turtle", row_limit=4, deadline=FOREVER)


def test_a_passed_deadline_stops_solutions_and_graphs(store: Store) -> None:
    with pytest.raises(QueryTimeout):
        solutions_bytes(_solutions(store), "xml", row_limit=100, deadline=time.monotonic() - 1)
    with pytest.raises(QueryTimeout):
        graph_bytes(store.query("CONSTRUCT WHERE { ?s ?p ?o }"), "rdfxml", row_limit=100, deadline=time.monotonic() - 1)
