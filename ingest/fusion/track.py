"""One object of the default fusion: its extent, label belief, existence and bookkeeping, and how it is stored.

A track's evidence is written with its object (`vm:fusionState`, JSON with every number at full precision), so that
a map reloaded after a restart resumes fusion exactly where it was, and live ingestion and re-fusion agree to the
last bit. An object made by the paper's manager (a map whose mode changed) has no such state; `Track.from_record`
starts one from what the record says.
"""

from __future__ import annotations

import json
import math

from ingest.fusion.existence import clamp, hit, probability
from ingest.fusion.extent import Extent
from ingest.fusion.labels import ConfusionModel, LabelBelief
from ingest.fusion.parameters import FusionParameters
from kb.records import Box, ObjectRecord

STATE_VERSION = 1
_VM = "https://w3id.org/vimantic/ontology#"
MAX_ROBOTS = 4
"""Robots remembered per object (for the bonus of a further robot's first detection)."""
TOP_CATEGORIES = 5


class Track:
    """The evidence about one object."""

    __slots__ = (
        "number", "extent", "labels", "log_odds", "detections", "score_sum", "robots", "first_seen", "last_seen", "misses",
        "last_hit", "radius", "centre", "together",
    )

    def __init__(
        self,
        number: int,
        extent: Extent,
        labels: LabelBelief,
        log_odds: float,
        detections: int,
        score_sum: float,
        robots: list[str],
        first_seen: float,
        last_seen: float,
        misses: int = 0,
        together: dict[int, int] | None = None,
    ) -> None:
        self.number = number
        self.extent = extent
        self.labels = labels
        self.log_odds = log_odds
        self.detections = detections
        self.score_sum = score_sum
        self.robots = robots
        self.first_seen = first_seen
        self.last_seen = last_seen
        self.misses = misses
        self.together: dict[int, int] = {} if together is None else together
        """Nearby objects hit in the same frame as this one, with how many frames: two objects often seen together
        are two objects (a frame that hits both by mistake now and then does not make them so)."""
        self.last_hit: tuple[str, int] | None = None
        """The (robot, seq) of the last frame that hit it (in memory only: a frame never spans two batches)."""
        self.radius = 0.0
        self.centre = (0.0, 0.0)
        self.reshape()

    def reshape(self) -> None:
        """Recompute the cached centre and footprint radius after the extent changed."""
        u_low, u_high, v_low, v_high = self.extent.edges[:4]
        self.radius = 0.5 * math.hypot(u_high - u_low, v_high - v_low)
        self.centre = self.extent.centre()

    def add_hit(self, params: FusionParameters, score: float, robot: str, weight: float) -> None:
        """The existence evidence of a detection (once per frame)."""
        gain = hit(params, score)
        if robot not in self.robots:
            if self.robots:
                gain += params.new_robot_bonus
            if len(self.robots) < MAX_ROBOTS:
                self.robots.append(robot)
        self.log_odds = clamp(params, self.log_odds + weight * gain)

    @property
    def existence(self) -> float:
        return probability(self.log_odds)

    # ---------------------------------------------------------------- records
    def record(self, model: ConfusionModel, threshold: float, room: str | None) -> ObjectRecord:
        """The object as stored."""
        ranked = self.labels.posterior(model)
        class_iri, confidence = ranked[0]
        existence = self.existence
        return ObjectRecord(
            number=self.number,
            class_iri=class_iri,
            box=self.extent.box(),
            score=confidence,
            detections=self.detections,
            first_seen=self.first_seen,
            last_seen=self.last_seen,
            room=room,
            shown=existence >= threshold,
            existence=existence,
            categories={c: round(p, 6) for c, p in ranked[:TOP_CATEGORIES] if p >= 0.01},
            state=self.dumps(),
        )

    def dumps(self) -> str:
        return json.dumps(
            {
                "v": STATE_VERSION,
                "yaw": self.extent.yaw,
                "edges": self.extent.edges,
                "boxes": self.extent.count,
                "bounds": [k for k, bound in enumerate(self.extent.bounds) if bound],
                "weights": {_short(c): w for c, w in self.labels.weights.items()},
                "rest": self.labels.rest,
                "logOdds": self.log_odds,
                "scoreSum": self.score_sum,
                "robots": self.robots,
                "misses": self.misses,
                "together": {str(n): k for n, k in sorted(self.together.items())},
            },
            separators=(",", ":"),
            sort_keys=True,
        )

    @classmethod
    def from_record(cls, record: ObjectRecord, params: FusionParameters) -> Track:
        """The track of a stored object: from its fusion state, or, without one, from what the record says."""
        if record.state is not None:
            state = json.loads(record.state)
            if state.get("v") == STATE_VERSION:
                bounds = [k in state.get("bounds", ()) for k in range(6)]
                extent = Extent(float(state["yaw"]), [float(e) for e in state["edges"]], int(state["boxes"]), bounds)
                labels = LabelBelief({_long(str(c)): float(w) for c, w in state["weights"].items()}, float(state["rest"]))
                return cls(
                    record.number, extent, labels, float(state["logOdds"]), record.detections, float(state["scoreSum"]),
                    [str(r) for r in state["robots"]], record.first_seen, record.last_seen, int(state["misses"]),
                    {int(n): int(k) for n, k in state.get("together", {}).items()},
                )
        # A paper-mode object: its box and class as they are, its existence from its detections at its mean score.
        extent = Extent.of(record.box)
        extent.count = max(1, record.detections)
        labels = LabelBelief({record.class_iri: 0.0}, -10.0)
        log_odds = clamp(params, params.prior_log_odds + record.detections * hit(params, record.score))
        return cls(record.number, extent, labels, log_odds, record.detections, record.score * record.detections, [],
                   record.first_seen, record.last_seen)

    def box(self) -> Box:
        return self.extent.box()

    def absorb(self, other: Track, params: FusionParameters) -> None:
        """Take over the evidence of `other`, an estimate of the same object (split by drift, or seen in parts)."""
        projected = self.extent.project(other.box())
        n1, n2 = self.extent.count, other.extent.count
        self.extent.edges = [(n1 * a + n2 * b) / (n1 + n2) for a, b in zip(self.extent.edges, projected)]
        self.extent.count = n1 + n2
        self.extent.bounds = [a and b for a, b in zip(self.extent.bounds, other.extent.bounds)]
        w1, w2 = self.labels.weights, other.labels.weights
        r1, r2 = self.labels.rest, other.labels.rest
        # Log-likelihoods of independent detections add (the prior is uniform, so it does not count twice).
        self.labels = LabelBelief({c: w1.get(c, r1) + w2.get(c, r2) for c in sorted(set(w1) | set(w2))}, r1 + r2)
        self.log_odds = clamp(params, self.log_odds + other.log_odds - params.prior_log_odds)
        self.detections += other.detections
        self.score_sum += other.score_sum
        self.misses += other.misses
        for robot in other.robots:
            if robot not in self.robots and len(self.robots) < MAX_ROBOTS:
                self.robots.append(robot)
        self.first_seen = min(self.first_seen, other.first_seen)
        self.last_seen = max(self.last_seen, other.last_seen)
        together = dict(self.together)
        for number, count in other.together.items():
            together[number] = together.get(number, 0) + count
        together.pop(self.number, None)
        together.pop(other.number, None)
        self.together = dict(sorted(together.items()))
        self.reshape()

    def seen_apart(self, other: Track, share: float) -> bool:
        """Whether `other` was hit in the same frame as this one in at least `share` of the frames the less often hit
        of the two was hit: then they are two objects."""
        together = max(self.together.get(other.number, 0), other.together.get(self.number, 0))
        return together > 0 and together >= share * min(self.detections, other.detections)


def _short(class_iri: str) -> str:
    """A class IRI as the fusion state writes it: `vm:Chair` for the vimantic namespace (the state stays small)."""
    return "vm:" + class_iri[len(_VM) :] if class_iri.startswith(_VM) else class_iri


def _long(name: str) -> str:
    return _VM + name[3:] if name.startswith("vm:") else name
