"""The statements the reasoner adds to a map from its data before OWL runs: confirmed objects and room scores.

- `?object a vm:ConfirmedObject` for objects with at least γ detections and a mean score of at least the map's
  threshold (OWL 2 RL has no datatype facets to say it);
- per room and category, `?score a vm:CategoryScore ; vm:room ?room ; vm:category ?category ; vm:probability ?p`
  with minted IRIs `<…/room/{id}/score/{Category}>`, and `?room vm:inferredCategory ?category` for the best one once
  it passes the threshold (the T-box's hasValue restrictions then type the room, `cls-hv2`).
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache

from kb import ntriples as nt
from kb import vocabulary as v
from kb.iris import encode
from reasoning.evidence import MapEvidence
from reasoning.model import THRESHOLD, Posterior
from reasoning.terms import Triple3, canonical

CONFIRMED_OBJECT = v.VM + "ConfirmedObject"
CATEGORY_SCORE = v.VM + "CategoryScore"
ROOM_P = v.VM + "room"
CATEGORY_P = v.VM + "category"
PROBABILITY_P = v.VM + "probability"
INFERRED_CATEGORY = v.VM + "inferredCategory"
PRECISION = 4
"""Decimals kept of a probability, so that the inferred graph does not churn on noise."""


def score_iri(room_iri: str, category: str) -> str:
    """The minted IRI of a room's score for one category: `<room>/score/<local name>`."""
    return f"{room_iri}/score/{encode(category.rsplit('#', 1)[-1].rsplit('/', 1)[-1])}"


@lru_cache(maxsize=20_000)
def _probability(p: float) -> str:
    """A probability as the store serialises it (Oxigraph keeps the value, not the lexical form)."""
    return canonical([nt.triple("<urn:x:s>", "<urn:x:p>", nt.double(p))])[0][2]


def materialised_statements(
    evidence: MapEvidence, posteriors: Mapping[str, Posterior], threshold: float = THRESHOLD
) -> list[Triple3]:
    """The materialised statements of a map, in the store's serialisation (terms built by `kb.ntriples`)."""
    t = nt.iri(v.TYPE)
    statements = [(nt.iri(o.iri), t, nt.iri(CONFIRMED_OBJECT)) for o in evidence.objects if o.confirmed]
    score_type, room_p, category_p, probability_p = (nt.iri(x) for x in (CATEGORY_SCORE, ROOM_P, CATEGORY_P, PROBABILITY_P))
    for room in evidence.rooms:
        result = posteriors.get(room.id)
        if result is None:
            continue
        room_node = nt.iri(room.iri)
        for category, p in result.distribution:
            node = nt.iri(score_iri(room.iri, category))
            statements += [
                (node, t, score_type),
                (node, room_p, room_node),
                (node, category_p, nt.iri(category)),
                (node, probability_p, _probability(round(p, PRECISION))),
            ]
        inferred = result.inferred(threshold)
        if inferred is not None:
            statements.append((room_node, nt.iri(INFERRED_CATEGORY), nt.iri(inferred)))
    return statements
