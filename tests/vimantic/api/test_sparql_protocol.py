"""The SPARQL 1.1 Protocol at /sparql through a real server: every protocol case with httpx, then real clients
(SPARQLWrapper, rdflib's SPARQLStore and SPARQLUpdateStore), deadlines, the service description and the page."""

from __future__ import annotations

import csv
import io
import json
import threading
from collections.abc import Iterator

import httpx
import pytest
import rdflib
from pyoxigraph import QueryResultsFormat, RdfFormat, parse, parse_query_results
from rdflib.plugins.stores.sparqlstore import SPARQLStore, SPARQLUpdateStore
from SPARQLWrapper import JSON, POST, SPARQLWrapper, TURTLE, XML

from tests.conftest import RunningServer
from tests.helpers import TWO_ROOMS, detection, detections_message
from vimantic.config import Settings

TOKEN = "s3cret-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
VM = "PREFIX vm: <https://w3id.org/vimantic/ontology#> "
BOTTLES = VM + "SELECT ?o ?n WHERE { ?o a vm:Bottle ; vm:nDetections ?n }"
MAP = "https://w3id.org/vimantic/map/anto"
TBOX = "https://w3id.org/vimantic/ontology"
# Three-way cartesian product over every graph, counted: computes everything before its first row.
RUNAWAY = "SELECT (COUNT(*) AS ?n) WHERE { ?a ?b ?c . ?d ?e ?f . ?g ?h ?i }"


@pytest.fixture
def server_settings() -> Settings:
    return Settings(token=TOKEN, query_timeout=3.0, query_row_limit=1000)


@pytest.fixture
def client(server: RunningServer) -> Iterator[httpx.Client]:
    with server.client() as c:
        assert c.put("/maps/anto", json=TWO_ROOMS, headers=AUTH).status_code == 201
        assert c.post("/maps/anto/ingest", json=[detections_message(s, detection()) for s in (1, 2)], headers=AUTH).status_code == 200
        server.settle()  # the reasoning's writes are not the requests' changes
        yield c


def _bindings(response: httpx.Response) -> list[dict[str, str]]:
    return [{k: v["value"] for k, v in row.items()} for row in response.json()["results"]["bindings"]]


# ------------------------------------------------------------------------------------------- queries
def test_query_by_get_form_post_and_direct_post_give_the_same_answer(client: httpx.Client) -> None:
    got = client.get("/sparql", params={"query": BOTTLES})
    assert got.status_code == 200 and got.headers["content-type"].startswith("application/sparql-results+json")
    assert [r["n"] for r in _bindings(got)] == ["2"]
    form = client.post("/sparql", data={"query": BOTTLES})
    direct = client.post("/sparql", content=BOTTLES, headers={"Content-Type": "application/sparql-query; charset=utf-8"})
    assert form.json() == direct.json() == got.json()


@pytest.mark.parametrize(
    ("accept", "media_type", "parser"),
    [
        ("application/sparql-results+xml", "application/sparql-results+xml", QueryResultsFormat.XML),
        ("text/tab-separated-values", "text/tab-separated-values", QueryResultsFormat.TSV),
        ("application/json;q=0.5, text/csv;q=0.1", "application/sparql-results+json", QueryResultsFormat.JSON),
        ("*/*", "application/sparql-results+json", QueryResultsFormat.JSON),
    ],
)
def test_select_results_are_negotiated(client: httpx.Client, accept: str, media_type: str, parser: QueryResultsFormat) -> None:
    response = client.get("/sparql", params={"query": BOTTLES}, headers={"Accept": accept})
    assert response.headers["content-type"].split(";")[0] == media_type
    rows = list(parse_query_results(response.content, format=parser))
    assert [r["n"].value for r in rows] == ["2"]


def test_select_results_as_csv(client: httpx.Client) -> None:
    response = client.get("/sparql", params={"query": BOTTLES}, headers={"Accept": "text/csv"})
    assert response.headers["content-type"].startswith("text/csv")
    assert list(csv.reader(io.StringIO(response.text, newline=""))) == [["o", "n"], [f"{MAP}/object/1", "2"]]


@pytest.mark.parametrize(
    ("accept", "fmt"),
    [("text/turtle", RdfFormat.TURTLE), ("application/n-triples", RdfFormat.N_TRIPLES), ("application/rdf+xml", RdfFormat.RDF_XML), ("application/ld+json", RdfFormat.JSON_LD)],
)
def test_construct_and_describe_graphs_are_negotiated(client: httpx.Client, accept: str, fmt: RdfFormat) -> None:
    construct = VM + "CONSTRUCT { ?o vm:nDetections ?n } WHERE { ?o a vm:Bottle ; vm:nDetections ?n }"
    response = client.get("/sparql", params={"query": construct}, headers={"Accept": accept})
    assert response.headers["content-type"].split(";")[0] == fmt.media_type
    assert [q.object.value for q in parse(response.content, format=fmt)] == ["2"]
    describe = client.get("/sparql", params={"query": f"DESCRIBE <{MAP}/object/1>"}, headers={"Accept": accept})
    assert len(list(parse(describe.content, format=fmt))) > 10


def test_ask_answers_json_and_xml_and_406_otherwise(client: httpx.Client) -> None:
    ask = VM + "ASK { ?o a vm:Bottle }"
    assert client.get("/sparql", params={"query": ask}).json() == {"head": {}, "boolean": True}
    xml = client.get("/sparql", params={"query": ask}, headers={"Accept": "application/sparql-results+xml"})
    assert bool(parse_query_results(xml.content, format=QueryResultsFormat.XML)) is True
    refused = client.get("/sparql", params={"query": ask}, headers={"Accept": "text/csv"})
    assert refused.status_code == 406 and "application/sparql-results+json" in refused.json()["error"]


@pytest.mark.parametrize(
    ("query", "accept"),
    [(BOTTLES, "image/png"), (BOTTLES, "text/turtle"), (VM + "CONSTRUCT WHERE { ?s a vm:Bottle }", "application/sparql-results+json"), (BOTTLES, "text/csv;q=0")],
)
def test_an_unsupported_accept_is_406(client: httpx.Client, query: str, accept: str) -> None:
    response = client.get("/sparql", params={"query": query}, headers={"Accept": accept})
    assert response.status_code == 406 and "acceptable" in response.json()["error"]


def test_the_default_graph_is_the_union_unless_the_protocol_or_from_names_it(client: httpx.Client) -> None:
    count = "SELECT (COUNT(*) AS ?n) WHERE { ?s a <https://w3id.org/vimantic/ontology#Bottle> }"
    assert _bindings(client.get("/sparql", params={"query": count}))[0]["n"] == "1"
    only_tbox = client.get("/sparql", params={"query": count, "default-graph-uri": TBOX})
    assert _bindings(only_tbox)[0]["n"] == "0"
    only_map = client.get("/sparql", params=[("query", count), ("default-graph-uri", TBOX), ("default-graph-uri", MAP)])
    assert _bindings(only_map)[0]["n"] == "1"
    with_from = "SELECT (COUNT(*) AS ?n) FROM <https://w3id.org/vimantic/ontology> WHERE { ?s a <https://w3id.org/vimantic/ontology#Bottle> }"
    assert _bindings(client.get("/sparql", params={"query": with_from}))[0]["n"] == "0"


def test_named_graph_uri_limits_the_graphs_a_query_sees(client: httpx.Client) -> None:
    graphs = "SELECT DISTINCT ?g WHERE { GRAPH ?g { ?s ?p ?o } } ORDER BY ?g"
    # every graph: the map, the T-box, and the map's inferences once the reasoner has written them
    assert {MAP, TBOX} <= {r["g"] for r in _bindings(client.get("/sparql", params={"query": graphs}))} <= {MAP, TBOX, TBOX + "/subclasses", MAP + "/inferred"}
    named = client.get("/sparql", params={"query": graphs, "named-graph-uri": MAP})
    assert [r["g"] for r in _bindings(named)] == [MAP]
    form = client.post("/sparql", data={"query": graphs, "named-graph-uri": TBOX})
    assert [r["g"] for r in _bindings(form)] == [TBOX]


@pytest.mark.parametrize(
    ("request_kwargs", "status", "message"),
    [
        ({"params": {"query": "SELEC ?x WHERE {}"}}, 400, "error at 1:1"),
        ({"params": {"query": "SELECT ?x WHERE { ?x ?p }"}}, 400, "error at"),
        ({"params": {"query": "SELECT * WHERE { SERVICE <http://127.0.0.1:9/sparql> { ?s ?p ?o } }"}}, 422, "SERVICE"),
        ({"params": {"query": "SELECT * WHERE { GRAPH ?g { ?s ?p ?o } }"}}, 422, "more than the limit of 1000 rows"),
        ({"params": {"query": BOTTLES, "default-graph-uri": "not an iri"}}, 422, "absolute IRIs"),
        ({"params": {"query": BOTTLES, "timeout": "-1"}}, 422, "positive number"),
        ({"params": {"query": BOTTLES, "timeout": "nan"}}, 422, "positive number"),
        ({"params": {"query": ""}}, 422, "give the query"),
    ],
)
def test_bad_queries_get_a_clear_4xx(client: httpx.Client, request_kwargs: dict, status: int, message: str) -> None:  # type: ignore[type-arg]
    response = client.get("/sparql", **request_kwargs)
    assert response.status_code == status and message in response.json()["error"]
    assert client.get("/healthz").status_code == 200


def test_a_post_of_another_content_type_is_415(client: httpx.Client) -> None:
    response = client.post("/sparql", content=BOTTLES, headers={"Content-Type": "text/plain"})
    assert response.status_code == 415 and "application/sparql-query" in response.json()["error"]


# ------------------------------------------------------------------------------------------- deadlines
def test_a_runaway_query_stops_at_its_deadline_while_ingestion_and_healthz_go_on(server: RunningServer, client: httpx.Client) -> None:
    outcome: dict[str, httpx.Response] = {}

    def run() -> None:
        with server.client() as other:
            outcome["query"] = other.get("/sparql", params={"query": RUNAWAY, "timeout": "2"})

    query = threading.Thread(target=run)
    query.start()
    seq, during = 10, 0
    while query.is_alive():
        assert client.get("/healthz").status_code == 200
        ingested = client.post("/maps/anto/ingest", json=detections_message(seq, detection()), headers=AUTH)
        assert ingested.status_code == 200 and ingested.json()["accepted"] == 1
        seq, during = seq + 1, during + query.is_alive()
    query.join()
    answer = outcome["query"]
    assert answer.status_code == 503 and "deadline of 2 s" in answer.json()["error"]
    assert during >= 3
    # the service is fine afterwards, and the next query sees every acknowledged write
    assert [r["n"] for r in _bindings(client.get("/sparql", params={"query": BOTTLES}))] == [str(2 + seq - 10)]


def test_the_timeout_parameter_cannot_raise_the_configured_deadline(client: httpx.Client) -> None:
    answer = client.get("/sparql", params={"query": RUNAWAY, "timeout": "3600"}, timeout=60)
    assert answer.status_code == 503 and "deadline of 3 s" in answer.json()["error"]


# ------------------------------------------------------------------------------------------- updates
UPDATE = "INSERT DATA { GRAPH <https://example.org/notes> { <https://example.org/n1> <https://example.org/says> \"hello\" } }"
NOTES = "SELECT ?o WHERE { GRAPH <https://example.org/notes> { ?s ?p ?o } }"


def test_updates_by_form_and_direct_post_need_the_token(client: httpx.Client) -> None:
    for headers in ({}, {"Authorization": "Bearer wrong"}, {"Authorization": TOKEN}):
        refused = client.post("/sparql", data={"update": UPDATE}, headers=headers)
        assert refused.status_code == 401 and refused.headers["www-authenticate"] == "Bearer"
    assert _bindings(client.get("/sparql", params={"query": NOTES})) == []
    assert client.post("/sparql", data={"update": UPDATE}, headers=AUTH).status_code == 204
    direct = "DELETE DATA { GRAPH <https://example.org/notes> { <https://example.org/n1> <https://example.org/says> \"hello\" } }"
    assert client.post("/sparql", content=direct, headers={**AUTH, "Content-Type": "application/sparql-update"}).status_code == 204
    assert _bindings(client.get("/sparql", params={"query": NOTES})) == []


@pytest.mark.parametrize(
    ("update", "status", "message"),
    [
        ("INSERT DATA { <https://example.org/a> <https://example.org/b> }", 400, "error at"),
        ("LOAD <http://127.0.0.1:9/data.ttl>", 422, "LOAD is disabled"),
        ("DELETE { ?s ?p ?o } WHERE { SERVICE <http://127.0.0.1:9/> { ?s ?p ?o } }", 422, "SERVICE"),
        ("DROP GRAPH <https://example.org/none>", 409, "does not exist"),
    ],
)
def test_bad_updates_are_refused_and_change_nothing(client: httpx.Client, update: str, status: int, message: str) -> None:
    before = client.get("/sparql", params={"query": "SELECT (COUNT(*) AS ?n) WHERE { GRAPH ?g { ?s ?p ?o } }"}).json()
    response = client.post("/sparql", data={"update": update}, headers=AUTH)
    assert response.status_code == status and message in response.json()["error"]
    assert client.get("/sparql", params={"query": "SELECT (COUNT(*) AS ?n) WHERE { GRAPH ?g { ?s ?p ?o } }"}).json() == before


def test_after_an_update_ingestion_reloads_the_map_from_the_store(client: httpx.Client) -> None:
    # Remove the bottle by hand; without a reload, the next detection would fuse into the forgotten object 1.
    remove = f"DELETE WHERE {{ GRAPH <{MAP}> {{ <{MAP}/object/1> ?p ?o }} }}"
    assert client.post("/sparql", data={"update": remove}, headers=AUTH).status_code == 204
    report = client.post("/maps/anto/ingest", json=detections_message(3, detection()), headers=AUTH).json()
    assert report["objects_created"] == 1
    objects = client.get("/maps/anto/objects", params={"min_detections": 1}).json()["objects"]
    assert [(o["id"], o["detections"]) for o in objects] == [(2, 1)]


# ------------------------------------------------------------------------------------------- description, page
def test_get_without_a_query_is_the_service_description(client: httpx.Client, server: RunningServer) -> None:
    for headers in ({}, {"Accept": "text/turtle"}):
        response = client.get("/sparql", headers=headers)
        assert response.headers["content-type"].startswith("text/turtle")
        graph = rdflib.Graph().parse(data=response.text, format="turtle")
        sd = rdflib.Namespace("http://www.w3.org/ns/sparql-service-description#")
        endpoint = rdflib.URIRef(f"{server.url}/sparql")
        assert (endpoint, rdflib.RDF.type, sd.Service) in graph and (endpoint, sd.feature, sd.UnionDefaultGraph) in graph
        assert {MAP, TBOX} <= {str(n) for n in graph.objects(None, sd.name)} <= {MAP, TBOX, TBOX + "/subclasses", MAP + "/inferred"}
    assert client.get("/sparql", headers={"Accept": "application/ld+json"}).json()


def test_a_browser_gets_the_query_page_with_the_packaged_examples(client: httpx.Client) -> None:
    page = client.get("/sparql", headers={"Accept": "text/html,application/xhtml+xml,application/xml;q=0.9,*/*;q=0.8"})
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    assert "/sparql/page/yasgui.min.js" in page.text
    data = page.text.split('id="example-queries">')[1].split("</script>")[0]
    examples = {e["name"]: e for e in json.loads(data)}
    assert "objects" in examples and examples["objects"]["title"].startswith("The fused objects of one map")
    for name in ("yasgui.min.js", "yasgui.min.css", "page.js", "LICENSE-yasgui.txt"):
        assert client.get(f"/sparql/page/{name}").status_code == 200
    assert "MIT" in client.get("/sparql/page/LICENSE-yasgui.txt").text
    assert client.get("/sparql/page/..%2Fsparql.py").status_code == 404


# ------------------------------------------------------------------------------------------- real clients
def _wrapper(server: RunningServer) -> SPARQLWrapper:
    wrapper = SPARQLWrapper(f"{server.url}/sparql", updateEndpoint=f"{server.url}/sparql")
    wrapper.addCustomHttpHeader("Authorization", f"Bearer {TOKEN}")
    return wrapper


def test_sparqlwrapper_select_ask_construct_and_update(server: RunningServer, client: httpx.Client) -> None:
    sparql = _wrapper(server)
    sparql.setQuery(BOTTLES)
    sparql.setReturnFormat(JSON)
    assert [b["n"]["value"] for b in sparql.query().convert()["results"]["bindings"]] == ["2"]
    sparql.setReturnFormat(XML)  # SPARQLWrapper's default: XML results, parsed into a DOM
    assert len(sparql.query().convert().getElementsByTagName("result")) == 1
    sparql.setQuery(VM + "ASK { ?o a vm:Bottle }")
    sparql.setReturnFormat(JSON)
    assert sparql.query().convert()["boolean"] is True
    sparql.setQuery(VM + "CONSTRUCT { ?o a vm:Bottle } WHERE { ?o a vm:Bottle }")
    sparql.setReturnFormat(TURTLE)
    assert b"object/1" in sparql.query().convert()
    sparql.setMethod(POST)
    sparql.setQuery(UPDATE)
    sparql.query()
    assert [r["o"] for r in _bindings(client.get("/sparql", params={"query": NOTES}))] == ["hello"]


def test_rdflib_sparqlstore_and_sparqlupdatestore(server: RunningServer, client: httpx.Client) -> None:
    store = SPARQLStore(f"{server.url}/sparql")
    graph = rdflib.Graph(store)
    rows = list(graph.query(BOTTLES))
    assert [int(n) for _, n in rows] == [2]
    assert bool(graph.query(VM + "ASK { ?o a vm:Bottle }"))
    updater = SPARQLUpdateStore(f"{server.url}/sparql", f"{server.url}/sparql", headers=AUTH)
    notes = rdflib.Graph(updater, identifier=rdflib.URIRef("https://example.org/notes"))
    notes.add((rdflib.URIRef("https://example.org/n2"), rdflib.URIRef("https://example.org/says"), rdflib.Literal("from rdflib")))
    assert [r["o"] for r in _bindings(client.get("/sparql", params={"query": NOTES}))] == ["from rdflib"]
    assert len(notes) == 1
    notes.remove((None, None, None))
    assert _bindings(client.get("/sparql", params={"query": NOTES})) == []
