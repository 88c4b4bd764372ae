"""The remote backend (`KnowledgeBase.remote`, `kb.remote`): the store and ingestion suites against an Oxigraph
server, two services sharing one server, and the store's errors reaching the caller.

The store tests of `tests/kb/test_store.py` and `tests/ingest/test_ingestion.py` that take a `kb` run here a
second time with `kb` overridden by a knowledge base over a fresh Oxigraph server (started and stopped by the
`oxigraph` fixture on a free port), so every test added there runs against both backends.
"""

from __future__ import annotations

import inspect
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import pytest
from pyoxigraph import Literal, NamedNode

from ingest import Ingestion, parse_body
from kb import KnowledgeBase, maps
from kb.errors import QuerySyntaxError, StoreUnavailable
from kb.iris import MapIris
from kb.sparql_text import substitute, tokens
from queries import list_objects, map_summary
from tests.conftest import OxigraphServer, start_oxigraph, stop_oxigraph
from tests.helpers import detection, detections_message, layout, localization, map_statements, ndjson
from tests.ingest import test_ingestion as ingestion_tests
from tests.kb import test_store as store_tests
from vimantic.service import Service


@pytest.fixture
def kb(remote_kb: KnowledgeBase) -> KnowledgeBase:
    """Overrides the suite's `kb` for the adopted tests below: the same tests, over the remote backend."""
    return remote_kb


def _adopt(module: ModuleType) -> None:
    """Collect here every test of `module` that works on the `kb` fixture (directly or through `ingestion`)."""
    for name, value in vars(module).items():
        if name.startswith("test_") and inspect.isfunction(value):
            if {"kb", "ingestion", "service"} & set(inspect.signature(value).parameters):
                globals()[f"{name}__remote"] = value


_adopt(store_tests)
_adopt(ingestion_tests)
ingestion = ingestion_tests.ingestion  # the fixture, so that it takes this module's `kb`


def send(ingestion: Ingestion, map_id: str, *messages: dict) -> None:  # type: ignore[type-arg]
    parsed, rejected = parse_body(ndjson(*messages))
    ingestion.ingest(map_id, parsed, rejected=rejected).result(30)


def test_a_map_written_remotely_reads_back_the_same_as_on_disk(tmp_path: Path, remote_kb: KnowledgeBase) -> None:
    messages = [detections_message(s, detection(), detection("chair", x=1.0, y=-0.5, score=0.85, size=(0.5, 0.5, 0.9))) for s in (1, 2, 3)]
    local = KnowledgeBase.open(tmp_path / "local")
    try:
        for store in (local, remote_kb):
            ingestion = Ingestion(store)
            ingestion.put_map("anto", layout()).result(30)
            send(ingestion, "anto", *messages, localization(4, 1.5, 1.0))
        assert map_statements(remote_kb, "anto") == map_statements(local, "anto")
        vocabulary = Ingestion(local).objects
        for store in (local, remote_kb):
            assert map_summary(store, "anto") == {"rooms": 2, "robots": 1, "objects": 2, "detections": 6, "frames": 4}
        assert list_objects(remote_kb, vocabulary, "anto", category="furniture") == list_objects(local, vocabulary, "anto", category="furniture")
    finally:
        local.close()


def test_bound_values_reach_a_remote_store_as_terms_never_as_query_text(remote_kb: KnowledgeBase) -> None:
    Ingestion(remote_kb).put_map("anto", layout()).result(30)
    hostile = 'x" } ; DROP ALL ; SELECT * WHERE { "'
    rows = remote_kb.select("SELECT ?label ?s WHERE { GRAPH ?g { ?s <http://www.w3.org/2000/01/rdf-schema#label> ?label } }", {"label": Literal(hostile)})
    assert rows == []
    assert maps.list_maps(remote_kb) == ["anto"]  # nothing was dropped
    text = substitute("SELECT ?label WHERE { ?s ?p ?label }", {"label": Literal(hostile)})
    assert "DROP" in text and not any(t.word == "DROP" for t in tokens(text))  # only inside escaped literals


def test_two_services_each_owning_a_map_share_one_oxigraph_server(oxigraph: OxigraphServer) -> None:
    with Service(KnowledgeBase.remote(oxigraph.url)) as north, Service(KnowledgeBase.remote(oxigraph.url)) as south:
        north.ingestion.put_map("north", layout()).result(30)
        south.ingestion.put_map("south", layout()).result(30)
        send(north.ingestion, "north", *[detections_message(s, detection()) for s in (1, 2)])
        send(south.ingestion, "south", *[detections_message(s, detection("chair", size=(0.5, 0.5, 0.9))) for s in (1, 2, 3)])
        for service in (north, south):  # each sees both maps
            assert service.maps() == ["north", "south"]
            assert [o.category for o in list_objects(service.kb, service.objects, "north")] == ["bottle"]
            assert [(o.category, o.detections) for o in list_objects(service.kb, service.objects, "south")] == [("chair", 3)]
        send(north.ingestion, "north", detections_message(3, detection()))
        assert [o.detections for o in list_objects(south.kb, south.objects, "north")] == [3]


def test_the_tbox_is_loaded_once_into_a_shared_store(oxigraph: OxigraphServer) -> None:
    first = KnowledgeBase.remote(oxigraph.url)
    count = len(list(first.store.quads_for_pattern(None, None, None, NamedNode("https://w3id.org/vimantic/ontology"))))
    second = KnowledgeBase.remote(oxigraph.url)
    assert len(list(second.store.quads_for_pattern(None, None, None, NamedNode("https://w3id.org/vimantic/ontology")))) == count > 1000
    first.close()
    second.close()


def test_a_syntax_error_from_the_remote_store_is_the_parsers_message(remote_kb: KnowledgeBase) -> None:
    with pytest.raises(QuerySyntaxError, match="error at 1:"):
        remote_kb.query("SELEC ?x WHERE { }")


@pytest.fixture
def stopped_server(tmp_path: Path) -> Iterator[str]:
    server = start_oxigraph(tmp_path / "gone")
    stop_oxigraph(server)
    yield server.url


def test_an_unreachable_store_is_a_clear_store_unavailable(stopped_server: str) -> None:
    with pytest.raises(StoreUnavailable, match="cannot reach the remote store"):
        KnowledgeBase.remote(stopped_server)


def test_the_map_iris_of_a_remote_map_are_the_same(remote_kb: KnowledgeBase) -> None:
    Ingestion(remote_kb).put_map("anto", layout()).result(30)
    assert remote_kb.graph_names() == [MapIris.of("anto").graph, "https://w3id.org/vimantic/ontology", "https://w3id.org/vimantic/ontology/subclasses"]
