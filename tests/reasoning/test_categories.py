"""Room categories: crisp (OWL over confirmed objects), probabilistic (vimantic's model and ViMantic's), explained."""

from __future__ import annotations

import json
import math

import pytest

from ingest import LayoutIn
from ingest.parse import parse_body
from kb import vocabulary as v
from kb.ontology import load_vocabulary
from reasoning import reason_map, room_categories
from reasoning.evidence import ObjectEvidence, RoomEvidence
from reasoning.model import posterior
from reasoning.priors import Priors
from tests.reasoning.builders import new_map, see
from vimantic.service import Service
from vimantic.simulator import generate

VM = v.VM


def test_a_confirmed_toilet_gives_a_crisp_bathroom_explained_by_it(service: Service) -> None:
    new_map(service)
    see(service, "home", "toilet", 3, start_seq=1)
    rooms = {r.id: r for r in room_categories(service.kb, "home", reasoning=reason_map(service.kb, "home"))}
    bath = rooms["bath"]
    assert bath.crisp == (VM + "Bathroom",)
    assert bath.category == VM + "Bathroom" and bath.is_a(VM + "Bathroom")
    (reason,) = bath.crisp_reasons
    assert reason.via == (VM + "ContainsConfirmedToilet",)
    assert [(o.category, o.detections, o.confirmed) for o in reason.objects] == [("toilet", 3, True)]
    assert bath.best is not None and bath.best.class_iri == VM + "Bathroom"
    assert bath.probable_reasons[0].objects[0].category == "toilet"
    assert math.isclose(sum(c.probability for c in bath.distribution), 1.0, abs_tol=1e-3)
    assert rooms["bed"].crisp == () and rooms["bed"].category is None


def test_the_stored_inferred_graph_and_an_in_memory_reasoning_agree(service: Service) -> None:
    from reasoning import replace_inferred

    new_map(service)
    seq = see(service, "home", "toilet", 3, start_seq=1)
    see(service, "home", "bed", 3, start_seq=seq)
    reasoning = reason_map(service.kb, "home")
    replace_inferred(service.kb, "home", reasoning.output()).result()
    stored = room_categories(service.kb, "home")
    memory = room_categories(service.kb, "home", reasoning=reasoning)
    assert [(r.id, r.crisp, r.inferred, r.crisp_reasons) for r in stored] == [(r.id, r.crisp, r.inferred, r.crisp_reasons) for r in memory]
    assert {r.id: r.category for r in stored} == {"bath": VM + "Bathroom", "bed": VM + "Bedroom"}


def test_weak_evidence_leaves_a_room_uncategorised() -> None:
    categories = ("urn:Bath", "urn:Bed", "urn:Hall", "urn:Kitchen", "urn:Living", "urn:Corridor")
    priors = Priors({"urn:Toilet": {"urn:Bath": 1.0}, "urn:Clock": {"urn:Bath": 0.5, "urn:Bed": 0.5}}, categories=categories)
    once = RoomEvidence("r", "urn:r", None, (ObjectEvidence(1, "urn:o1", "urn:Toilet", 0.9, 1, False),))
    many = RoomEvidence("r", "urn:r", None, (ObjectEvidence(1, "urn:o1", "urn:Toilet", 0.9, 20, True),))
    assert posterior(once, priors, {}).inferred() is None
    result = posterior(many, priors, {})
    assert result.inferred() == "urn:Bath" and result.best[1] > 0.9
    # Objects of one class are one piece of evidence: three clocks say no more than one well-seen clock.
    clocks = RoomEvidence("r", "urn:r", None, tuple(ObjectEvidence(i, f"urn:o{i}", "urn:Clock", 0.9, 10, True) for i in range(3)))
    assert posterior(clocks, priors, {}).best[1] < 0.5


def test_vimantics_model_follows_the_papers_formula() -> None:
    priors = Priors({"urn:Toilet": {"urn:Bath": 1.0}, "urn:Sink": {"urn:Bath": 0.5, "urn:Kitchen": 0.5}},
                    categories=("urn:Bath", "urn:Bed", "urn:Kitchen", "urn:Hall"))
    room = RoomEvidence("r", "urn:r", None, (ObjectEvidence(1, "urn:o1", "urn:Toilet", 0.9, 5, True), ObjectEvidence(2, "urn:o2", "urn:Sink", 0.9, 5, True)))
    result = dict(posterior(room, priors, {}, "paper").distribution)
    # P(toilet | k) = 0.9 for Bath, 0.1/3 elsewhere; P(sink | k) = 0.9/2 for Bath and Kitchen, 0.1/2 elsewhere.
    raw = {"urn:Bath": 0.9 * 0.45, "urn:Kitchen": (0.1 / 3) * 0.45, "urn:Bed": (0.1 / 3) * 0.05, "urn:Hall": (0.1 / 3) * 0.05}
    total = sum(raw.values())
    assert all(math.isclose(result[k], raw[k] / total) for k in raw)
    # Objects not shown in the map (fewer than γ detections) are not among its top five.
    unseen = RoomEvidence("r", "urn:r", None, (ObjectEvidence(1, "urn:o1", "urn:Toilet", 0.9, 1, False),))
    assert dict(posterior(unseen, priors, {}, "paper").distribution)["urn:Bath"] == pytest.approx(0.25)


def test_an_unknown_model_is_refused(service: Service) -> None:
    new_map(service)
    with pytest.raises(ValueError, match="bayes"):
        room_categories(service.kb, "home", model="astrology")  # type: ignore[arg-type]


def test_categories_of_a_simulated_house_match_its_room_types_mostly(service: Service) -> None:
    simulation = generate(0, house="small")
    map_id = simulation.layout["map"]
    service.ingestion.put_map(map_id, LayoutIn.model_validate(simulation.layout)).result()
    parsed, rejected = parse_body("\n".join(json.dumps(m) for m in simulation.messages).encode())
    service.ingestion.ingest(map_id, parsed, rejected=rejected, partial=True).result()
    names = load_vocabulary(service.kb, v.ROOM)
    truth = {r["id"]: names.resolve(r["category"]) for r in simulation.ground_truth["rooms"]}
    reasoning = reason_map(service.kb, map_id)
    bayes = room_categories(service.kb, map_id, reasoning=reasoning)
    paper = room_categories(service.kb, map_id, reasoning=reasoning, model="paper")
    crisp = [r for r in bayes if r.crisp]
    assert crisp and sum(truth[r.id] in r.crisp for r in crisp) >= 0.75 * len(crisp)
    assert sum(r.best is not None and r.best.class_iri == truth[r.id] for r in bayes) >= 0.6 * len(bayes)
    assert all(r.best is not None for r in paper)
