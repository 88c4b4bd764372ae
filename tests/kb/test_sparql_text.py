"""The SPARQL lexer: query forms, SERVICE and LOAD refused wherever they are keywords, bound-term substitution."""

from __future__ import annotations

import pytest
from pyoxigraph import Literal, NamedNode, Store, Variable

from kb.errors import InvalidInput
from kb.queryfiles import load_query
from kb.sparql_text import is_update, names_dataset, query_form, refuse_forbidden, substitute


@pytest.mark.parametrize(
    ("text", "form"),
    [
        ("SELECT * WHERE { ?s ?p ?o }", "SELECT"),
        ("PREFIX ex: <http://example.org/ask#> # ASK in a comment\n construct { ?s ex:select ?o } WHERE { ?s ?p ?o }", "CONSTRUCT"),
        ('ASK { ?s ?p "SELECT" }', "ASK"),
        ("DESCRIBE <http://example.org/a>", "DESCRIBE"),
        ("INSERT DATA { <http://example.org/a> <http://example.org/b> 1 }", None),
    ],
)
def test_the_form_of_a_query_is_its_first_form_keyword(text: str, form: str | None) -> None:
    assert query_form(text) == form


def test_updates_are_told_from_queries() -> None:
    assert is_update("PREFIX ex: <http://example.org/> DELETE WHERE { ?s ex:p ?o }")
    assert not is_update("SELECT ?insert WHERE { ?insert ?p ?o }")


@pytest.mark.parametrize(
    "text",
    [
        "SELECT * WHERE { SERVICE <http://127.0.0.1:1/sparql> { ?s ?p ?o } }",
        "select * where { service silent <http://127.0.0.1:1/sparql> { ?s ?p ?o } }",
        "SELECT * WHERE { \\u0053ERVICE <http://127.0.0.1:1/sparql> { ?s ?p ?o } }",
        "LOAD <http://127.0.0.1:1/data.ttl>",
        "load silent <file:///etc/passwd> INTO GRAPH <http://example.org/g>",
        "DELETE { ?s ?p ?o } WHERE { SERVICE <http://127.0.0.1:1/> { ?s ?p ?o } }",
    ],
)
def test_service_and_load_are_refused_as_keywords(text: str) -> None:
    with pytest.raises(InvalidInput, match="fetches no URL"):
        refuse_forbidden(text)


@pytest.mark.parametrize(
    "text",
    [
        'SELECT * WHERE { ?s ?p "SERVICE LOAD" }',
        "SELECT ?service ?load WHERE { ?service <http://example.org/LOAD> ?load }",
        "PREFIX ex: <http://example.org/> SELECT * WHERE { ?s ex:service ex:LOAD } # SERVICE",
        "SELECT * WHERE { ?s ?p '''multi\nline SERVICE''' }",
    ],
)
def test_the_words_inside_strings_iris_names_and_comments_are_not_keywords(text: str) -> None:
    refuse_forbidden(text)


def test_names_dataset_sees_from_clauses_only() -> None:
    assert names_dataset("SELECT * FROM NAMED <http://example.org/g> WHERE { GRAPH ?g { ?s ?p ?o } }")
    assert not names_dataset("SELECT ?from WHERE { ?from ?p 'FROM' }")


BINDINGS = {
    "graph": NamedNode("https://w3id.org/vimantic/map/anto"),
    "class": NamedNode("https://w3id.org/vimantic/ontology#Object"),
    "minDetections": Literal(2),
    "minScore": Literal(0.5),
}


@pytest.mark.parametrize("name", ["objects", "objects_in_room", "map_summary", "robot_pose", "closest_objects"])
def test_substituted_packaged_queries_parse_and_keep_their_columns(name: str) -> None:
    text = load_query("queries", name)
    bound = {k: v for k, v in BINDINGS.items() if f"?{k}" in text}
    solutions = Store().query(substitute(text, bound))
    native = Store().query(text, substitutions={Variable(k): v for k, v in bound.items()})
    assert [v.value for v in solutions.variables] == [v.value for v in native.variables]


def test_substitution_gives_the_same_rows_as_pyoxigraph_substitutions() -> None:
    store = Store()
    store.update(
        "INSERT DATA { GRAPH <http://example.org/g> { <http://example.org/g> a <https://w3id.org/vimantic/ontology#House> ;"
        " <https://w3id.org/vimantic/ontology#hasRoom> <http://example.org/r1>, <http://example.org/r2> } }"
    )
    text = load_query("queries", "map_summary")
    graph = NamedNode("http://example.org/g")
    assert list(store.query(substitute(text, {"graph": graph}))) == list(store.query(text, substitutions={Variable("graph"): graph}))


@pytest.mark.parametrize(
    "text",
    ["SELECT ?y WHERE { BIND(1 AS ?x) }", "SELECT * WHERE { VALUES (?a ?x) { (1 2) } }", "SELECT * WHERE { VALUES ?x { 1 } }"],
)
def test_a_bound_variable_that_is_assigned_is_refused(text: str) -> None:
    with pytest.raises(InvalidInput, match="bound"):
        substitute(text, {"x": Literal(1)})
