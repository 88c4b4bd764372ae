"""The HTTP API over the remote backend (`vimantic serve --store URL`): SPARQL queries and updates, the graph
store, the export and a runaway query's deadline, with the maps in an Oxigraph server."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from kb import KnowledgeBase
from tests.conftest import RunningServer, start_oxigraph, start_server, stop_oxigraph
from tests.helpers import TWO_ROOMS, detection, detections_message
from vimantic.config import Settings
from vimantic.service import Service

BOTTLES = "PREFIX vm: <https://w3id.org/vimantic/ontology#> SELECT ?o ?n WHERE { ?o a vm:Bottle ; vm:nDetections ?n }"


@pytest.fixture
def remote_server(tmp_path: Path) -> Iterator[RunningServer]:
    # --timeout-s makes Oxigraph itself stop a query past the deadline vimantic gives it.
    oxigraph = start_oxigraph(tmp_path / "oxigraph", "--timeout-s", "2")
    settings = Settings(query_timeout=2.0, store_url=oxigraph.url)
    try:
        with Service(KnowledgeBase.remote(oxigraph.url)) as service:
            server, thread, url = start_server(service, settings)
            try:
                with httpx.Client(base_url=url, timeout=30) as c:
                    assert c.put("/maps/anto", json=TWO_ROOMS).status_code == 201
                    assert c.post("/maps/anto/ingest", json=[detections_message(s, detection()) for s in (1, 2)]).status_code == 200
                yield RunningServer(url=url, service=service, settings=settings)
            finally:
                server.should_exit = True
                thread.join(10)
    finally:
        stop_oxigraph(oxigraph)


def test_queries_updates_and_the_graph_store_work_over_a_remote_store(remote_server: RunningServer) -> None:
    with remote_server.client() as c:
        assert [b["n"]["value"] for b in c.get("/sparql", params={"query": BOTTLES}).json()["results"]["bindings"]] == ["2"]
        turtle = c.get("/sparql", params={"query": "CONSTRUCT WHERE { ?o a <https://w3id.org/vimantic/ontology#Bottle> }"}, headers={"Accept": "text/turtle"})
        assert b"object/1" in turtle.content
        assert c.post("/sparql", data={"update": 'INSERT DATA { GRAPH <https://example.org/n> { <https://example.org/a> <https://example.org/b> "c" } }'}).status_code == 204
        assert c.get("/store", params={"graph": "https://example.org/n"}, headers={"Accept": "application/n-triples"}).text.strip() == (
            '<https://example.org/a> <https://example.org/b> "c" .'
        )
        assert c.put("/store", params={"graph": "https://example.org/n"}, content=b"", headers={"Content-Type": "text/turtle"}).status_code == 204
        assert c.get("/sparql", params={"query": "ASK { GRAPH <https://example.org/n> { ?s ?p ?o } }"}).json()["boolean"] is False
        assert c.get("/maps/anto/export", params={"format": "rdfxml"}).content.startswith(b"<?xml")
        bad = c.get("/sparql", params={"query": "SELEC ?x"})
        assert bad.status_code == 400 and "error at" in bad.json()["error"]


def test_a_runaway_query_on_a_remote_store_stops_at_its_deadline(remote_server: RunningServer) -> None:
    with remote_server.client() as c:
        answer = c.get("/sparql", params={"query": "SELECT (COUNT(*) AS ?n) WHERE { ?a ?b ?c . ?d ?e ?f . ?g ?h ?i }"})
        assert answer.status_code == 503
        assert c.get("/healthz").status_code == 200
        assert c.post("/maps/anto/ingest", json=detections_message(3, detection())).json()["accepted"] == 1
