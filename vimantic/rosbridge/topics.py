"""The ROS topics vimantic speaks over rosbridge, with their message types (as the original ViMantic named them)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Topic:
    name: str
    type: str


DETECTIONS = Topic("/ViMantic/Detections", "vimantic/DetectionArray")
SEMANTIC_OBJECTS = Topic("/ViMantic/SemanticObjects", "vimantic/SemanticObjectArray")
"""The paper-era client's detections (2021-01..03)."""
TF = Topic("/tf", "tf2_msgs/TFMessage")
TF_STATIC = Topic("/tf_static", "tf2_msgs/TFMessage")
ROOM_SCORES = Topic("/ViMantic/room_scores", "vimantic/SemanticRoom")
OBJECTS_IN_ROOM = Topic("/ViMantic/objectsInRoom", "vimantic/SemanticObjectArray")
GOAL = Topic("/move_base_simple/goal", "geometry_msgs/PoseStamped")

INBOUND = {t.name: t for t in (DETECTIONS, SEMANTIC_OBJECTS, TF, TF_STATIC)}
"""Topics robots publish and vimantic reads."""
OUTBOUND = {t.name: t for t in (ROOM_SCORES, OBJECTS_IN_ROOM, GOAL)}
"""Topics vimantic publishes and robots subscribe to."""
KIND = {DETECTIONS.name: "detections", SEMANTIC_OBJECTS.name: "semantic_objects", TF.name: "tf", TF_STATIC.name: "tf"}
"""How `ingest.ros` reads each inbound topic."""


def topic_name(name: str) -> str:
    """A topic name resolved in the root namespace ("ViMantic/Detections" is "/ViMantic/Detections").

    >>> topic_name("ViMantic/Detections")
    '/ViMantic/Detections'
    """
    return name if name.startswith("/") else "/" + name


def type_name(name: str) -> str:
    """A message type in ROS 1 spelling (ROS 2 writes "vimantic/msg/DetectionArray").

    >>> type_name("tf2_msgs/msg/TFMessage")
    'tf2_msgs/TFMessage'
    """
    package, _, rest = name.partition("/")
    return f"{package}/{rest[4:]}" if rest.startswith("msg/") else name
