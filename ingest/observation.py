"""A detection ready for fusion: in the map frame, its label resolved, its distance to the robot known."""

from __future__ import annotations

from dataclasses import dataclass

from kb.records import Box, CameraRecord, Pose


@dataclass(frozen=True, slots=True)
class Observation:
    label: str
    """The class name as the detector sent it."""
    class_iri: str | None
    """The ontology class the label names, or None for a label the ontology does not know."""
    score: float
    box: Box
    """The box in the map frame."""
    robot_distance: float | None
    """Planar distance from the robot to the box centre, or None when the robot's pose is unknown."""
    stamp: float
    robot: str
    scores: dict[str, float] | None = None


@dataclass(frozen=True, slots=True)
class Outcome:
    """What fusion made of one observation: the object it is part of, or why it is part of none."""

    object_number: int | None
    filtered: str | None = None

    @property
    def is_fused(self) -> bool:
        return self.object_number is not None


UNKNOWN_CATEGORY = "unknown-category"
LOW_SCORE = "low-score"
TOO_FAR = "too-far"
REMOVED = "removed"


@dataclass(frozen=True, slots=True)
class FrameView:
    """One detections message as the object manager sees it: who looked, when, from where and with which camera.

    `pose` is None when the message placed its detections in the map frame without a pose; `camera` is None when
    neither the message, nor an earlier message of the robot, nor the map's settings say what the camera covers.
    """

    robot: str
    seq: int
    stamp: float
    pose: Pose | None = None
    camera: CameraRecord | None = None
