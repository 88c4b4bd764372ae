"""The store: the T-box graph, maps surviving a reopen, the writer's group commits, recovery."""

from __future__ import annotations

from concurrent.futures import Future
from pathlib import Path

import pytest
import rdflib
from pyoxigraph import NamedNode
from rdflib.namespace import OWL, RDF, RDFS

from ingest import Ingestion, parse_body
from kb import KnowledgeBase, maps
from kb import ntriples as nt
from kb.changes import ChangeSet
from kb.errors import StoreUnavailable
from kb.iris import MapIris
from kb.recovery import remove_orphan_detections
from kb.vocabulary import ONTOLOGY_IRI
from ontologies import ontology_file
from tests.helpers import detection, detections_message, layout, map_statements, ndjson


def test_the_ontology_parses_and_every_class_has_a_label() -> None:
    graph = rdflib.Graph().parse(data=ontology_file("vimantic.ttl").read_text(), format="turtle")
    classes = [c for c in graph.subjects(RDF.type, OWL.Class) if str(c).startswith("https://w3id.org/vimantic/ontology#")]
    assert len(classes) > 60
    unlabeled = [c for c in classes if graph.value(c, RDFS.label) is None]
    assert unlabeled == []


def test_a_new_store_holds_the_tbox_in_its_own_graph(kb: KnowledgeBase) -> None:
    assert kb.graph_names() == [ONTOLOGY_IRI, ONTOLOGY_IRI + "/subclasses"]
    assert kb.ask("ASK { GRAPH <https://w3id.org/vimantic/ontology> { <https://w3id.org/vimantic/ontology#Bottle> ?p ?o } }")


def test_the_subclass_graph_holds_the_reflexive_transitive_closure(kb: KnowledgeBase) -> None:
    closure = "SELECT ?super ?c WHERE { GRAPH <https://w3id.org/vimantic/ontology/subclasses> { ?c rdfs:subClassOf ?super } }"
    path = "SELECT ?super ?c WHERE { GRAPH <https://w3id.org/vimantic/ontology> { ?c rdfs:subClassOf* ?super . ?c a owl:Class } }"
    prefixes = "PREFIX rdfs: <http://www.w3.org/2000/01/rdf-schema#> PREFIX owl: <http://www.w3.org/2002/07/owl#> "
    for name in ("Furniture", "Object", "Bottle"):
        bound = {"super": NamedNode(f"https://w3id.org/vimantic/ontology#{name}")}
        assert {r["c"] for r in kb.select(prefixes + closure, bound)} >= {r["c"] for r in kb.select(prefixes + path, bound)}
    assert {r["c"] for r in kb.select(prefixes + closure, {"super": NamedNode("https://w3id.org/vimantic/ontology#Bottle")})} == {
        "https://w3id.org/vimantic/ontology#Bottle"}


def test_the_tbox_is_loaded_once_not_on_every_open(tmp_path: Path) -> None:
    first = KnowledgeBase.open(tmp_path / "s")
    count = len(list(first.store.quads_for_pattern(None, None, None, None)))
    first.close()
    again = KnowledgeBase.open(tmp_path / "s")
    assert len(list(again.store.quads_for_pattern(None, None, None, None))) == count
    again.close()


def test_a_map_survives_closing_and_reopening_the_store(tmp_path: Path) -> None:
    store = KnowledgeBase.open(tmp_path / "s")
    ingestion = Ingestion(store)
    ingestion.put_map("anto", layout()).result()
    messages, _ = parse_body(ndjson(detections_message(1, detection()), detections_message(2, detection())))
    ingestion.ingest("anto", messages).result()
    before = map_statements(store, "anto")
    store.close()

    reopened = KnowledgeBase.open(tmp_path / "s")
    assert map_statements(reopened, "anto") == before
    objects = maps.read_objects(reopened, MapIris.of("anto"))
    assert [(o.number, o.detections) for o in objects] == [(1, 2)]
    # and ingestion goes on where it stopped: the resend is a duplicate, a new frame merges into object 1
    again = Ingestion(reopened)
    messages, _ = parse_body(ndjson(detections_message(2, detection()), detections_message(3, detection())))
    report = again.ingest("anto", messages).result()
    assert (report.accepted, report.duplicates) == (1, 1)
    assert [(o.number, o.detections) for o in maps.read_objects(reopened, MapIris.of("anto"))] == [(1, 3)]
    reopened.close()


def test_a_second_process_cannot_open_the_same_directory(tmp_path: Path) -> None:
    import subprocess
    import sys

    store = KnowledgeBase.open(tmp_path / "s")
    code = f"from kb import KnowledgeBase\ntry:\n    KnowledgeBase.open({str(tmp_path / 's')!r})\nexcept Exception as e:\n    print(type(e).__name__, e)\n"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60).stdout
    store.close()
    assert out.startswith("StoreUnavailable") and "in use by another process" in out


def _line(s: str, p: str, o: str) -> str:
    return nt.triple(nt.iri(s), nt.iri(p), nt.string(o))


def test_a_later_job_in_the_same_group_can_delete_what_an_earlier_one_inserted(kb: KnowledgeBase) -> None:
    graph = "https://example.org/g"
    line = _line("https://example.org/s", "https://example.org/p", "v")
    first = ChangeSet()
    first.insert(graph, [line])
    second = ChangeSet()
    second.delete(graph, [line])
    first.merge(second)
    assert first.inserts[graph] == {}
    # through the writer: two jobs queued back to back commit as one group
    blocker: Future[None] = Future()
    kb.writer.submit(lambda changes: blocker.result(5))
    a = kb.writer.submit(lambda changes: changes.insert(graph, [line]))
    b = kb.writer.submit(lambda changes: changes.delete(graph, [line]))
    commits = kb.writer.commits
    blocker.set_result(None)
    a.result(5), b.result(5)
    assert kb.writer.commits - commits <= 2
    assert not kb.ask("ASK { GRAPH ?g { ?s ?p ?o } FILTER(?g = <https://example.org/g>) }")


def test_replace_removes_every_statement_of_the_subject_whatever_its_form(kb: KnowledgeBase) -> None:
    graph, s = "https://example.org/g", "https://example.org/s"
    kb.writer.run(lambda c: c.insert(graph, [_line(s, "https://example.org/p", "old"), _line(s, "https://example.org/q", "x")]))
    kb.writer.run(lambda c: c.replace(graph, s, [_line(s, "https://example.org/p", "new")]))
    rows = kb.select("SELECT ?p ?o WHERE { GRAPH <https://example.org/g> { <https://example.org/s> ?p ?o } }")
    assert rows == [{"p": "https://example.org/p", "o": "new"}]


def test_a_failing_job_writes_nothing_and_the_others_commit(kb: KnowledgeBase) -> None:
    graph = "https://example.org/g"

    def bad(changes: ChangeSet) -> None:
        changes.insert(graph, [_line("https://example.org/bad", "https://example.org/p", "x")])
        raise ValueError("boom")

    failed = kb.writer.submit(bad)
    ok = kb.writer.submit(lambda c: c.insert(graph, [_line("https://example.org/good", "https://example.org/p", "x")]))
    with pytest.raises(ValueError, match="boom"):
        failed.result(5)
    ok.result(5)
    subjects = {r["s"] for r in kb.select("SELECT ?s WHERE { GRAPH ?g { ?s <https://example.org/p> ?o } }")}
    assert subjects == {"https://example.org/good"}


def test_large_appends_go_through_the_bulk_loader_and_are_all_stored(kb: KnowledgeBase) -> None:
    graph = "https://example.org/g"
    lines = [_line(f"https://example.org/d{i}", "https://example.org/p", str(i)) for i in range(5000)]
    kb.writer.run(lambda c: c.append(graph, lines))
    count = kb.select("SELECT (COUNT(*) AS ?n) WHERE { GRAPH <https://example.org/g> { ?s ?p ?o } }")[0]["n"]
    assert count == 5000


def test_recovery_removes_detections_whose_frame_was_never_committed(kb: KnowledgeBase) -> None:
    ingestion = Ingestion(kb)
    ingestion.put_map("anto", layout()).result()
    messages, _ = parse_body(ndjson(detections_message(1, detection())))
    ingestion.ingest("anto", messages).result()
    iris = MapIris.of("anto")
    committed = map_statements(kb, "anto")
    # What a crash after the bulk load and before the commit leaves: a detection of a frame that does not exist.
    orphan = iris.detection("r1", 7, 0)
    kb.writer.run(
        lambda c: c.append(
            iris.graph,
            [
                nt.triple(nt.iri(orphan), nt.iri("https://w3id.org/vimantic/ontology#inFrame"), nt.iri(iris.frame("r1", 7))),
                nt.triple(nt.iri(orphan), nt.iri("https://w3id.org/vimantic/ontology#score"), nt.double(0.9)),
            ],
        )
    )
    assert remove_orphan_detections(kb, iris) == 2
    assert map_statements(kb, "anto") == committed


def test_writes_after_close_are_refused(tmp_path: Path) -> None:
    store = KnowledgeBase.open(tmp_path / "s")
    writer = store.writer
    store.close()
    with pytest.raises(StoreUnavailable):
        writer.submit(lambda c: None)
