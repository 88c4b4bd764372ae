"""What vimantic publishes to robots, read from the store: `vimantic/SemanticRoom` and `vimantic/SemanticObjectArray`.

As the original server did, one `SemanticRoom` per room (`header.frame_id` and `id` the room id,
`probabilities` its categories, most probable first) and one `SemanticObjectArray` per room (the objects shown
in the map that lie in it). The original put the room id in `header.frame_id` of both, and so does vimantic (an
emptied room is then sent once, empty, and still says which room it is), although the poses are in the map
frame. Room probabilities are those
the room reasoning writes to the map's inferred graph (`sparql/room_scores.rq`); the `type` of each is the
category's label ("kitchen").
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from pyoxigraph import NamedNode

from ingest.rosgeometry import quaternion_of_yaw
from kb import maps
from kb.errors import NotFound
from kb.iris import MapIris
from kb.queryfiles import load_query
from queries import ObjectView, list_objects
from vimantic.service import Service


@dataclass(frozen=True)
class Snapshot:
    """The messages of one map, by room id, without their headers (so two snapshots compare by content)."""

    rooms: dict[str, dict[str, Any]] = field(default_factory=dict)
    objects: dict[str, dict[str, Any]] = field(default_factory=dict)


def read_snapshot(service: Service, map_id: str) -> Snapshot:
    """Room scores and objects in each room of a map, as ROS messages without headers (a blocking read).

    Raises:
        NotFound: there is no such map.
    """
    if not maps.map_exists(service.kb, map_id):
        raise NotFound(f"there is no map {map_id!r}")
    iris = MapIris.of(map_id)
    categories = service.ingestion.room_categories
    asserted = {room.id: room.category for room in maps.read_layout(service.kb, iris).rooms}
    probabilities: dict[str, list[dict[str, Any]]] = {}
    for row in service.kb.select(load_query("vimantic.rosbridge", "room_scores"), {"inferred": NamedNode(iris.inferred)}):
        room = iris.room_id(str(row["room"]))
        if room is not None and room in asserted:
            probabilities.setdefault(room, []).append({"type": categories.label(str(row["category"])), "score": float(row["probability"])})
    rooms = {room: {"id": room, "probabilities": scores} for room, scores in probabilities.items()}

    def room_type(room: str) -> str:
        if probabilities.get(room):
            return str(probabilities[room][0]["type"])
        category = asserted.get(room)
        return categories.label(category) if category else ""

    by_room: dict[str, list[dict[str, Any]]] = {}
    for view in list_objects(service.kb, service.objects, map_id):
        if view.room is not None:
            by_room.setdefault(view.room, []).append(semantic_object(view, room_type(view.room)))
    objects = {room: {"semanticObjects": items} for room, items in by_room.items()}
    return Snapshot(rooms=rooms, objects=objects)


def semantic_object(view: ObjectView, room_type: str) -> dict[str, Any]:
    """A fused object as a `vimantic/SemanticObject` (pose and size in the map frame, REP 103 axes)."""
    x, y, z, w = quaternion_of_yaw(view.box.yaw)
    return {
        "id": view.iri,
        "scores": [{"id": view.category, "score": view.score}],
        "pose": {"position": {"x": view.box.x, "y": view.box.y, "z": view.box.z}, "orientation": {"x": x, "y": y, "z": z, "w": w}},
        "roomId": view.room or "",
        "detections": view.detections,
        "roomType": room_type,
        "size": {"x": view.box.sx, "y": view.box.sy, "z": view.box.sz},
    }


def header(stamp: float, frame_id: str, seq: int, *, ros2: bool = False) -> dict[str, Any]:
    """A `std_msgs/Header`, in ROS 1 spelling or, for a ROS 2 robot, ROS 2's (no seq, `sec`/`nanosec`)."""
    secs = int(stamp)
    nsecs = min(int((stamp - secs) * 1e9), 999_999_999)
    if ros2:
        return {"stamp": {"sec": secs, "nanosec": nsecs}, "frame_id": frame_id}
    return {"seq": seq, "stamp": {"secs": secs, "nsecs": nsecs}, "frame_id": frame_id}


def pose_stamped(x: float, y: float, yaw: float, head: dict[str, Any]) -> dict[str, Any]:
    """A navigation goal as `geometry_msgs/PoseStamped` (the header's frame must be "map")."""
    qx, qy, qz, qw = quaternion_of_yaw(yaw)
    return {"header": head, "pose": {"position": {"x": x, "y": y, "z": 0.0}, "orientation": {"x": qx, "y": qy, "z": qz, "w": qw}}}
