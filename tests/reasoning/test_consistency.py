"""Consistency: disjointness and functional properties are checked, and an inconsistency is a report naming resources."""

from __future__ import annotations

from kb import ntriples as nt
from kb import vocabulary as v
from kb.changes import ChangeSet
from reasoning import reason_map, room_categories
from reasoning.reference import owlrl_entailments
from reasoning.terms import graph_triples
from tests.reasoning.builders import new_map, see
from vimantic.service import Service


def test_a_room_with_a_confirmed_toilet_and_bed_is_reported_inconsistent(service: Service) -> None:
    iris = new_map(service)
    seq = see(service, "home", "bed", 3, start_seq=1)
    see(service, "home", "toilet-in-bed", 3, start_seq=seq)
    reasoning = reason_map(service.kb, "home")
    assert not reasoning.report.consistent
    (issue,) = [i for i in reasoning.report.issues if i.rule == "cax-dw"]
    assert issue.resources == (iris.room("bed"),)
    assert set(issue.terms) == {v.VM + "Bathroom", v.VM + "Bedroom"}
    rooms = {r.id: r for r in room_categories(service.kb, "home", reasoning=reasoning)}
    assert rooms["bed"].issues and not rooms["bath"].issues
    # owlrl, the reference, finds the same clash.
    _, errors = owlrl_entailments(reasoning.tbox, [*graph_triples(service.kb.store, iris.graph), *reasoning.materialised])
    assert any("Disjoint classes" in e and iris.room("bed") in e for e in errors)


def test_a_consistent_map_has_an_empty_report(service: Service) -> None:
    new_map(service)
    see(service, "home", "toilet", 3, start_seq=1)
    assert reason_map(service.kb, "home").report.consistent


def test_an_object_located_in_two_rooms_breaks_a_functional_property(service: Service) -> None:
    iris = new_map(service)
    see(service, "home", "toilet", 3, start_seq=1)

    def raw(changes: ChangeSet) -> None:
        changes.insert(iris.graph, [nt.triple(nt.iri(iris.object(1)), nt.iri(v.LOCATED_IN), nt.iri(iris.room("bed")))])

    service.kb.writer.submit(raw).result()
    report = reason_map(service.kb, "home").report
    functional = [i for i in report.issues if i.rule == "prp-fp"]
    assert [i.resources for i in functional] == [(iris.object(1),)]
    assert functional[0].terms == (v.LOCATED_IN,)
    assert report.about(iris.object(1)) == functional + [i for i in report.issues if i not in functional and iris.object(1) in i.resources]
