"""The report manager's account of errors: what built each wrong map object, what became of each undetected
reference object, and their causes (computed by `queries.report.causes`, whose docstring gives the rules)."""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

from queries.objects import ObjectView
from queries.report.matching import Pair
from queries.report.reference import ReferenceObject

FALSE_POSITIVE_CAUSES = ("phantom", "confusion", "duplicate", "misplaced")
FALSE_NEGATIVE_CAUSES = ("never-seen", "filtered", "removed", "confusion", "below-threshold", "merged", "misplaced", "gone")

REASONS = {
    "low-score": "low score",
    "too-far": "too far",
    "unknown-category": "unknown category",
    "removed": "removed by a person",
    "unassigned": "unassigned",
}
"""The words for the `vm:filteredOut` reasons (others are shown as they are stored)."""


@dataclass(frozen=True)
class SourceCount:
    """Detections of one robot, or of one detected label: how many, their mean score, when."""

    name: str
    detections: int
    mean_score: float
    first_seen: float
    last_seen: float


@dataclass(frozen=True)
class FalsePositive:
    object: int
    category: str
    cause: str
    """One of FALSE_POSITIVE_CAUSES."""
    explanation: str
    reference: str | None
    """The reference object involved: the one it duplicates, the one of another class there, the one it is off from."""
    duplicate_of: int | None
    """The map object that matched the reference object it duplicates."""
    detections: int
    robots: list[SourceCount]
    labels: list[SourceCount]
    first_seen: float | None
    last_seen: float | None


@dataclass(frozen=True)
class FusedInto:
    """A map object some detections of an undetected reference object went into."""

    object: int
    category: str | None
    """None when the object is no longer in the map."""
    detections: int
    """How many of the reference object's detections it took."""
    shown: bool
    counted: bool
    """Whether the report counts it as the map's (shown, or at least min_detections detections when asked)."""
    matched: str | None
    """The reference object it matched, if any."""


@dataclass(frozen=True)
class FalseNegative:
    reference: str
    category: str
    cause: str
    """One of FALSE_NEGATIVE_CAUSES."""
    explanation: str
    detections: int
    robots: list[SourceCount]
    labels: list[SourceCount]
    fused: list[FusedInto]
    """Most detections first."""
    filtered: dict[str, int]
    """`vm:filteredOut` reason -> how many of its detections, most first."""
    other_detections: int
    """Detections near its box taken for other things (another reference object, another label and little overlap)."""
    first_seen: float | None
    last_seen: float | None


@dataclass(frozen=True)
class Errors:
    """The report's errors (distance criterion) and their causes."""

    false_positives: list[FalsePositive] = field(default_factory=list)
    false_negatives: list[FalseNegative] = field(default_factory=list)

    @property
    def false_positive_causes(self) -> dict[str, int]:
        return tally(e.cause for e in self.false_positives)

    @property
    def false_negative_causes(self) -> dict[str, int]:
        return tally(e.cause for e in self.false_negatives)


@dataclass(frozen=True)
class Matching:
    """What the report matched, as the attribution needs it."""

    objects: Sequence[ObjectView]
    """The map objects the report counts."""
    references: Sequence[ReferenceObject]
    pairs: list[Pair]
    """Every pair that meets the distance criterion."""
    matched: dict[int, Pair]
    """Map index -> its pair in the one-to-one matching."""
    distance: Callable[[int, int], float]
    max_distance: float
    min_iou: float
    min_detections: int | None
    """The report's explicit min_detections, or None when it counts the objects the map shows."""


def tally(items: Iterable[str]) -> dict[str, int]:
    """Each distinct item and how often it occurs, most first (ties by name).

    >>> tally(["phantom", "duplicate", "phantom"])
    {'phantom': 2, 'duplicate': 1}
    """
    return dict(sorted(Counter(items).items(), key=lambda item: (-item[1], item[0])))
