"""The original ViMantic ontology loads despite its quirks, aligns with vimantic's, and gives usable priors."""

from __future__ import annotations

import pytest
from pyoxigraph import RdfFormat, parse

from kb import vocabulary as v
from kb.errors import InvalidInput
from reasoning import close_tbox, reason_map, room_categories
from reasoning.tbox import store_tbox
from reasoning.upstream import load_ontology, parse_ontology, read_ontology_file
from tests.conftest import upstream_file
from tests.reasoning.builders import new_map, see
from vimantic.service import Service

MAPIR = "http://mapir.isa.uma.es/"
VM = v.VM


def test_the_upstream_file_needs_its_quirks_handled_and_then_loads() -> None:
    data = upstream_file("SemanticMap.owl").read_bytes()
    assert data.startswith(b"\xef\xbb\xbf") and b'rdf:nodeID="bnode:' in data
    with pytest.raises(SyntaxError):
        list(parse(data[3:], format=RdfFormat.RDF_XML))
    triples = parse_ontology(data, "SemanticMap.owl")
    assert len(triples) == 539
    assert (f"<{MAPIR}Toilet>", f"<{v.RDFS}subClassOf>", f"<{MAPIR}Furniture>") in triples


def test_its_classes_align_with_vimantics() -> None:
    extra = read_ontology_file(upstream_file("SemanticMap.owl"))
    assert extra.upstream
    from kb import KnowledgeBase

    kb = KnowledgeBase.open(None)
    try:
        tbox = close_tbox([*store_tbox(kb), *extra.triples])
    finally:
        kb.close()
    sup = tbox.schema.sup
    for upstream, ours in [("Toilet", "Toilet"), ("Dining_Table", "DiningTable"), ("Tvmonitor", "Tv"), ("Couch", "Couch"), ("Sofa", "Couch"), ("Living_Room", "LivingRoom")]:
        assert f"<{VM}{ours}>" in sup[f"<{MAPIR}{upstream}>"] and f"<{MAPIR}{upstream}>" in sup[f"<{VM}{ours}>"]
    assert f"<{VM}Furniture>" in sup[f"<{MAPIR}Toilet>"]


def test_its_isin_restrictions_become_priors() -> None:
    priors = read_ontology_file(upstream_file("SemanticMap.owl")).priors
    assert priors is not None
    assert priors.room[VM + "Toilet"] == {VM + "Bathroom": 1.0}
    assert priors.room[VM + "Bottle"] == {VM + "Bathroom": 0.5, VM + "Kitchen": 0.5}
    assert set(priors.categories) <= {VM + c for c in ("Bathroom", "Bedroom", "Kitchen", "LivingRoom", "Corridor", "DressingRoom")}
    assert all(abs(sum(ls.values()) - 1.0) < 1e-9 for ls in priors.room.values())


def test_a_map_reasoned_with_the_upstream_ontology_is_categorised_with_its_priors(service: Service) -> None:
    iris = new_map(service)
    see(service, "home", "toilet", 3, start_seq=1)
    extra = read_ontology_file(upstream_file("SemanticMap.owl"))
    tbox = close_tbox([*store_tbox(service.kb), *extra.triples])
    reasoning = reason_map(service.kb, "home", tbox=tbox, priors=extra.priors)
    out = reasoning.output()
    assert (f"<{iris.object(1)}>", f"<{v.TYPE}>", f"<{MAPIR}Toilet>") in out
    assert (f"<{iris.object(1)}>", f"<{MAPIR}isIn>", f"<{iris.room('bath')}>") in out
    bath = {r.id: r for r in room_categories(service.kb, "home", reasoning=reasoning)}["bath"]
    assert bath.crisp == (VM + "Bathroom",) and bath.best.class_iri == VM + "Bathroom"
    assert {c.class_iri for c in bath.distribution} == set(extra.priors.categories)


def test_a_document_that_is_not_rdf_is_refused() -> None:
    with pytest.raises(InvalidInput, match="not an RDF/XML or Turtle"):
        load_ontology(b"<?xml version='1.0'?><rdf:RDF xmlns:rdf='http://www.w3.org/1999/02/22-rdf-syntax-ns#'><oops", "broken.owl")
    with pytest.raises(InvalidInput):
        load_ontology(b"this is { not turtle", "broken.ttl")
