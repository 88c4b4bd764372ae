"""A map as a self-contained OWL ontology: rdflib and owlready2 load it; exported and imported, it is the same map."""

from __future__ import annotations

import warnings
from pathlib import Path

import owlready2
import pytest
import rdflib

from ingest import Ingestion, parse_body
from kb import KnowledgeBase
from kb.errors import Conflict, InvalidInput, NotFound
from kb.export import export_map, import_map, ontology_iri
from kb.iris import MapIris
from tests.helpers import detection, detections_message, layout, localization, map_statements, ndjson

RDFLIB_FORMATS = {"turtle": "turtle", "rdfxml": "xml", "ntriples": "nt"}


def _map(kb: KnowledgeBase, map_id: str = "anto") -> Ingestion:
    ingestion = Ingestion(kb)
    ingestion.put_map(map_id, layout()).result(30)
    messages = [detections_message(s, detection(), detection("chair", x=1.0, y=-0.5, score=0.85, size=(0.5, 0.5, 0.9))) for s in (1, 2, 3)]
    parsed, _ = parse_body(ndjson(*messages, localization(4, 1.5, 1.0)))
    ingestion.ingest(map_id, parsed).result(30)
    return ingestion


@pytest.mark.parametrize("fmt", ["turtle", "rdfxml", "nquads", "ntriples"])
def test_export_then_import_into_a_fresh_store_gives_the_same_statements(any_kb: KnowledgeBase, tmp_path: Path, fmt: str) -> None:
    _map(any_kb)
    data = export_map(any_kb, "anto", fmt)
    fresh = KnowledgeBase.open(tmp_path / "fresh")
    try:
        report = import_map(fresh, "anto", data, fmt).result(30)
        assert map_statements(fresh, "anto") == map_statements(any_kb, "anto")
        assert report.statements == len(map_statements(any_kb, "anto")) and report.source_map == "anto"
        # and the imported map goes on: a new detection fuses into the imported bottle
        ingestion = Ingestion(fresh)
        parsed, _ = parse_body(ndjson(detections_message(5, detection())))
        assert ingestion.ingest("anto", parsed).result(30).objects_created == 0
    finally:
        fresh.close()


@pytest.mark.parametrize("fmt", ["turtle", "rdfxml", "ntriples"])
def test_rdflib_loads_the_export_as_one_owl_ontology(kb: KnowledgeBase, fmt: str) -> None:
    _map(kb)
    graph = rdflib.Graph().parse(data=export_map(kb, "anto", fmt), format=RDFLIB_FORMATS[fmt])
    ontologies = set(graph.subjects(rdflib.RDF.type, rdflib.OWL.Ontology))
    assert ontologies == {rdflib.URIRef(ontology_iri(MapIris.of("anto")))}
    bottle = rdflib.URIRef("https://w3id.org/vimantic/map/anto/object/1")
    assert (bottle, rdflib.RDF.type, rdflib.URIRef("https://w3id.org/vimantic/ontology#Bottle")) in graph
    assert (rdflib.URIRef("https://w3id.org/vimantic/ontology#Bottle"), rdflib.RDF.type, rdflib.OWL.Class) in graph


def test_rdflib_loads_the_nquads_export_with_its_graphs(kb: KnowledgeBase) -> None:
    _map(kb)
    dataset = rdflib.Dataset()
    with warnings.catch_warnings():
        # rdflib 7.6's own N-Quads parser calls its deprecated Dataset.default_context.
        warnings.simplefilter("ignore", DeprecationWarning)
        dataset.parse(data=export_map(kb, "anto", "nquads"), format="nquads")
        graphs = {str(q[3]) for q in dataset.quads((None, None, None, None))}
    assert {"https://w3id.org/vimantic/ontology", "https://w3id.org/vimantic/map/anto"} <= graphs


@pytest.mark.parametrize("fmt", ["rdfxml", "ntriples"])
def test_owlready2_loads_the_export_with_its_classes_properties_and_individuals(kb: KnowledgeBase, tmp_path: Path, fmt: str) -> None:
    _map(kb)
    path = tmp_path / f"anto.{'owl' if fmt == 'rdfxml' else 'nt'}"
    path.write_bytes(export_map(kb, "anto", fmt))
    world = owlready2.World()
    ontology = world.get_ontology(path.as_uri()).load()
    assert ontology.base_iri == ontology_iri(MapIris.of("anto")) + "#"
    bottle_class = world["https://w3id.org/vimantic/ontology#Bottle"]
    (bottle,) = bottle_class.instances()
    assert bottle.iri == "https://w3id.org/vimantic/map/anto/object/1" and bottle.x == pytest.approx(2.0)
    assert world["https://w3id.org/vimantic/ontology#Kitchen"] in set(world.classes())
    assert len(list(ontology.individuals())) >= 10  # rooms, door, robot, frames, detections, objects: declared
    assert world["https://w3id.org/vimantic/ontology#locatedIn"] in set(ontology.object_properties())


def test_import_renames_the_map_when_asked_for_another_name(kb: KnowledgeBase) -> None:
    _map(kb)
    import_map(kb, "copy", export_map(kb, "anto", "turtle"), "turtle").result(30)
    original = {s.replace("/map/anto", "/map/copy") for s in map_statements(kb, "anto")}
    renamed = map_statements(kb, "copy")
    label = '<https://w3id.org/vimantic/map/copy> <http://www.w3.org/2000/01/rdf-schema#label> "copy"'
    assert label in renamed and renamed - {label} == original - {label.replace('"copy"', '"anto"')}


def test_import_refuses_an_existing_map_unless_replacing_and_bad_files(kb: KnowledgeBase) -> None:
    _map(kb)
    data = export_map(kb, "anto", "turtle")
    with pytest.raises(Conflict, match="exists"):
        import_map(kb, "anto", data, "turtle").result(30)
    assert import_map(kb, "anto", data, "turtle", replace=True).result(30).replaced is True
    with pytest.raises(InvalidInput, match="not valid turtle"):
        import_map(kb, "other", b"<not turtle", "turtle")
    with pytest.raises(InvalidInput, match="exactly one map"):
        import_map(kb, "other", b"<http://example.org/a> <http://example.org/b> <http://example.org/c> .", "ntriples")
    with pytest.raises(InvalidInput, match="format must be one of"):
        import_map(kb, "other", data, "yaml")
    with pytest.raises(NotFound):
        export_map(kb, "ghost", "turtle")
