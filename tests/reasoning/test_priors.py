"""`ontologies/priors.ttl`: every object class has room priors summing to 1, with a rationale; surfaces likewise."""

from __future__ import annotations

from collections import defaultdict

from kb import KnowledgeBase
from kb import vocabulary as v
from kb.ontology import load_ancestors, load_vocabulary
from reasoning import load_priors

VM = v.VM


def test_every_object_class_has_room_priors_that_sum_to_one_with_a_rationale(kb: KnowledgeBase) -> None:
    priors = load_priors(kb)
    classes = set(load_vocabulary(kb, v.OBJECT).preferred)
    assert len(classes) >= 45
    assert classes <= set(priors.room), sorted(classes - set(priors.room))
    rooms = set(load_vocabulary(kb, v.ROOM).preferred)
    for cls in classes:
        likelihoods = priors.room[cls]
        assert abs(sum(likelihoods.values()) - 1.0) < 1e-9, cls
        assert set(likelihoods) <= rooms - {v.ROOM}
        assert all((cls, c) in priors.rationale for c in likelihoods)


def test_small_objects_have_surface_priors_on_furniture_that_sum_to_one(kb: KnowledgeBase) -> None:
    rows = kb.select(
        """PREFIX vm: <https://w3id.org/vimantic/ontology#> PREFIX rdfs: <http://www.w3.org/2000/01/rdf-schema#>
        SELECT ?class ?surface ?l ?why WHERE { GRAPH <https://w3id.org/vimantic/ontology> {
          ?p a vm:SurfacePrior ; vm:objectClass ?class ; vm:surfaceClass ?surface ; vm:likelihood ?l ; rdfs:comment ?why } }"""
    )
    totals: dict[str, float] = defaultdict(float)
    ancestors = load_ancestors(kb)
    for row in rows:
        totals[row["class"]] += row["l"]
        assert VM + "Furniture" in ancestors[row["surface"]]
    assert all(abs(t - 1.0) < 1e-9 for t in totals.values())
    small = {c for c, a in ancestors.items() if (VM + "CommonObject" in a or VM + "Food" in a) and c not in (VM + "CommonObject", VM + "Food")}
    assert small <= set(totals), sorted(small - set(totals))


def test_the_prior_vocabulary_is_declared_with_labels_and_comments(kb: KnowledgeBase) -> None:
    for name in ("RoomPrior", "SurfacePrior", "objectClass", "roomCategory", "surfaceClass", "likelihood"):
        assert kb.ask(
            """PREFIX rdfs: <http://www.w3.org/2000/01/rdf-schema#>
            ASK { GRAPH <https://w3id.org/vimantic/ontology> { ?term rdfs:label ?l ; rdfs:comment ?c } }""",
            {"term": __import__("pyoxigraph").NamedNode(VM + name)},
        ), name
