"""Label fusion: one distribution over classes per object, a confusion model written as data, the argmax as class."""

from __future__ import annotations

import math

import pytest

from ingest import Ingestion
from ingest.fusion import ConfusionModel, FusionContext, LabelBelief
from kb import KnowledgeBase
from kb.ontology import load_vocabulary
from kb import vocabulary as v
from tests.ingest.fusion.builders import Robots, local, objects, shown, thing

CHAIR, COUCH, BENCH, CUP = (v.VM + name for name in ("Chair", "Couch", "Bench", "Cup"))


def test_a_confusable_pair_at_one_place_fuses_into_one_object_of_the_right_class(kb: KnowledgeBase) -> None:
    robots = Robots(Ingestion(kb))
    chair = [thing("chair", 2.0, score=0.9, scores={"chair": 0.9, "couch": 0.05}) for _ in range(6)]
    couch = [thing("couch", 2.02, score=0.65, scores={"couch": 0.65, "chair": 0.25}) for _ in range(3)]
    robots.send(*(robots.look(d) for d in [*chair[:3], couch[0], *chair[3:], *couch[1:]]))
    (obj,) = objects(kb)
    assert local(obj.class_iri) == "Chair" and obj.detections == 9 and obj.shown
    assert obj.score == pytest.approx(obj.categories[CHAIR]) and obj.score > 0.95  # the confidence is the posterior
    assert set(obj.categories) <= {CHAIR, COUCH} and sum(obj.categories.values()) <= 1.0


def test_the_paper_mode_makes_two_objects_of_the_same_detections(kb: KnowledgeBase) -> None:
    robots = Robots(Ingestion(kb), mode="paper", min_score=0.6)
    dets = [thing("chair", 1.5, score=0.9)] * 3 + [thing("couch", 1.52, score=0.65)] * 3
    robots.send(*(robots.look(d) for d in dets))
    assert sorted(local(o.class_iri) for o in objects(kb)) == ["Chair", "Couch"]
    assert all(o.existence is None and o.categories is None for o in objects(kb))


def test_the_majority_of_well_scored_detections_wins_over_more_frequent_weak_confusions(kb: KnowledgeBase) -> None:
    # Seen from behind, the chair is called a couch more often than a chair, but with low scores that rank the chair
    # second: the confusion model (chairs are often called couches) and the scores keep it a chair.
    robots = Robots(Ingestion(kb))
    dets = [thing("couch", 2.0, score=0.62, scores={"couch": 0.62, "chair": 0.3})] * 5 + [thing("chair", 2.0, score=0.9)] * 3
    robots.send(*(robots.look(d) for d in dets))
    (obj,) = objects(kb)
    assert local(obj.class_iri) == "Chair"


def test_unrelated_classes_at_one_place_stay_two_objects(kb: KnowledgeBase) -> None:
    robots = Robots(Ingestion(kb))
    robots.send(*(robots.look(thing("chair", 2.0), thing("bottle", 2.0, z=0.5, size=(0.08, 0.08, 0.25))) for _ in range(3)))
    assert sorted(local(o.class_iri) for o in shown(kb)) == ["Bottle", "Chair"]


def test_the_confusion_model_is_read_from_the_tbox(kb: KnowledgeBase) -> None:
    model = FusionContext.load(kb, load_vocabulary(kb, v.OBJECT)).confusions
    assert model.likelihood(CHAIR, COUCH) == pytest.approx(0.04)  # ontologies/confusions.ttl
    assert model.likelihood(CHAIR, CUP) == model.floor  # not listed
    assert COUCH in model.related[CHAIR] and CHAIR in model.related[COUCH]
    rows = [sum(model.likelihood(true, label) for label in model.classes) for true in (CHAIR, CUP)]
    assert rows == pytest.approx([1.0, 1.0])  # each class's row of the confusion matrix is a distribution


def test_the_sparse_belief_equals_the_full_posterior() -> None:
    classes = [CHAIR, COUCH, BENCH, CUP, v.VM + "Bed"]
    model = ConfusionModel(classes, [(CHAIR, COUCH, 0.1), (COUCH, CHAIR, 0.1), (BENCH, CHAIR, 0.05)], floor=0.01)
    detections = [([(CHAIR, 0.8)], 0.2), ([(COUCH, 0.5), (CHAIR, 0.3)], 0.2), ([(CUP, 0.6)], 0.4), ([(CHAIR, 0.9)], 0.1)]
    belief = LabelBelief()
    for evidence, remainder in detections:
        belief.update(model, evidence, remainder, temper=1.0)
    full = {c: sum(math.log(model.evidence_likelihood(c, e, r)) for e, r in detections) for c in classes}
    z = sum(math.exp(w) for w in full.values())
    got = dict(belief.posterior(model))
    for c in classes:
        assert got.get(c, (1.0 - sum(got.values())) / (len(classes) - len(got))) == pytest.approx(math.exp(full[c]) / z)
