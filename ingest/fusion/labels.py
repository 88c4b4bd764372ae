"""Label fusion: each object keeps a distribution over classes, updated from every detection's class scores through a
confusion model, so that a chair sometimes called a couch stays one chair.

The confusion model M[c → ℓ] = P(the detector's top label is ℓ | the object is of class c) is data
(`ontologies/confusions.ttl`): listed pairs get their likelihood, other pairs a small floor, and a class is called by
its own name with what is left. A detection reports a class distribution s (its `scores`, or its one category with
its score); the rest of the mass, 1 - Σ s, goes to no class in particular. Its likelihood under class c is the
detector's expected confusion under its own report:

    L(d | c) = Σ_ℓ s_ℓ · M[c → ℓ] + (1 - Σ s) / N

and an object's log-weights add `temper · log L(d | c)` per detection (consecutive frames are not independent looks,
so each counts for less than a full one). The object's class is the argmax of the posterior, its confidence that
posterior (uniform prior over the N classes).

Only classes that some detection of the object named, or that the confusion model relates to such a name, are kept
explicitly; every other class has had the floor likelihood for every detection, so all of them share one log-weight
(`rest`), and a class that becomes relevant later starts from it: the sparse form is exact.

>>> model = ConfusionModel(["vm:Chair", "vm:Couch", "vm:Cup"], [("vm:Chair", "vm:Couch", 0.1)], floor=0.01)
>>> belief = LabelBelief()
>>> for label, score in [("vm:Chair", 0.9), ("vm:Couch", 0.6), ("vm:Chair", 0.8)]:
...     belief.update(model, [(label, score)], 1.0 - score, temper=1.0)
>>> best, p = belief.best(model)
>>> best, round(p, 2)
('vm:Chair', 0.98)
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

Evidence = Sequence[tuple[str, float]]
"""A detection's class scores: (class IRI, score) pairs, for the classes the ontology knows."""


class ConfusionModel:
    """P(top label ℓ | class c) for every pair of `classes`: the listed `pairs` (c, ℓ, p), `floor` for the others."""

    def __init__(self, classes: Iterable[str], pairs: Iterable[tuple[str, str, float]], floor: float) -> None:
        self.classes = frozenset(classes)
        self.n = max(1, len(self.classes))
        self.floor = floor
        self.uniform = 1.0 / self.n
        listed: dict[str, dict[str, float]] = {}
        for true, detected, p in pairs:
            if true != detected and true in self.classes and detected in self.classes:
                listed.setdefault(true, {})[detected] = max(p, floor)
        self._columns: dict[str, dict[str, float]] = {c: {} for c in self.classes}
        for true, row in listed.items():
            for detected, p in row.items():
                self._columns[detected][true] = p
        for c in self.classes:
            row = listed.get(c, {})
            self._columns[c][c] = max(floor, 1.0 - sum(row.values()) - (self.n - 1 - len(row)) * floor)
        self.related: dict[str, tuple[str, ...]] = {label: tuple(sorted(column)) for label, column in self._columns.items()}
        """For each label, the classes whose objects may be called by it above the floor (itself included)."""

    def likelihood(self, true: str, detected: str) -> float:
        """M[true → detected]."""
        column = self._columns.get(detected)
        return self.floor if column is None else column.get(true, self.floor)

    def evidence_likelihood(self, true: str, evidence: Evidence, remainder: float) -> float:
        """L(d | true) for a detection reporting `evidence` with `remainder` of its mass on no class."""
        total = remainder * self.uniform
        floor = self.floor
        columns = self._columns
        for label, score in evidence:
            total += score * columns[label].get(true, floor)
        return total

    def rest_likelihood(self, evidence: Evidence, remainder: float) -> float:
        """L(d | c) for every class c that no label of `evidence` relates to."""
        return remainder * self.uniform + self.floor * sum(score for _, score in evidence)


class LabelBelief:
    """An object's log-weights over classes (sparse; see the module docstring), with its posterior cached."""

    __slots__ = ("weights", "rest", "_posterior")

    def __init__(self, weights: dict[str, float] | None = None, rest: float = 0.0) -> None:
        self.weights: dict[str, float] = {} if weights is None else weights
        self.rest = rest
        self._posterior: dict[str, float] | None = None

    def update(self, model: ConfusionModel, evidence: Evidence, remainder: float, temper: float) -> None:
        """Add one detection's evidence (its labels must be classes of `model`)."""
        weights = self.weights
        rest = self.rest
        for label, _ in evidence:
            for c in model.related[label]:
                if c not in weights:
                    weights[c] = rest
        log = math.log
        for c in weights:
            weights[c] += temper * log(model.evidence_likelihood(c, evidence, remainder))
        self.rest = rest + temper * log(model.rest_likelihood(evidence, remainder))
        self._posterior = None

    def probabilities(self, model: ConfusionModel) -> dict[str, float]:
        """The posterior probability of each class kept explicitly (the others share what is left)."""
        if self._posterior is None:
            weights = self.weights
            if not weights:
                self._posterior = {}
                return self._posterior
            top = max(weights.values())
            exp = math.exp
            others = (model.n - len(weights)) * exp(min(0.0, self.rest - top))
            # In the classes' order, so that the sums (and so the result, to the last bit) do not depend on the
            # order in which classes joined (a map reloaded from the store has them sorted).
            shares = {c: exp(weights[c] - top) for c in sorted(weights)}
            z = sum(shares.values()) + others
            self._posterior = {c: share / z for c, share in shares.items()}
        return self._posterior

    def posterior(self, model: ConfusionModel, top: int | None = None) -> list[tuple[str, float]]:
        """(class, probability) of the classes kept explicitly, most probable first (ties by IRI)."""
        ranked = sorted(self.probabilities(model).items(), key=lambda item: (-item[1], item[0]))
        return ranked if top is None else ranked[:top]

    def best(self, model: ConfusionModel) -> tuple[str, float]:
        """The most probable class and its posterior probability (ties: the smaller IRI)."""
        probabilities = self.probabilities(model)
        best = min(probabilities, key=lambda c: (-probabilities[c], c))
        return best, probabilities[best]

    def compatibility(self, model: ConfusionModel, evidence: Evidence, remainder: float, best: float) -> float:
        """How well the object explains a detection, relative to the class that explains it best, in (0, 1].

        Σ_c P(c) L(d | c) / `best` (= `best_likelihood(model, evidence, remainder)`): about 1 for a detection of the
        object's own class, the confusion rate over the hit rate for a look-alike, the floor's for anything else.
        """
        probabilities = self.probabilities(model)
        if len(evidence) == 1 and probabilities.get(evidence[0][0], 0.0) > 0.999:
            return 1.0  # a detection of the class the object surely is
        explained = sum(p * model.evidence_likelihood(c, evidence, remainder) for c, p in probabilities.items())
        explained += max(0.0, 1.0 - sum(probabilities.values())) * model.rest_likelihood(evidence, remainder)
        return min(1.0, explained / best) if best > 0 else 1.0


def best_likelihood(model: ConfusionModel, evidence: Evidence, remainder: float) -> float:
    """max_c L(d | c): the likelihood of the class that would explain a detection best."""
    candidates = {c for label, _ in evidence for c in model.related[label]}
    if not candidates:
        return model.rest_likelihood(evidence, remainder)
    return max(model.evidence_likelihood(c, evidence, remainder) for c in candidates)


def confusion_model_from_rows(classes: Iterable[str], rows: Iterable[dict[str, object]], floor: float) -> ConfusionModel:
    """The model from `confusions.rq` rows (?objectClass ?detectedAs ?likelihood)."""
    pairs = [(str(r["objectClass"]), str(r["detectedAs"]), float(r["likelihood"])) for r in rows]  # type: ignore[arg-type]
    return ConfusionModel(classes, pairs, floor)
