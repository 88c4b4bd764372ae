"""Hand-built houses with exact answers, and a way to put objects and robots in them through real ingestion."""

from __future__ import annotations

import itertools
import json
from typing import Any

from ingest import parse_body
from kb import ntriples as nt
from kb.iris import MapIris
from kb.vocabulary import ONTOLOGY_IRI, VM
from tests.helpers import detection, layout, localization
from vimantic.service import Service

# Two rooms side by side with a wall at x = 4 and one door near the top (4, 5.5).
#   west (0..4 × 0..6)   |   east (4..8 × 0..6)
# A bottle in `east` at (4.6, 0.5) is 1.1 m from (3.5, 0.5) in `west` by straight line, but the path goes
# through the door: |(3.5, 0.5)-(4, 5.5)| + |(4, 5.5)-(4.6, 0.5)| = 5.0249 + 5.0359 = 10.061 m; a bottle in
# `west` at (0.5, 3.5) is 4.243 m away by straight line and by path.
BEHIND_A_WALL: dict[str, Any] = {
    "rooms": [
        {"id": "west", "polygon": [[0, 0], [4, 0], [4, 6], [0, 6]], "category": "kitchen"},
        {"id": "east", "polygon": [[4, 0], [8, 0], [8, 6], [4, 6]], "category": "living room"},
    ],
    "doors": [{"rooms": ["west", "east"], "at": [4, 5.5]}],
}

# Bedrooms and bathrooms along a corridor (x 4..6, y 0..12):
#   bed_a  (0..4 × 0..4)  door (4, 2)        bath_near (6..9 × 0..3)  door (6, 1.5)
#   bed_b  (0..4 × 4..8)  door (4, 6)        bath_far  (6..9 × 9..12) door (6, 10.5)
#   bath_w (0..4 × 9..12) door (4, 10.5): west of the corridor, across from bath_far, no bedroom near it.
# Inner points: bed_a (2, 2), bed_b (2, 6), bath_near (7.5, 1.5), bath_far (7.5, 10.5), bath_w (2, 10.5).
# bath_near to its nearest bedroom bed_a: (7.5,1.5)->(6,1.5)->(4,2)->(2,2) = 1.5 + 2.0616 + 2 = 5.5616 m;
# bath_far to bed_b: (7.5,10.5)->(6,10.5)->(4,6)->(2,6) = 1.5 + 4.9244 + 2 = 8.4244 m;
# bath_w to bed_b: (2,10.5)->(4,10.5)->(4,6)->(2,6) = 2 + 4.5 + 2 = 8.5 m.
BATHS_AND_BEDS: dict[str, Any] = {
    "rooms": [
        {"id": "bed_a", "polygon": [[0, 0], [4, 0], [4, 4], [0, 4]], "category": "bedroom"},
        {"id": "bed_b", "polygon": [[0, 4], [4, 4], [4, 8], [0, 8]], "category": "master room"},
        {"id": "hall", "polygon": [[4, 0], [6, 0], [6, 12], [4, 12]], "category": "corridor"},
        {"id": "bath_near", "polygon": [[6, 0], [9, 0], [9, 3], [6, 3]], "category": "bathroom"},
        {"id": "bath_far", "polygon": [[6, 9], [9, 9], [9, 12], [6, 12]], "category": "bathroom"},
        {"id": "bath_w", "polygon": [[0, 9], [4, 9], [4, 12], [0, 12]]},
    ],
    "doors": [
        {"rooms": ["bed_a", "hall"], "at": [4, 2]},
        {"rooms": ["bed_b", "hall"], "at": [4, 6]},
        {"rooms": ["hall", "bath_near"], "at": [6, 1.5]},
        {"rooms": ["hall", "bath_far"], "at": [6, 10.5]},
        {"rooms": ["bath_w", "hall"], "at": [4, 10.5]},
    ],
}


class House:
    """A map in a service, and ways to fill it."""

    def __init__(self, service: Service, map_id: str, plan: dict[str, Any], settings: dict[str, Any] | None = None) -> None:
        """A new map; in the paper's mode unless `settings` say otherwise, since the task queries' tests check by hand
        the numbers the paper's rules give (γ, P(real) from mean score and count)."""
        self.service, self.map_id = service, map_id
        body = dict(plan, settings={"mode": "paper", **(settings or {})})
        service.ingestion.put_map(map_id, layout(body)).result()
        self._seq = itertools.count(1)

    @classmethod
    def existing(cls, service: Service, map_id: str, first_seq: int = 100_000) -> House:
        """A map already in the store (its robots' sequence numbers continue from `first_seq`)."""
        house = cls.__new__(cls)
        house.service, house.map_id, house._seq = service, map_id, itertools.count(first_seq)
        return house

    def ingest(self, *messages: dict[str, Any]) -> None:
        parsed, rejected = parse_body(json.dumps(list(messages)).encode())
        assert not rejected, rejected
        self.service.ingestion.ingest(self.map_id, parsed).result()

    def place(self, category: str, x: float, y: float, z: float = 0.8, *, size: tuple[float, float, float] = (0.08, 0.08, 0.25),
              n: int = 2, score: float = 0.9, yaw: float = 0.0) -> None:
        """An object made of `n` detections in the map frame (from a robot that never localizes: no range check)."""
        self.ingest(*(
            {"type": "detections", "robot": "mapper", "seq": next(self._seq), "stamp": 1000.0 + i, "frame": "map",
             "detections": [detection(category, x, y, z, score=score, size=size, yaw=yaw)]}
            for i in range(n)
        ))

    def robot(self, name: str, x: float, y: float, yaw: float = 0.0) -> None:
        self.ingest(localization(next(self._seq), x, y, yaw, robot=name))

    def write(self, graph: str, lines: list[str]) -> None:
        self.service.kb.writer.run(lambda changes: changes.insert(graph, lines))

    def insert_priors(self, rows: list[tuple[str, str, str, float]]) -> None:
        """T-box priors (kind 'room' or 'surface', object class, room or surface class, likelihood), as priors.ttl has them."""
        lines = []
        for k, (kind, object_class, other, likelihood) in enumerate(rows):
            node = nt.iri(f"urn:test:prior:{self.map_id}:{k}")
            predicate = "roomCategory" if kind == "room" else "surfaceClass"
            lines += [
                nt.triple(node, nt.iri("http://www.w3.org/1999/02/22-rdf-syntax-ns#type"), nt.iri(VM + ("RoomPrior" if kind == "room" else "SurfacePrior"))),
                nt.triple(node, nt.iri(VM + "objectClass"), nt.iri(VM + object_class)),
                nt.triple(node, nt.iri(VM + predicate), nt.iri(VM + other)),
                nt.triple(node, nt.iri(VM + "likelihood"), nt.double(likelihood)),
            ]
        self.write(ONTOLOGY_IRI, lines)

    def insert_scores(self, room: str, scores: dict[str, float]) -> None:
        """Reasoning's probabilistic result for a room, in the map's inferred graph."""
        iris = MapIris.of(self.map_id)
        lines = []
        for category, p in scores.items():
            node = nt.iri(f"{iris.base}score/{room}/{category}")
            lines += [
                nt.triple(node, nt.iri("http://www.w3.org/1999/02/22-rdf-syntax-ns#type"), nt.iri(VM + "CategoryScore")),
                nt.triple(node, nt.iri(VM + "room"), nt.iri(iris.room(room))),
                nt.triple(node, nt.iri(VM + "category"), nt.iri(VM + category)),
                nt.triple(node, nt.iri(VM + "probability"), nt.double(p)),
            ]
        self.write(iris.inferred, lines)
