"""Probabilistic room models: a posterior over room categories from the objects seen in a room.

Two models, on the same priors:

- `bayes` (vimantic's, the default). Every object is evidence, weighted by how much it is to be trusted:
  w = (1 − (1 − s)^n) · n / (n + κ) for a mean score s and n detections: the chance that some detection was right,
  discounted while there are few (κ = 2: one detection of score 0.9 weighs 0.3, two 0.5, twenty 0.91). The objects of one class are one piece of evidence (two cups say little more about a room than one
  cup), trusted as much as any of them is real: w_c = 1 − Π (1 − w_i). A class c present says "the room is k"
  with P(k | c) from the priors if it is real, and nothing (the prior π) if it is not, so its evidence is the
  mixture w_c·P(k | c) + (1 − w_c)·π(k); classes combine as independent evidence (naive Bayes):
  P(k | objects) ∝ π(k) · Π_c (w_c·P(k | c) + (1 − w_c)·π(k)) / π(k), with π uniform. A phantom seen twice moves
  the posterior little; a toilet seen twenty times settles it.
- `paper` (ViMantic's, Fernandez-Chaves et al. 2021). The room's top five objects shown in the map (n ≥ γ, by
  score) each give P(c | k) = 0.9 / |R_c| for the categories R_c where class c is found (likelihood above zero),
  and 0.1 / (N − |R_c|) for the N − |R_c| others; the posterior is their normalised product.

Each result keeps, per category, the log-likelihood ratio every object contributed, which is the explanation.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

from reasoning.evidence import ObjectEvidence, RoomEvidence
from reasoning.priors import Priors

Model = Literal["bayes", "paper"]
MODELS: tuple[Model, ...] = ("bayes", "paper")
KAPPA = 2.0
"""Detections at which an object's weight is discounted by half (bayes)."""
PAPER_TOP = 5
PAPER_FOUND, PAPER_ELSEWHERE = 0.9, 0.1
THRESHOLD = 0.5
"""The probability the best category needs to become the room's vm:inferredCategory."""


@dataclass(frozen=True)
class Contribution:
    """What the objects of one class said about one category: log P(evidence | k) − log P(evidence | uniform)."""

    class_iri: str
    objects: tuple[ObjectEvidence, ...]
    weight: float
    likelihood: float
    """P(k | class) from the priors (bayes) or P(class | k) (paper)."""
    log_ratio: float


@dataclass(frozen=True)
class Posterior:
    """A room's distribution over categories, most probable first, and each object's contribution to each."""

    model: Model
    distribution: tuple[tuple[str, float], ...]
    contributions: Mapping[str, tuple[Contribution, ...]]

    @property
    def best(self) -> tuple[str, float] | None:
        return self.distribution[0] if self.distribution else None

    def inferred(self, threshold: float = THRESHOLD) -> str | None:
        """The best category when it passes the threshold (and is ahead of the second)."""
        if not self.distribution:
            return None
        category, p = self.distribution[0]
        second = self.distribution[1][1] if len(self.distribution) > 1 else 0.0
        return category if p >= threshold and p > second else None


def posterior(room: RoomEvidence, priors: Priors, ancestors: Mapping[str, frozenset[str]], model: Model = "bayes", *, gamma: int = 2) -> Posterior:
    """The posterior over `priors.categories` for one room.

    Raises:
        ValueError: an unknown model name.
    """
    if model == "bayes":
        return _bayes(room, priors, ancestors)
    if model == "paper":
        return _paper(room, priors, ancestors, gamma)
    raise ValueError(f"expected a room model in {MODELS}, got {model!r}")


def _normalise(categories: tuple[str, ...], log_scores: dict[str, float]) -> tuple[tuple[str, float], ...]:
    top = max(log_scores.values())
    weights = {k: math.exp(log_scores[k] - top) for k in categories}
    total = sum(weights.values())
    return tuple(sorted(((k, weights[k] / total) for k in categories), key=lambda kp: (-kp[1], kp[0])))


def _bayes(room: RoomEvidence, priors: Priors, ancestors: Mapping[str, frozenset[str]]) -> Posterior:
    categories = priors.categories
    prior = 1.0 / len(categories)
    log_scores = {k: math.log(prior) for k in categories}
    contributions: dict[str, list[Contribution]] = {k: [] for k in categories}
    groups: dict[str, list[ObjectEvidence]] = {}
    for obj in room.objects:
        groups.setdefault(obj.class_iri, []).append(obj)
    for class_iri, objects in sorted(groups.items()):
        likelihoods = priors.for_class(class_iri, ancestors)
        if likelihoods is None:
            continue
        doubt = 1.0
        for obj in objects:
            score = max(0.0, min(1.0, obj.score))
            doubt *= 1.0 - (1.0 - (1.0 - score) ** obj.detections) * obj.detections / (obj.detections + KAPPA)
        weight = 1.0 - doubt
        ordered = tuple(sorted(objects, key=lambda o: (-o.detections, o.id)))
        for k in categories:
            p = likelihoods.get(k, 0.0)
            mixed = weight * p + (1.0 - weight) * prior
            if mixed <= 0.0:
                # Many objects of a class (doubt below 1e-16) round w_c to 1; where P(k | c) is 0 the mixture's
                # value is then doubt·π, not 0 (log(0) raised, and live reasoning reloaded the map every job).
                mixed = max(doubt * prior, sys.float_info.min)
            ratio = math.log(mixed / prior)
            log_scores[k] += ratio
            contributions[k].append(Contribution(class_iri, ordered, weight, p, ratio))
    return Posterior("bayes", _normalise(categories, log_scores), _sorted(contributions))


def _paper(room: RoomEvidence, priors: Priors, ancestors: Mapping[str, frozenset[str]], gamma: int) -> Posterior:
    categories = priors.categories
    n = len(categories)
    shown = [o for o in room.objects if o.detections >= gamma and priors.for_class(o.class_iri, ancestors) is not None]
    top = sorted(shown, key=lambda o: (-o.score, -o.detections, o.id))[:PAPER_TOP]
    log_scores = {k: 0.0 for k in categories}
    contributions: dict[str, list[Contribution]] = {k: [] for k in categories}
    for obj in top:
        found = priors.found_in(obj.class_iri, ancestors) & set(categories)
        for k in categories:
            if len(found) == n or not found:
                p = 1.0 / n
            elif k in found:
                p = PAPER_FOUND / len(found)
            else:
                p = PAPER_ELSEWHERE / (n - len(found))
            log_scores[k] += math.log(p)
            contributions[k].append(Contribution(obj.class_iri, (obj,), 1.0, p, math.log(p * n)))
    return Posterior("paper", _normalise(categories, log_scores), _sorted(contributions))


def _sorted(contributions: dict[str, list[Contribution]]) -> dict[str, tuple[Contribution, ...]]:
    return {k: tuple(sorted(cs, key=lambda c: (-c.log_ratio, c.class_iri, c.objects[0].id))) for k, cs in contributions.items()}
