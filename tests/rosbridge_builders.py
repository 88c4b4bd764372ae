"""Builders of the original ViMantic's ROS messages (as rosbridge JSON) for the rosbridge tests."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ingest.rosgeometry import OPEN3D_SIGNS, quaternion_of_yaw
from kb import ntriples as nt
from kb import vocabulary as v
from kb.iris import MapIris
from kb.store import KnowledgeBase


def box_corners(centre: tuple[float, float, float], size: tuple[float, float, float], yaw: float, *, pitch: float = 0.0) -> np.ndarray:
    """The 8 corners, in Open3D order, of a box of `size` (along its heading, across, up) turned by `yaw`.

    Open3D's axes are the camera's (x right, y up, z forward): its y edge is the box's height, which is the
    map's z once placed. `pitch` tilts the box about its heading (a camera that looks down a little).
    """
    local = OPEN3D_SIGNS * (size[0], size[2], size[1])  # Open3D (x, y, z) = (along, up, across)
    local = local[:, [0, 2, 1]]  # -> (along, across, up)
    cp, sp = math.cos(pitch), math.sin(pitch)
    tilt = np.array([[1, 0, 0], [0, cp, -sp], [0, sp, cp]])
    c, s = math.cos(yaw), math.sin(yaw)
    turn = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    return local @ (turn @ tilt).T + centre


def point(x: float, y: float, z: float) -> dict[str, float]:
    return {"x": x, "y": y, "z": z}


def pose(x: float, y: float, z: float, yaw: float) -> dict[str, Any]:
    qx, qy, qz, qw = quaternion_of_yaw(yaw)
    return {"position": point(x, y, z), "orientation": {"x": qx, "y": qy, "z": qz, "w": qw}}


def stamp(secs: int, nsecs: int = 0, *, wrapped: bool = False) -> dict[str, Any]:
    value = {"secs": secs, "nsecs": nsecs}
    return {"data": value} if wrapped else value


def detection_array(secs: int, *objects: tuple[str, float, tuple[float, float, float]], origin: tuple[float, float, float] = (1.0, 1.0, 0.0),
                    wrapped: bool = False, size: tuple[float, float, float] = (0.08, 0.08, 0.25)) -> dict[str, Any]:
    """A `vimantic/DetectionArray`: one box of `size` per (class, score, centre), the camera at `origin` (x, y, yaw)."""
    detections = [
        {"scores": [{"id": name, "score": score}], "corners": [point(*p) for p in box_corners(centre, size, 0.0).tolist()], "occluded_corners": 0}
        for name, score, centre in objects
    ]
    return {"header": {"seq": secs, "stamp": stamp(secs, wrapped=wrapped), "frame_id": "/map"},
            "origin": pose(origin[0], origin[1], 1.2, origin[2]), "detections": detections}


def tf_message(secs: int, *transforms: tuple[str, str, float, float, float]) -> dict[str, Any]:
    """A `tf2_msgs/TFMessage` of (parent, child, x, y, yaw) transforms."""
    items = []
    for parent, child, x, y, yaw in transforms:
        qx, qy, qz, qw = quaternion_of_yaw(yaw)
        items.append({"header": {"stamp": stamp(secs), "frame_id": parent}, "child_frame_id": child,
                      "transform": {"translation": point(x, y, 0.0), "rotation": {"x": qx, "y": qy, "z": qz, "w": qw}}})
    return {"transforms": items}


def insert_room_scores(kb: KnowledgeBase, map_id: str, room: str, scores: dict[str, float]) -> None:
    """Write room-category probabilities as the room reasoning does, into the map's inferred graph."""
    iris = MapIris.of(map_id)

    def job(changes: Any) -> None:
        for category, probability in scores.items():
            subject = nt.iri(f"{iris.inferred}/score/{room}/{category}")
            statements = [
                nt.triple(subject, nt.iri(v.TYPE), nt.iri(v.VM + "CategoryScore")),
                nt.triple(subject, nt.iri(v.VM + "room"), nt.iri(iris.room(room))),
                nt.triple(subject, nt.iri(v.VM + "category"), nt.iri(v.VM + category)),
                nt.triple(subject, nt.iri(v.VM + "probability"), nt.double(probability)),
            ]
            changes.replace(iris.inferred, f"{iris.inferred}/score/{room}/{category}", statements)

    kb.writer.run(job, timeout=30)
