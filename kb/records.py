"""The records vimantic stores, as plain dataclasses. `kb.mapping` turns them into statements and back."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Final


@dataclass(frozen=True, slots=True)
class Pose:
    """A pose in the map frame (REP 103): metres and radians, yaw about z."""

    x: float
    y: float
    z: float = 0.0
    yaw: float = 0.0


@dataclass(frozen=True, slots=True)
class Box:
    """A box rotated about z only: centre, yaw, and its extents along its own axes."""

    x: float
    y: float
    z: float
    yaw: float
    sx: float
    sy: float
    sz: float


@dataclass(frozen=True, slots=True)
class CameraRecord:
    """A robot's camera: its mount (yaw offset from the robot's heading, height) and what it sees (fields of view
    in radians, depth range in metres). The defaults are the v1 message's (a typical RGB-D camera)."""

    yaw: float = 0.0
    z: float = 1.0
    hfov: float = 1.01
    vfov: float = 0.79
    min_range: float = 0.45
    max_range: float = 4.5


PAPER: Final = "paper"
DEFAULT: Final = "default"
FUSION_MODES: Final = (DEFAULT, PAPER)


@dataclass(frozen=True, slots=True)
class MapSettings:
    """The object manager's settings for one map.

    `mode` picks the object manager: "default" (label distributions, association under position noise, existence
    from positive and negative evidence; see `ingest.fusion`) or "paper" (the paper's rules, `ingest.object_manager`).
    The first four are the paper's Table 2 and rule the paper mode; the others rule the default mode.
    """

    min_score: float = 0.8
    max_distance: float = 2.0
    merge_distance: float = 0.1
    gamma: int = 2
    mode: str = DEFAULT
    existence_threshold: float = 0.8
    """Default mode: an object shows once the probability that it exists reaches this."""
    fusion_min_score: float = 0.4
    """Default mode: detections scored below this are recorded but not fused ("low-score")."""
    fusion_max_distance: float = 4.0
    """Default mode: detections farther than this from the robot are recorded but not fused ("too-far")."""
    negative_evidence: bool = True
    """Default mode: a look that should have seen an object and did not lowers its existence."""
    camera: CameraRecord | None = None
    """The camera of robots that never sent one (None: no negative evidence from such robots)."""


@dataclass(frozen=True, slots=True)
class RoomRecord:
    id: str
    polygon: tuple[tuple[float, float], ...]
    category: str | None = None
    """A category class IRI asserted by the layout (None: to be inferred)."""


@dataclass(frozen=True, slots=True)
class DoorRecord:
    rooms: tuple[str, str]
    at: tuple[float, float]


@dataclass(frozen=True, slots=True)
class LayoutRecord:
    rooms: tuple[RoomRecord, ...] = ()
    doors: tuple[DoorRecord, ...] = ()


@dataclass(slots=True)
class ObjectRecord:
    """A fused object: its class, box, mean score and how many detections are part of it."""

    number: int
    class_iri: str
    box: Box
    score: float
    detections: int
    first_seen: float
    last_seen: float
    room: str | None = None
    shown: bool = False
    """Whether the map shows it: paper mode, detections >= γ; default mode, existence >= the threshold."""
    existence: float | None = None
    """Default mode: the probability that the object exists."""
    categories: dict[str, float] | None = None
    """Default mode: the most probable classes (class IRI -> posterior probability)."""
    state: str | None = None
    """Default mode: the fusion state (JSON), so that fusion resumes exactly where it was after a reload."""


@dataclass(frozen=True, slots=True)
class FrameRecord:
    """One ingest message of one robot: its sequence number, time stamp and the robot pose it was taken from."""

    robot: str
    seq: int
    stamp: float
    pose: Pose | None
    arrival: int | None = None
    """Detections frames: the order in which the map received them (re-fusion replays them in this order)."""
    camera: CameraRecord | None = None
    """Detections frames: the camera that looked, when known (for negative evidence)."""


@dataclass(frozen=True, slots=True)
class DetectionRecord:
    """One detection as stored: in the map frame, with the object it became part of or why it did not."""

    robot: str
    seq: int
    index: int
    label: str
    score: float
    box: Box
    object_number: int | None
    filtered: str | None = None
    scores: str | None = None
    """The detector's class distribution, as JSON text, when it sent one."""


@dataclass(slots=True)
class RobotRecord:
    name: str
    pose: Pose | None = None
    last_seen: float | None = None
    extra: dict[str, object] = field(default_factory=dict)
    camera: CameraRecord | None = None
    """The camera the robot last sent (used for its messages that carry none)."""
