"""Each OWL 2 RL rule family of the fast path, on a tiny ontology: what it derives, that owlrl derives the same, and
that retracting the premise withdraws the conclusion (DRed)."""

from __future__ import annotations

import pytest

from reasoning.engine import Materialization
from reasoning.reference import owlrl_entailments
from reasoning.schema import UnsupportedOntology
from reasoning.tbox import close_tbox
from reasoning.upstream import parse_ontology

PREFIXES = """@prefix : <urn:x:> . @prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> . @prefix xsd: <http://www.w3.org/2001/XMLSchema#> .
"""
T = "<http://www.w3.org/1999/02/22-rdf-syntax-ns#type>"


def x(name: str) -> str:
    return f"<urn:x:{name}>"


def closure(ontology: str, abox: list[tuple[str, str, str]]) -> tuple[Materialization, set]:
    tbox = close_tbox(parse_ontology((PREFIXES + ontology).encode()))
    m = Materialization(tbox.schema, tbox.closure)
    m.track()
    added, _ = m.update(asserted_in=abox)
    expected, errors = owlrl_entailments(tbox, abox)
    assert m.output() == expected, (sorted(m.output() - expected), sorted(expected - m.output()))
    assert added == expected
    return m, expected


CASES = [
    # (rule family, ontology, A-box, a conclusion, the premise whose retraction withdraws it)
    ("cax-sco", ":Cup rdfs:subClassOf :Vessel . :Vessel rdfs:subClassOf :Thing .",
     [(x("c"), T, x("Cup"))], (x("c"), T, x("Thing")), (x("c"), T, x("Cup"))),
    ("cax-eqc", ":Cup owl:equivalentClass :Mug .",
     [(x("c"), T, x("Mug"))], (x("c"), T, x("Cup")), (x("c"), T, x("Mug"))),
    ("prp-dom", ":holds rdfs:domain :Hand .",
     [(x("h"), x("holds"), x("c"))], (x("h"), T, x("Hand")), (x("h"), x("holds"), x("c"))),
    ("prp-rng", ":holds rdfs:range :Held .",
     [(x("h"), x("holds"), x("c"))], (x("c"), T, x("Held")), (x("h"), x("holds"), x("c"))),
    ("prp-rng on data", ":weight rdfs:range xsd:double ; a owl:DatatypeProperty . :Heavy rdfs:subClassOf :Thing .",
     [(x("c"), x("weight"), '"2"^^<http://www.w3.org/2001/XMLSchema#double>'), (x("c"), T, x("Heavy"))],
     (x("c"), T, x("Thing")), (x("c"), T, x("Heavy"))),
    ("prp-spo1", ":holds rdfs:subPropertyOf :touches .",
     [(x("h"), x("holds"), x("c"))], (x("h"), x("touches"), x("c")), (x("h"), x("holds"), x("c"))),
    ("prp-eqp", ":holds owl:equivalentProperty :grips .",
     [(x("h"), x("grips"), x("c"))], (x("h"), x("holds"), x("c")), (x("h"), x("grips"), x("c"))),
    ("prp-inv", ":in owl:inverseOf :contains .",
     [(x("c"), x("in"), x("room"))], (x("room"), x("contains"), x("c")), (x("c"), x("in"), x("room"))),
    ("prp-symp", ":next a owl:SymmetricProperty .",
     [(x("a"), x("next"), x("b"))], (x("b"), x("next"), x("a")), (x("a"), x("next"), x("b"))),
    ("prp-trp", ":within a owl:TransitiveProperty .",
     [(x("a"), x("within"), x("b")), (x("b"), x("within"), x("c")), (x("c"), x("within"), x("d"))],
     (x("a"), x("within"), x("d")), (x("b"), x("within"), x("c"))),
    ("prp-spo2", ":by owl:propertyChainAxiom ( :inFrame :by ) .",
     [(x("d"), x("inFrame"), x("f")), (x("f"), x("by"), x("robot"))], (x("d"), x("by"), x("robot")), (x("f"), x("by"), x("robot"))),
    ("cls-svf1", ":Bath owl:equivalentClass [ a owl:Restriction ; owl:onProperty :contains ; owl:someValuesFrom :Toilet ] .",
     [(x("room"), x("contains"), x("t")), (x("t"), T, x("Toilet"))], (x("room"), T, x("Bath")), (x("t"), T, x("Toilet"))),
    ("cls-svf2", ":Full owl:equivalentClass [ a owl:Restriction ; owl:onProperty :contains ; owl:someValuesFrom owl:Thing ] .",
     [(x("room"), x("contains"), x("t"))], (x("room"), T, x("Full")), (x("room"), x("contains"), x("t"))),
    ("cls-int1", ":Both owl:equivalentClass [ owl:intersectionOf ( :A :B ) ] .",
     [(x("o"), T, x("A")), (x("o"), T, x("B"))], (x("o"), T, x("Both")), (x("o"), T, x("B"))),
    ("cls-uni", ":Either owl:equivalentClass [ owl:unionOf ( :A :B ) ] .",
     [(x("o"), T, x("B"))], (x("o"), T, x("Either")), (x("o"), T, x("B"))),
    ("cls-hv1", ":Red owl:equivalentClass [ a owl:Restriction ; owl:onProperty :colour ; owl:hasValue :red ] .",
     [(x("o"), T, x("Red"))], (x("o"), x("colour"), x("red")), (x("o"), T, x("Red"))),
    ("cls-hv2", ":Red owl:equivalentClass [ a owl:Restriction ; owl:onProperty :colour ; owl:hasValue :red ] .",
     [(x("o"), x("colour"), x("red"))], (x("o"), T, x("Red")), (x("o"), x("colour"), x("red"))),
    ("cls-avf", ":Kitchen rdfs:subClassOf [ a owl:Restriction ; owl:onProperty :contains ; owl:allValuesFrom :KitchenThing ] .",
     [(x("k"), T, x("Kitchen")), (x("k"), x("contains"), x("pan"))], (x("pan"), T, x("KitchenThing")), (x("k"), T, x("Kitchen"))),
]


@pytest.mark.parametrize(("rule", "ontology", "abox", "conclusion", "premise"), CASES, ids=[c[0] for c in CASES])
def test_each_rule_family_derives_what_owlrl_derives_and_retracts_it(rule, ontology, abox, conclusion, premise) -> None:
    m, expected = closure(ontology, abox)
    assert conclusion in expected, rule
    _, removed = m.update(asserted_out=[premise])
    assert conclusion in removed
    assert conclusion not in m.output()
    added, _ = m.update(asserted_in=[premise])
    assert conclusion in added and conclusion in m.output()


def test_a_conclusion_with_two_derivations_survives_losing_one() -> None:
    m, _ = closure(":holds rdfs:domain :Hand . :grips rdfs:domain :Hand .", [(x("h"), x("holds"), x("c")), (x("h"), x("grips"), x("c"))])
    _, removed = m.update(asserted_out=[(x("h"), x("holds"), x("c"))])
    assert (x("h"), T, x("Hand")) not in removed
    assert (x("h"), T, x("Hand")) in m.output()


def test_an_asserted_statement_is_never_output_even_when_entailed() -> None:
    m, _ = closure(":Cup rdfs:subClassOf :Vessel .", [(x("c"), T, x("Cup")), (x("c"), T, x("Vessel"))])
    assert (x("c"), T, x("Vessel")) not in m.output()
    added, _ = m.update(asserted_out=[(x("c"), T, x("Vessel"))])
    assert (x("c"), T, x("Vessel")) in added  # no longer asserted, still entailed: now an inferred statement


def test_statements_with_literal_subjects_or_blank_nodes_are_left_out() -> None:
    m, expected = closure(
        ":w owl:inverseOf :weightOf . :Heavy owl:equivalentClass [ a owl:Restriction ; owl:onProperty :w ; owl:someValuesFrom owl:Thing ] .",
        [(x("c"), x("w"), '"2"')],
    )
    assert all(t[0].startswith("<") and not t[2].startswith("_:") for t in m.output())
    assert (x("c"), T, x("Heavy")) in expected


def test_cardinality_axioms_that_derive_equality_are_refused() -> None:
    with pytest.raises(UnsupportedOntology, match="maxCardinality"):
        close_tbox(parse_ontology((PREFIXES + ":One rdfs:subClassOf [ a owl:Restriction ; owl:onProperty :p ; owl:maxCardinality 1 ] .").encode()))
