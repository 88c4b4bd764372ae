"""The Graph Store HTTP Protocol at /store (GET, HEAD, PUT, POST, DELETE on ?graph= and ?default) through a real
server, and map-graph writes keeping the ingestion in step; the map export and import over HTTP."""

from __future__ import annotations

from collections.abc import Iterator

import httpx
import pytest
from pyoxigraph import RdfFormat, parse

from tests.conftest import RunningServer
from tests.helpers import TWO_ROOMS, detection, detections_message
from vimantic.config import Settings

TOKEN = "gsp-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
NOTES = "https://example.org/notes"
TURTLE = {**AUTH, "Content-Type": "text/turtle"}
DATA = b'@prefix ex: <https://example.org/> . ex:n1 ex:says "hello" ; ex:knows [ ex:says "a blank node" ] .'
MAP = "https://w3id.org/vimantic/map/anto"


@pytest.fixture
def server_settings() -> Settings:
    return Settings(token=TOKEN)


@pytest.fixture
def client(server: RunningServer) -> Iterator[httpx.Client]:
    with server.client() as c:
        assert c.put("/maps/anto", json=TWO_ROOMS, headers=AUTH).status_code == 201
        assert c.post("/maps/anto/ingest", json=[detections_message(s, detection()) for s in (1, 2)], headers=AUTH).status_code == 200
        server.settle()  # the reasoning's writes are not the requests' changes
        yield c


def _triples(response: httpx.Response) -> list[str]:
    fmt = RdfFormat.from_media_type(response.headers["content-type"])
    assert fmt is not None
    return sorted(f"{q.subject} {q.predicate} {q.object}" for q in parse(response.content, format=fmt) if "_:" not in str(q))


def test_put_get_post_delete_a_named_graph(client: httpx.Client) -> None:
    assert client.get("/store", params={"graph": NOTES}).status_code == 404
    assert client.put("/store", params={"graph": NOTES}, content=DATA, headers=TURTLE).status_code == 201
    got = client.get("/store", params={"graph": NOTES})
    assert got.headers["content-type"].startswith("text/turtle")
    assert len(list(parse(got.content, format=RdfFormat.TURTLE))) == 3
    more = b'<https://example.org/n2> <https://example.org/says> "more" .'
    assert client.post("/store", params={"graph": NOTES}, content=more, headers={**AUTH, "Content-Type": "application/n-triples"}).status_code == 204
    assert '<https://example.org/n2> <https://example.org/says> "more"' in _triples(client.get("/store", params={"graph": NOTES}, headers={"Accept": "application/n-triples"}))
    replaced = client.put("/store", params={"graph": NOTES}, content=more, headers={**AUTH, "Content-Type": "application/n-triples"})
    assert replaced.status_code == 204
    assert _triples(client.get("/store", params={"graph": NOTES})) == ['<https://example.org/n2> <https://example.org/says> "more"']
    assert client.delete("/store", params={"graph": NOTES}, headers=AUTH).status_code == 204
    assert client.get("/store", params={"graph": NOTES}).status_code == 404
    assert client.delete("/store", params={"graph": NOTES}, headers=AUTH).status_code == 404


def test_head_says_whether_a_graph_exists_and_its_size(client: httpx.Client) -> None:
    head = client.head("/store", params={"graph": MAP})
    get = client.get("/store", params={"graph": MAP})
    assert head.status_code == 200 and head.content == b"" and int(head.headers["content-length"]) == len(get.content)
    assert client.head("/store", params={"graph": NOTES}).status_code == 404


@pytest.mark.parametrize(("accept", "fmt"), [("application/rdf+xml", RdfFormat.RDF_XML), ("application/ld+json", RdfFormat.JSON_LD), ("application/n-triples", RdfFormat.N_TRIPLES)])
def test_a_graph_is_sent_in_the_negotiated_format(client: httpx.Client, accept: str, fmt: RdfFormat) -> None:
    response = client.get("/store", params={"graph": MAP}, headers={"Accept": accept})
    assert len(list(parse(response.content, format=fmt))) == len(_triples(client.get("/store", params={"graph": MAP})))
    assert client.get("/store", params={"graph": MAP}, headers={"Accept": "image/png"}).status_code == 406


def test_the_default_graph(client: httpx.Client) -> None:
    assert _triples(client.get("/store", params={"default": ""})) == []
    assert client.put("/store?default", content=DATA, headers=TURTLE).status_code == 204
    assert len(_triples(client.get("/store?default"))) == 1  # and a blank-node statement, not compared
    # the union default graph of /sparql includes it
    ask = client.get("/sparql", params={"query": 'ASK { <https://example.org/n1> <https://example.org/says> "hello" }'}).json()
    assert ask["boolean"] is True
    assert client.delete("/store?default", headers=AUTH).status_code == 204
    assert _triples(client.get("/store?default")) == []


def test_a_write_to_a_map_graph_makes_ingestion_reload_the_map(client: httpx.Client) -> None:
    graph = client.get("/store", params={"graph": MAP}, headers={"Accept": "application/n-triples"}).text
    kept = "\n".join(line for line in graph.splitlines() if "/object/1>" not in line.split(" ")[0])
    assert client.put("/store", params={"graph": MAP}, content=kept.encode(), headers={**AUTH, "Content-Type": "application/n-triples"}).status_code == 204
    report = client.post("/maps/anto/ingest", json=detections_message(3, detection()), headers=AUTH).json()
    assert report["objects_created"] == 1  # the removed object 1 is not in the ingestion's memory any more
    assert [(o["id"], o["detections"]) for o in client.get("/maps/anto/objects", params={"min_detections": 1}).json()["objects"]] == [(2, 1)]


@pytest.mark.parametrize(
    ("method", "params", "content", "headers", "status", "message"),
    [
        ("GET", {}, b"", {}, 400, "exactly one of"),
        ("GET", {"graph": NOTES, "default": ""}, b"", {}, 400, "exactly one of"),
        ("GET", {"graph": "not an iri"}, b"", {}, 400, "absolute IRI"),
        ("PUT", {"graph": NOTES}, b"<broken", TURTLE, 400, "not valid"),
        ("PUT", {"graph": NOTES}, b"{}", {**AUTH, "Content-Type": "application/json"}, 415, "text/turtle"),
        ("PUT", {"graph": "https://w3id.org/vimantic/ontology"}, DATA, TURTLE, 409, "T-box"),
        ("DELETE", {"graph": "https://w3id.org/vimantic/ontology"}, b"", AUTH, 409, "T-box"),
        ("POST", {"graph": NOTES}, b'<https://example.org/a> <https://example.org/b> "x" } ; DROP ALL ; INSERT DATA { .', {**AUTH, "Content-Type": "application/n-triples"}, 400, "not valid"),
    ],
)
def test_bad_graph_store_requests_are_refused_and_change_nothing(
    client: httpx.Client, method: str, params: dict[str, str], content: bytes, headers: dict[str, str], status: int, message: str
) -> None:
    before = client.get("/sparql", params={"query": "SELECT (COUNT(*) AS ?n) WHERE { GRAPH ?g { ?s ?p ?o } }"}).json()
    response = client.request(method, "/store", params=params, content=content, headers=headers)
    assert response.status_code == status and message in response.json()["error"]
    assert client.get("/sparql", params={"query": "SELECT (COUNT(*) AS ?n) WHERE { GRAPH ?g { ?s ?p ?o } }"}).json() == before


# ------------------------------------------------------------------------------------------- export, import
def test_export_over_http_imports_back_as_the_same_map(client: httpx.Client) -> None:
    before = _triples(client.get("/store", params={"graph": MAP}))
    for fmt in ("turtle", "rdfxml", "nquads", "ntriples"):
        exported = client.get("/maps/anto/export", params={"format": fmt})
        assert exported.status_code == 200 and "attachment" in exported.headers["content-disposition"]
        imported = client.post("/maps/copy/import", params={"format": fmt, "replace": "true"}, content=exported.content, headers=AUTH)
        assert imported.status_code == 200 and imported.json()["source_map"] == "anto"
        copy = _triples(client.get("/store", params={"graph": "https://w3id.org/vimantic/map/copy"}))
        assert copy == sorted(t.replace("/map/anto", "/map/copy").replace('"anto"', '"copy"') for t in before)
    assert client.get("/maps/copy/objects").json()["count"] == 1
    for fmt in ("rdfxml", "nquads"):  # without ?format, the Content-Type names it
        exported = client.get("/maps/anto/export", params={"format": fmt})
        typed = client.post("/maps/copy/import", params={"replace": "true"}, content=exported.content,
                            headers={**AUTH, "Content-Type": exported.headers["content-type"]})
        assert typed.status_code == 200 and typed.json()["source_map"] == "anto", typed.text
    conflict = client.post("/maps/copy/import", content=client.get("/maps/anto/export").content, headers=AUTH)
    assert conflict.status_code == 409
    assert client.get("/maps/anto/export", params={"format": "yaml"}).status_code == 422
    assert client.get("/maps/ghost/export").status_code == 404
