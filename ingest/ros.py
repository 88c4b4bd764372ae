"""ROS messages of the original ViMantic (and tf) as v1 ingest messages: pure functions, no I/O.

Robots that run the original ViMantic client publish, over rosbridge (see `vimantic.rosbridge`):
- `vimantic/DetectionArray` on `/ViMantic/Detections`: `{header, origin: geometry_msgs/Pose (the camera's pose in
  the map frame), detections: [{scores: [{id, score}], corners: 8 geometry_msgs/Point, occluded_corners}]}`,
  the corners in the map frame in Open3D `get_box_points()` order;
- `vimantic/SemanticObjectArray` on `/ViMantic/SemanticObjects` (the paper-era client): `{header,
  semanticObjects: [{id, scores, pose, roomId, detections, roomType, size}]}`, a pose and a size (REP 103 axes:
  x along the object's heading, z up) per object;
- `tf2_msgs/TFMessage` on `/tf` and `/tf_static`: `{transforms: [{header, child_frame_id, transform}]}`.

Both detection messages become one v1 `DetectionsMessage` in the map frame; tf becomes `LocalizationMessage`s.
Stamps are read as ROS 1 `{secs, nsecs}`, ROS 2 `{sec, nanosec}`, or wrapped as `{"data": {...}}` (a quirk of
the Unity-side publishers). Unknown fields are ignored and missing ones take ROS's defaults, as rosbridge does.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Annotated, Any, TypeVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, StringConstraints, ValidationError, model_validator

from ingest.messages import MAX_DETECTIONS_PER_MESSAGE, DetectionsMessage
from ingest.rosgeometry import MAP_FRAME, TfTree, Transform, box_from_corners, frame_name, quaternion_of_yaw, yaw_of_quaternion
from kb.errors import InvalidInput
from kb.records import Box

Finite = Annotated[float, Field(allow_inf_nan=False)]
Probability = Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False)]
ClassName = Annotated[str, StringConstraints(min_length=1, max_length=100, strip_whitespace=True)]
FrameId = Annotated[str, StringConstraints(max_length=256)]

LANES = {"detections": 0, "semantic_objects": 1, "tf": 2}
"""Each kind of ROS message gets its own residue of the v1 seq modulo 4 (see `SequenceNumbers`)."""


class RosMessageError(InvalidInput):
    """A ROS message that cannot be read or converted; the text says where and what was expected."""


class _Ros(BaseModel):
    model_config = ConfigDict(extra="ignore", frozen=True)


class Time(_Ros):
    """`time` of ROS 1 (`secs`, `nsecs`) or `builtin_interfaces/Time` of ROS 2 (`sec`, `nanosec`)."""

    secs: Annotated[int, Field(ge=0, le=2**40)] = 0
    nsecs: Annotated[int, Field(ge=0, lt=10**9)] = 0
    ros2: bool = False
    """Whether it came in ROS 2's spelling (answers to the robot use the same)."""

    @model_validator(mode="before")
    @classmethod
    def _unwrap(cls, data: Any) -> Any:
        if isinstance(data, dict) and set(data) == {"data"} and isinstance(data["data"], dict):
            data = data["data"]  # the Unity publishers' {"data": {"secs", "nsecs"}}
        if isinstance(data, dict) and ("sec" in data or "nanosec" in data) and "secs" not in data:
            return {"secs": data.get("sec", 0), "nsecs": data.get("nanosec", 0), "ros2": True}
        return data

    @property
    def seconds(self) -> float:
        return self.secs + self.nsecs * 1e-9

    @property
    def microseconds(self) -> int:
        return self.secs * 1_000_000 + self.nsecs // 1000


class Header(_Ros):
    seq: Annotated[int, Field(ge=0, le=2**32)] | None = None
    stamp: Time = Time()
    frame_id: FrameId = ""


class Point(_Ros):
    x: Finite = 0.0
    y: Finite = 0.0
    z: Finite = 0.0


Vector3 = Point


class Quaternion(_Ros):
    x: Finite = 0.0
    y: Finite = 0.0
    z: Finite = 0.0
    w: Finite = 1.0


class Pose(_Ros):
    position: Point = Point()
    orientation: Quaternion = Quaternion()

    @property
    def yaw(self) -> float:
        q = self.orientation
        return yaw_of_quaternion(q.x, q.y, q.z, q.w)

    def transform(self) -> Transform:
        p, q = self.position, self.orientation
        return Transform.of((p.x, p.y, p.z), (q.x, q.y, q.z, q.w))


class ObjectHypothesis(_Ros):
    id: ClassName
    score: Probability


Hypotheses = Annotated[list[ObjectHypothesis], Field(min_length=1, max_length=100)]


class Detection(_Ros):
    scores: Hypotheses
    corners: Annotated[list[Point], Field(min_length=8, max_length=8)]
    occluded_corners: Annotated[int, Field(ge=0, le=255)] = 0
    """Bit i set: corner i was not seen. Kept by the robot's fit; v1 has no field for it."""


class DetectionArray(_Ros):
    header: Header = Header()
    origin: Pose = Pose()
    detections: Annotated[list[Detection], Field(max_length=MAX_DETECTIONS_PER_MESSAGE)] = []


class SemanticObject(_Ros):
    id: Annotated[str, StringConstraints(max_length=256)] = ""
    scores: Hypotheses
    pose: Pose = Pose()
    roomId: Annotated[str, StringConstraints(max_length=256)] = ""  # noqa: N815 - the ROS field name
    detections: Annotated[int, Field(ge=0)] = 0
    roomType: Annotated[str, StringConstraints(max_length=256)] = ""  # noqa: N815
    size: Vector3 = Vector3()


class SemanticObjectArray(_Ros):
    header: Header = Header()
    semanticObjects: Annotated[list[SemanticObject], Field(max_length=MAX_DETECTIONS_PER_MESSAGE)] = []  # noqa: N815


class TransformMsg(_Ros):
    translation: Vector3 = Vector3()
    rotation: Quaternion = Quaternion()


class TransformStamped(_Ros):
    header: Header = Header()
    child_frame_id: FrameId
    transform: TransformMsg = TransformMsg()


class TFMessage(_Ros):
    transforms: Annotated[list[TransformStamped], Field(max_length=1000)] = []


M = TypeVar("M", bound=_Ros)


def describe_ros(error: ValidationError, limit: int = 5) -> str:
    """`field.path: what was expected (got VALUE)` for the first few problems (paths as in the ROS message)."""
    parts = []
    for item in error.errors()[:limit]:
        where = ".".join(str(p) for p in item["loc"]) or "message"
        got = item.get("input")
        shown = repr(got) if not isinstance(got, dict | list) else type(got).__name__
        parts.append(f"{where}: {item['msg']} (got {shown[:57] + '...' if len(shown) > 60 else shown})")
    if error.error_count() > limit:
        parts.append(f"and {error.error_count() - limit} more")
    return "; ".join(parts)


def parse(model: type[M], data: object) -> M:
    """Validate a rosbridge `msg` as a ROS message type.

    Raises:
        RosMessageError: the message does not have the type's shape; the text names the first fields at fault.

    >>> parse(Header, {"stamp": {"data": {"secs": 3, "nsecs": 500000000}}}).stamp.seconds
    3.5
    """
    if not isinstance(data, dict):
        raise RosMessageError(f"expected a {model.__name__} message (a JSON object); got {type(data).__name__}")
    try:
        return model.model_validate(data)
    except ValidationError as error:
        raise RosMessageError(f"not a valid {model.__name__}: {describe_ros(error)}") from error


# ---------------------------------------------------------------- detections


def _to_map(frame_id: str, tf: TfTree | None) -> Transform | None:
    """The transform of a message's frame into the map frame (None: the message is in the map frame).

    Raises:
        RosMessageError: the frame is neither the map nor a frame tf has placed in the map.
    """
    frame = frame_name(frame_id)
    if frame in ("", MAP_FRAME):
        return None
    transform = None if tf is None else tf.lookup(frame)
    if transform is None:
        raise RosMessageError(f"the message is in frame {frame_id!r}, and no tf from 'map' to {frame!r} is known; send it in 'map'")
    return transform


def _category(scores: list[ObjectHypothesis]) -> tuple[str, float, dict[str, float]]:
    """The top-scoring hypothesis and the whole distribution (a repeated class keeps its best score)."""
    distribution: dict[str, float] = {}
    for hypothesis in scores:
        distribution[hypothesis.id] = max(hypothesis.score, distribution.get(hypothesis.id, 0.0))
    category = max(distribution, key=lambda name: distribution[name])
    return category, distribution[category], distribution


def _v1_detection(category: str, score: float, scores: dict[str, float], box: Box) -> dict[str, Any]:
    return {
        "category": category,
        "score": score,
        "position": {"x": box.x, "y": box.y, "z": box.z},
        "yaw": box.yaw,
        "size": {"x": box.sx, "y": box.sy, "z": box.sz},
        "scores": scores if len(scores) > 1 else None,
    }


def _v1_message(robot: str, seq: int, stamp: float, origin: Pose | None, detections: list[dict[str, Any]]) -> DetectionsMessage:
    message: dict[str, Any] = {"type": "detections", "robot": robot, "seq": seq, "stamp": stamp, "frame": "map", "detections": detections}
    if origin is not None:
        # The camera's pose, projected to the ground, stands for the robot's.
        message["robot_pose"] = {"x": origin.position.x, "y": origin.position.y, "z": 0.0, "yaw": origin.yaw}
    try:
        return DetectionsMessage.model_validate(message)
    except ValidationError as error:
        raise RosMessageError(f"the message converts to an invalid v1 detections message: {describe_ros(error)}") from error


def detections_from_array(msg: DetectionArray, *, robot: str, seq: int, stamp: float, tf: TfTree | None = None) -> DetectionsMessage:
    """A `vimantic/DetectionArray` as v1 detections in the map frame, one yaw box per 8 corners.

    `stamp` is the message's time (the caller chooses it when the header has none); `tf` places messages whose
    header is in another frame than the map.

    Raises:
        RosMessageError: a frame tf cannot place, or a box the v1 limits refuse (a side over 100 m).
    """
    to_map = _to_map(msg.header.frame_id, tf)
    origin = msg.origin
    if to_map is not None:
        moved = to_map.compose(origin.transform())
        position = Point(x=float(moved.translation[0]), y=float(moved.translation[1]), z=float(moved.translation[2]))
        x, y, z, w = quaternion_of_yaw(moved.yaw)
        origin = Pose(position=position, orientation=Quaternion(x=x, y=y, z=z, w=w))
    detections = []
    for detection in msg.detections:
        corners = [(p.x, p.y, p.z) for p in detection.corners]
        if to_map is not None:
            corners = [tuple(row) for row in to_map.apply(np.asarray(corners, dtype=float)).tolist()]
        category, score, scores = _category(detection.scores)
        detections.append(_v1_detection(category, score, scores, box_from_corners(corners)))
    return _v1_message(robot, seq, stamp, origin, detections)


def detections_from_semantic_objects(msg: SemanticObjectArray, *, robot: str, seq: int, stamp: float, tf: TfTree | None = None) -> DetectionsMessage:
    """A paper-era `vimantic/SemanticObjectArray` as v1 detections in the map frame.

    Each object's pose gives the box centre and yaw, its `size` the box (x along the heading, z up); the robot's
    pose is not in the message (tf gives it). `roomId`/`roomType` are ignored: the service places objects itself.
    """
    to_map = _to_map(msg.header.frame_id, tf)
    detections = []
    for obj in msg.semanticObjects:
        placed = obj.pose.transform() if to_map is None else to_map.compose(obj.pose.transform())
        centre = placed.translation
        box = Box(float(centre[0]), float(centre[1]), float(centre[2]), placed.yaw, abs(obj.size.x), abs(obj.size.y), abs(obj.size.z))
        category, score, scores = _category(obj.scores)
        detections.append(_v1_detection(category, score, scores, box))
    return _v1_message(robot, seq, stamp, None, detections)



# ---------------------------------------------------------------- sequence numbers


@dataclass
class SequenceNumbers:
    """v1 sequence numbers for the ROS messages of one connection.

    v1 wants an increasing `seq` per robot and ignores a repeated (robot, seq) as a resend. ROS 1 headers carry a
    `seq`, but it restarts at 0 whenever the publishing node restarts (and ROS 2 has none), so that number alone
    would make a restarted node's messages "duplicates" and lose them. The seq is therefore built from time,
    `seq = 4·t + lane` with t in microseconds and the lane the kind of message (`LANES`), where t is:

    1. the header stamp when there is one: a resend after a reconnect has the same stamp, hence the same seq,
       and is ignored as a duplicate;
    2. else the header `seq` when there is one, offset by the connection's start time in microseconds (so it
       cannot meet an earlier connection's numbers): resends on the same connection stay idempotent;
    3. else the time of arrival.

    On one connection a lane's numbers only increase: a message whose t is not above the previous one's gets the
    previous + 1, unless it repeats the previous header exactly (the same number: a duplicate).

    >>> numbers = SequenceNumbers(started=100.0)
    >>> header = parse(Header, {"stamp": {"secs": 10, "nsecs": 0}})
    >>> numbers.number("detections", header, received=200.0) == numbers.number("detections", header, received=201.0) == 40_000_000
    True
    """

    started: float
    _last: dict[int, tuple[int, tuple[int, int | None]]] = field(default_factory=dict)

    def number(self, kind: str, header: Header | None, received: float) -> int:
        lane = LANES[kind]
        key = (0, None) if header is None else (header.stamp.microseconds, header.seq)
        if header is not None and header.stamp.microseconds > 0:
            t = header.stamp.microseconds
        elif header is not None and header.seq is not None:
            t = int(self.started * 1_000_000) + header.seq
        else:
            t = int(received * 1_000_000)
            key = (t, None)
        last = self._last.get(lane)
        if last is not None and t <= last[0]:
            t = last[0] if key == last[1] and header is not None else last[0] + 1
        self._last[lane] = (t, key)
        return 4 * t + lane


def stamp_of(header: Header | None, received: float) -> float:
    """The message's time in seconds: its header stamp, or the time of arrival when the stamp is zero."""
    if header is None or header.stamp.microseconds == 0:
        return received
    return header.stamp.seconds


def detections_of(topic_kind: str, data: object, *, robot: str, seqs: SequenceNumbers, received: float, tf: TfTree | None) -> DetectionsMessage:
    """A rosbridge `msg` of a detections topic (`"detections"` or `"semantic_objects"`) as a v1 message.

    Raises:
        RosMessageError: the message has the wrong shape or cannot be placed in the map.
    """
    if topic_kind == "detections":
        array = parse(DetectionArray, data)
        seq = seqs.number("detections", array.header, received)
        return detections_from_array(array, robot=robot, seq=seq, stamp=stamp_of(array.header, received), tf=tf)
    objects = parse(SemanticObjectArray, data)
    seq = seqs.number("semantic_objects", objects.header, received)
    return detections_from_semantic_objects(objects, robot=robot, seq=seq, stamp=stamp_of(objects.header, received), tf=tf)


def uses_ros2_time(data: dict[str, Any]) -> bool:
    """Whether a message's (first) header writes its stamp in ROS 2's spelling (`sec`, `nanosec`).

    >>> uses_ros2_time({"header": {"stamp": {"sec": 1, "nanosec": 0}}}), uses_ros2_time({"transforms": []})
    (True, False)
    """
    head = data.get("header")
    if head is None and isinstance(data.get("transforms"), list) and data["transforms"]:
        first = data["transforms"][0]
        head = first.get("header") if isinstance(first, dict) else None
    stamp = head.get("stamp") if isinstance(head, dict) else None
    if isinstance(stamp, dict) and isinstance(stamp.get("data"), dict):
        stamp = stamp["data"]
    return isinstance(stamp, dict) and "sec" in stamp
