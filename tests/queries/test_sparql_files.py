"""Each `.rq` of the task queries on a small fixture graph, with the rows expected."""

from __future__ import annotations

from pyoxigraph import NamedNode

from kb import ntriples as nt
from kb.iris import MapIris
from kb.vocabulary import VM
from tests.queries.houses import House
from vimantic.service import Service

PLAN = {
    "rooms": [
        {"id": "k", "polygon": [[0, 0], [3, 0], [3, 3], [0, 3]], "category": "kitchen"},
        {"id": "m", "polygon": [[3, 0], [6, 0], [6, 3], [3, 3]], "category": "master room"},
        {"id": "u", "polygon": [[6, 0], [9, 0], [9, 3], [6, 3]]},
        {"id": "c", "polygon": [[9, 0], [12, 0], [12, 3], [9, 3]]},
    ],
    "doors": [],
}


def test_room_categories_rq_gives_asserted_inferred_and_scored_rows(service: Service) -> None:
    house = House(service, "q", PLAN)
    iris = MapIris.of("q")
    house.insert_scores("u", {"Bathroom": 0.75})
    house.write(iris.inferred, [nt.triple(nt.iri(iris.room("c")), nt.iri(VM + "inferredCategory"), nt.iri(VM + "Corridor"))])
    rows = service.kb.select_named("queries", "room_categories", {"graph": NamedNode(iris.graph), "inferred": NamedNode(iris.inferred)})
    got = {(r["label"], r["category"] and r["category"].rsplit("#")[-1], r["source"], r["probability"]) for r in rows}
    assert got == {
        ("k", "Kitchen", "asserted", 1.0),
        ("m", "MasterRoom", "asserted", 1.0),
        ("u", "Bathroom", "score", 0.75),
        ("c", "Corridor", "inferred", 1.0),
    }


def test_prior_rqs_take_the_largest_likelihood_per_pair(service: Service) -> None:
    house = House(service, "q", PLAN)
    house.insert_priors([("room", "Bottle", "Kitchen", 0.9), ("room", "Bottle", "Kitchen", 0.1), ("surface", "Bottle", "Sink", 0.99)])
    rooms = service.kb.select_named("queries", "room_priors", {"class": NamedNode(VM + "Bottle")})
    assert rooms[0]["category"] == VM + "Kitchen" and rooms[0]["likelihood"] == 0.9  # sorted by likelihood, the max wins
    surfaces = service.kb.select_named("queries", "surface_priors", {"class": NamedNode(VM + "Bottle")})
    assert surfaces[0] == {"class": VM + "Bottle", "surface": VM + "Sink", "likelihood": 0.99}


def test_robots_rq_gives_pose_battery_and_workload_when_known(service: Service) -> None:
    house = House(service, "q", PLAN)
    house.robot("r1", 1.0, 2.0, 0.5)
    house.robot("r2", 4.0, 1.0)
    iris = MapIris.of("q")
    house.write(iris.graph, [nt.triple(nt.iri(iris.robot("r2")), nt.iri(VM + "battery"), nt.double(0.4)),
                             nt.triple(nt.iri(iris.robot("r2")), nt.iri(VM + "workload"), nt.integer(3))])
    rows = service.kb.select_named("queries", "robots", {"graph": NamedNode(iris.graph)})
    assert [(r["name"], r["x"], r["y"], r["yaw"], r["battery"], r["workload"]) for r in rows] == [
        ("r1", 1.0, 2.0, 0.5, None, None),
        ("r2", 4.0, 1.0, 0.0, 0.4, 3),
    ]


def test_filtered_detections_rq_leaves_out_fused_and_removed_ones(service: Service) -> None:
    house = House(service, "q", PLAN)
    house.place("cup", 1.0, 1.0, n=2, score=0.5)  # low score: filtered
    house.place("bottle", 2.0, 1.0, n=2, score=0.9)  # fused
    house.place("bowl", 4.0, 1.0, n=2, score=0.9)
    service.ingestion.delete_object("q", 2).result()  # the bowl's detections become "removed"
    rows = service.kb.select_named("queries", "filtered_detections", {"graph": NamedNode(MapIris.of("q").graph)})
    assert sorted((r["label"], r["reason"]) for r in rows) == [("cup", "low-score"), ("cup", "low-score")]
