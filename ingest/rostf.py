"""tf (`tf2_msgs/TFMessage` on `/tf`, `/tf_static`) as the robot's v1 localizations: pure, no I/O.

Which robot: the connection names it (`?robot=`) or its frames do (`robot_name_of`). Which frame stands for it:
the connection names it (`?frame=`) or `pose_frame` picks the robot's base frame, else a child of the map (the
original ViMantic robots publish map → camera). Poses are put on the ground (z = 0) with the frame's yaw.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pydantic import ValidationError

from ingest.messages import LocalizationMessage
from ingest.ros import RosMessageError, SequenceNumbers, TFMessage, describe_ros, stamp_of
from ingest.rosgeometry import MAP_FRAME, TfTree, Transform, frame_name

FIXED_FRAMES = frozenset({"map", "odom", "world", "earth"})
"""Frames of REP 105 that are never a robot."""
ROBOT_BASE_FRAMES = ("base_footprint", "base_link")


def robot_name_of(msg: TFMessage) -> str | None:
    """The robot a TFMessage speaks of, when its frames tell it.

    A namespaced child frame names its robot ("giraff/base_link" is giraff's, the tf_prefix convention); else
    the child of a transform from the map that is not one of REP 105's fixed frames ("map" → "giraff").

    >>> from ingest.ros import parse
    >>> robot_name_of(parse(TFMessage, {"transforms": [{"header": {"frame_id": "odom"}, "child_frame_id": "/rb1/base_link"}]}))
    'rb1'
    """
    for item in msg.transforms:
        child = frame_name(item.child_frame_id)
        if "/" in child:
            return child.split("/", 1)[0]
    for item in msg.transforms:
        child = frame_name(item.child_frame_id)
        if frame_name(item.header.frame_id) == MAP_FRAME and child and child not in FIXED_FRAMES:
            return child
    return None


def pose_frame(tree: TfTree, robot: str, requested: str | None = None) -> str | None:
    """The frame whose pose in the map stands for the robot's, among those tf can place.

    `requested` when given; else the robot's base frame (`{robot}/base_footprint`, `{robot}/base_link`,
    `base_footprint`, `base_link`), else a frame named as the robot, else the first child of the map that is not
    a fixed frame (the original ViMantic robots publish map → camera).
    """
    if requested:
        return frame_name(requested) if tree.lookup(requested) is not None else None
    candidates = [f"{robot}/{base}" for base in ROBOT_BASE_FRAMES] + list(ROBOT_BASE_FRAMES) + [robot]
    candidates += [f for f in tree.frames() if tree.parent(f) == MAP_FRAME and f not in FIXED_FRAMES]
    for frame in candidates:
        if tree.lookup(frame) is not None:
            return frame
    return None


@dataclass
class TfLocalizer:
    """Turns one connection's tf into the robot's localizations, at most one per `min_interval` of stamp time."""

    robot: str | None = None
    """Fixed by the connection (`?robot=`), or learned from the first frames that name one."""
    frame: str | None = None
    """The frame that stands for the robot, when the connection names one (`?frame=`)."""
    min_interval: float = 0.1
    tree: TfTree = field(default_factory=TfTree)
    _last_stamp: float | None = None

    def accept(self, msg: TFMessage) -> None:
        """Add the message's transforms to the tree (and learn the robot's name from them)."""
        for item in msg.transforms:
            t, q = item.transform.translation, item.transform.rotation
            self.tree.set(item.header.frame_id, item.child_frame_id, Transform.of((t.x, t.y, t.z), (q.x, q.y, q.z, q.w)))
        if self.robot is None:
            self.robot = robot_name_of(msg)

    def localization(self, msg: TFMessage, *, seqs: SequenceNumbers, received: float) -> LocalizationMessage | None:
        """The robot's pose after `msg` (already accepted), or None: no robot yet, no pose in the map, not moved
        by this message, or sooner than `min_interval` after the previous one.

        Raises:
            RosMessageError: tf places the robot outside what v1 accepts.
        """
        if self.robot is None:
            return None
        frame = pose_frame(self.tree, self.robot, self.frame)
        if frame is None:
            return None
        chain = self._chain(frame)
        touching = [item for item in msg.transforms if frame_name(item.child_frame_id) in chain]
        if not touching:
            return None
        header = max((item.header for item in touching), key=lambda h: h.stamp.microseconds)
        stamp = stamp_of(header, received)
        if self._last_stamp is not None and self._last_stamp <= stamp < self._last_stamp + self.min_interval:
            return None
        self._last_stamp = stamp
        pose = self.tree.lookup(frame)
        assert pose is not None
        message = {
            "type": "localization",
            "robot": self.robot,
            "seq": seqs.number("tf", header, received),
            "stamp": stamp,
            # On the ground: the frame may be the camera's, above it.
            "pose": {"x": float(pose.translation[0]), "y": float(pose.translation[1]), "z": 0.0, "yaw": pose.yaw},
        }
        try:
            return LocalizationMessage.model_validate(message)
        except ValidationError as error:
            raise RosMessageError(f"tf gives an invalid pose for robot {self.robot!r}: {describe_ros(error)}") from error

    def _chain(self, frame: str) -> set[str]:
        """`frame` and its ancestors below the map."""
        chain: set[str] = set()
        current: str | None = frame
        while current is not None and current != MAP_FRAME and current not in chain and len(chain) < TfTree.MAX_DEPTH:
            chain.add(current)
            current = self.tree.parent(current)
        return chain
