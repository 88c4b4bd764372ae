"""Records <-> statements, in one place.

Writers get N-Triples lines (see `kb.ntriples`) for the map graph; readers run the `.rq` files in
`kb/sparql/` and rebuild records. Detections are kept to six statements (seven with a class distribution)
because each statement a detection costs is ingest throughput lost; their box is one packed literal.
"""

from __future__ import annotations

import json
from functools import lru_cache

from shapely import Polygon, wkt

from kb import ntriples as nt
from kb import vocabulary as v
from kb.iris import MapIris
from kb.records import (
    PAPER,
    Box,
    CameraRecord,
    DetectionRecord,
    DoorRecord,
    FrameRecord,
    LayoutRecord,
    MapSettings,
    ObjectRecord,
    Pose,
    RobotRecord,
    RoomRecord,
)

_T = nt.iri(v.TYPE)
_LABEL = nt.iri(v.LABEL)
_X, _Y, _Z, _YAW = (nt.iri(p) for p in (v.X, v.Y, v.Z, v.YAW))
_SX, _SY, _SZ = (nt.iri(p) for p in (v.SIZE_X, v.SIZE_Y, v.SIZE_Z))
_SCORE = nt.iri(v.SCORE)
_DETECTION = nt.iri(v.DETECTION)
_FRAME = nt.iri(v.FRAME)
_IN_FRAME = nt.iri(v.IN_FRAME)
_DETECTED_LABEL = nt.iri(v.DETECTED_LABEL)
_BOX = nt.iri(v.BOX)
_SCORES = nt.iri(v.SCORES)
_IS_PART_OF = nt.iri(v.IS_PART_OF)
_FILTERED_OUT = nt.iri(v.FILTERED_OUT)
_SEQ = nt.iri(v.SEQ)
_POSE = nt.iri(v.POSE)
_RESULT_TIME = nt.iri(v.RESULT_TIME)
_ATTRIBUTED = nt.iri(v.WAS_ATTRIBUTED_TO)
_CAMERA = nt.iri(v.CAMERA)
_ARRIVAL = nt.iri(v.ARRIVAL)
_SHOWN = nt.iri(v.SHOWN)
_EXISTENCE = nt.iri(v.EXISTENCE)
_CATEGORIES = nt.iri(v.CATEGORY_DISTRIBUTION)
_FUSION_STATE = nt.iri(v.FUSION_STATE)
_N_DETECTIONS = nt.iri(v.N_DETECTIONS)
_BEHIND = nt.iri(v.OBJECTS_BEHIND)


def pack_numbers(*values: float) -> str:
    """Numbers as one space-separated literal, at 0.1 mm / 0.1 mrad resolution."""
    return " ".join(f"{value:.4f}" for value in values)


def unpack_box(text: str) -> Box:
    """The Box of a `vm:box` literal."""
    x, y, z, yaw, sx, sy, sz = (float(t) for t in text.split())
    return Box(x, y, z, yaw, sx, sy, sz)


def unpack_pose(text: str) -> Pose:
    """The Pose of a `vm:pose` literal."""
    x, y, z, yaw = (float(t) for t in text.split())
    return Pose(x, y, z, yaw)


def pack_camera(camera: CameraRecord) -> str:
    """A `vm:camera` literal: yaw z hfov vfov min_range max_range."""
    return pack_numbers(camera.yaw, camera.z, camera.hfov, camera.vfov, camera.min_range, camera.max_range)


def unpack_camera(text: str) -> CameraRecord:
    """The CameraRecord of a `vm:camera` literal."""
    yaw, z, hfov, vfov, near, far = (float(t) for t in text.split())
    return CameraRecord(yaw, z, hfov, vfov, near, far)


def quantise_box(box: Box) -> Box:
    """The box exactly as `vm:box` stores it (0.1 mm, 0.1 mrad), so that fusing it live and re-fusing it from the
    store give the same result. `round` and the `.4f` formatting of `pack_numbers` both round correctly.

    >>> quantise_box(Box(1.23456, 0.0, 0.0, 0.0, 0.1, 0.1, 0.1)).x
    1.2346
    """
    return Box(
        round(box.x, 4), round(box.y, 4), round(box.z, 4), round(box.yaw, 4), round(box.sx, 4), round(box.sy, 4), round(box.sz, 4)
    )


def quantise_pose(pose: Pose) -> Pose:
    """The pose exactly as `vm:pose` stores it."""
    return Pose(round(pose.x, 4), round(pose.y, 4), round(pose.z, 4), round(pose.yaw, 4))


def quantise_camera(camera: CameraRecord) -> CameraRecord:
    """The camera exactly as `vm:camera` stores it."""
    return CameraRecord(*(round(value, 4) for value in (camera.yaw, camera.z, camera.hfov, camera.vfov, camera.min_range, camera.max_range)))


def quantise_stamp(stamp: float) -> float:
    """The time stamp exactly as an xsd:dateTime literal (microseconds) stores it."""
    text = nt.datetime_from_stamp(stamp)
    return nt.stamp_from_datetime(text[1 : text.index('"', 1)])


# ---------------------------------------------------------------------------------------------- writing
def house_statements(iris: MapIris) -> list[str]:
    """The house node of a new map (its rooms are linked by `layout_statements`)."""
    house = nt.iri(iris.house)
    return [
        nt.triple(house, _T, nt.iri(v.HOUSE)),
        nt.triple(house, _LABEL, nt.string(iris.map_id)),
        nt.triple(house, nt.iri(v.SETTINGS), nt.iri(iris.settings)),
    ]


def settings_statements(iris: MapIris, settings: MapSettings) -> list[str]:
    """The statements of the map's settings node (replaced as a whole)."""
    node = nt.iri(iris.settings)
    return [
        nt.triple(node, _T, nt.iri(v.MAP_SETTINGS)),
        nt.triple(node, nt.iri(v.MIN_SCORE), nt.double(settings.min_score)),
        nt.triple(node, nt.iri(v.MAX_DISTANCE), nt.double(settings.max_distance)),
        nt.triple(node, nt.iri(v.MERGE_DISTANCE), nt.double(settings.merge_distance)),
        nt.triple(node, nt.iri(v.GAMMA), nt.integer(settings.gamma)),
        nt.triple(node, nt.iri(v.FUSION_MODE), nt.string(settings.mode)),
        nt.triple(node, nt.iri(v.EXISTENCE_THRESHOLD), nt.double(settings.existence_threshold)),
        nt.triple(node, nt.iri(v.FUSION_MIN_SCORE), nt.double(settings.fusion_min_score)),
        nt.triple(node, nt.iri(v.FUSION_MAX_DISTANCE), nt.double(settings.fusion_max_distance)),
        nt.triple(node, nt.iri(v.NEGATIVE_EVIDENCE), nt.boolean(settings.negative_evidence)),
    ] + ([] if settings.camera is None else [nt.triple(node, _CAMERA, nt.string(pack_camera(settings.camera)))])


def counter_statements(iris: MapIris, next_object: int, next_arrival: int | None = None, *, objects_behind: bool = False) -> list[str]:
    """The statements of the map's counters (replaced as a whole): the next object number, the next arrival, and
    `vm:objectsBehind true` while some objects' stored values lag their detections (see `object_count_statements`)."""
    node = nt.iri(iris.counters)
    lines = [nt.triple(node, nt.iri(v.NEXT_OBJECT), nt.integer(next_object))]
    if next_arrival is not None:
        lines.append(nt.triple(node, nt.iri(v.NEXT_ARRIVAL), nt.integer(next_arrival)))
    if objects_behind:
        lines.append(nt.triple(node, _BEHIND, nt.boolean(True)))
    return lines


def layout_statements(iris: MapIris, layout: LayoutRecord) -> list[str]:
    house = nt.iri(iris.house)
    lines: list[str] = []
    for room in layout.rooms:
        node = nt.iri(iris.room(room.id))
        lines += [
            nt.triple(house, nt.iri(v.HAS_ROOM), node),
            nt.triple(node, _T, nt.iri(v.ROOM)),
            nt.triple(node, _LABEL, nt.string(room.id)),
            nt.triple(node, nt.iri(v.AS_WKT), nt.typed(Polygon(room.polygon).wkt, v.WKT_LITERAL)),
        ]
        if room.category is not None:
            lines.append(nt.triple(node, _T, nt.iri(room.category)))
    for index, door in enumerate(layout.doors):
        node = nt.iri(iris.door(index))
        lines += [
            nt.triple(node, _T, nt.iri(v.DOOR)),
            nt.triple(node, nt.iri(v.CONNECTS), nt.iri(iris.room(door.rooms[0]))),
            nt.triple(node, nt.iri(v.CONNECTS), nt.iri(iris.room(door.rooms[1]))),
            nt.triple(node, _X, nt.double(door.at[0])),
            nt.triple(node, _Y, nt.double(door.at[1])),
        ]
    return lines


def object_statements(iris: MapIris, obj: ObjectRecord) -> list[str]:
    node = nt.iri(iris.object(obj.number))
    box = obj.box
    lines = [
        nt.triple(node, _T, nt.iri(obj.class_iri)),
        nt.triple(node, _X, nt.double(box.x)),
        nt.triple(node, _Y, nt.double(box.y)),
        nt.triple(node, _Z, nt.double(box.z)),
        nt.triple(node, _YAW, nt.double(box.yaw)),
        nt.triple(node, _SX, nt.double(box.sx)),
        nt.triple(node, _SY, nt.double(box.sy)),
        nt.triple(node, _SZ, nt.double(box.sz)),
        nt.triple(node, _SCORE, nt.double(obj.score)),
        nt.triple(node, _N_DETECTIONS, nt.integer(obj.detections)),
        nt.triple(node, nt.iri(v.FIRST_SEEN), nt.datetime_from_stamp(obj.first_seen)),
        nt.triple(node, nt.iri(v.LAST_SEEN), nt.datetime_from_stamp(obj.last_seen)),
        nt.triple(node, _SHOWN, nt.boolean(obj.shown)),
    ]
    if obj.room is not None:
        lines.append(nt.triple(node, nt.iri(v.LOCATED_IN), nt.iri(iris.room(obj.room))))
    if obj.existence is not None:
        lines.append(nt.triple(node, _EXISTENCE, nt.double(obj.existence)))
    if obj.categories is not None:
        lines.append(nt.triple(node, _CATEGORIES, nt.string(json.dumps(obj.categories, separators=(",", ":")))))
    if obj.state is not None:
        lines.append(nt.triple(node, _FUSION_STATE, nt.string(obj.state)))
    return lines


def object_count_statements(iris: MapIris, written: list[str], number: int, detections: int) -> list[str]:
    """`written` (an object's statements as last written whole by `object_statements`) with its `vm:nDetections`
    set to `detections`: what a coalesced write stores, so that the count always equals the detections `vm:isPartOf`
    the object while its other values wait for the next whole write.

    >>> from dataclasses import replace
    >>> iris = MapIris.of("m")
    >>> obj = ObjectRecord(3, v.VM + "Cup", Box(1, 2, 0.8, 0, 0.1, 0.1, 0.1), 0.9, 2, 0.0, 1.0)
    >>> lines = object_count_statements(iris, object_statements(iris, obj), 3, 5)
    >>> [line for line in lines if "nDetections" in line] == [object_statements(iris, replace(obj, detections=5))[9]]
    True
    """
    prefix = f"{nt.iri(iris.object(number))} {_N_DETECTIONS} "
    count = nt.triple(nt.iri(iris.object(number)), _N_DETECTIONS, nt.integer(detections))
    return [count if line.startswith(prefix) else line for line in written]


def frame_statements(iris: MapIris, frame: FrameRecord) -> list[str]:
    node = nt.iri(iris.frame(frame.robot, frame.seq))
    lines = [
        nt.triple(node, _T, _FRAME),
        nt.triple(node, _ATTRIBUTED, nt.iri(iris.robot(frame.robot))),
        nt.triple(node, _SEQ, nt.integer(frame.seq)),
        nt.triple(node, _RESULT_TIME, nt.datetime_from_stamp(frame.stamp)),
    ]
    if frame.pose is not None:
        p = frame.pose
        lines.append(nt.triple(node, _POSE, nt.string(pack_numbers(p.x, p.y, p.z, p.yaw))))
    if frame.arrival is not None:
        lines.append(nt.triple(node, _ARRIVAL, nt.integer(frame.arrival)))
    if frame.camera is not None:
        lines.append(nt.triple(node, _CAMERA, nt.string(pack_camera(frame.camera))))
    return lines


def detection_statements(iris: MapIris, det: DetectionRecord) -> list[str]:
    node = nt.iri(iris.detection(det.robot, det.seq, det.index))
    b = det.box
    lines = [
        nt.triple(node, _T, _DETECTION),
        nt.triple(node, _IN_FRAME, nt.iri(iris.frame(det.robot, det.seq))),
        nt.triple(node, _DETECTED_LABEL, nt.string(det.label)),
        nt.triple(node, _SCORE, nt.double(det.score)),
        nt.triple(node, _BOX, nt.string(pack_numbers(b.x, b.y, b.z, b.yaw, b.sx, b.sy, b.sz))),
    ]
    if det.object_number is not None:
        lines.append(nt.triple(node, _IS_PART_OF, nt.iri(iris.object(det.object_number))))
    else:
        lines.append(nt.triple(node, _FILTERED_OUT, nt.string(det.filtered or "unassigned")))
    if det.scores is not None:
        lines.append(nt.triple(node, _SCORES, nt.string(det.scores)))
    return lines


def detection_link_statement(iris: MapIris, robot: str, seq: int, index: int, object_number: int | None, filtered: str | None) -> str:
    """The one statement that says what became of a detection (part of an object, or filtered and why)."""
    node = nt.iri(iris.detection(robot, seq, index))
    if object_number is not None:
        return nt.triple(node, _IS_PART_OF, nt.iri(iris.object(object_number)))
    return nt.triple(node, _FILTERED_OUT, nt.string(filtered or "unassigned"))


def robot_statements(iris: MapIris, robot: RobotRecord) -> list[str]:
    node = nt.iri(iris.robot(robot.name))
    lines = [nt.triple(node, _T, nt.iri(v.ROBOT)), nt.triple(node, _LABEL, nt.string(robot.name))]
    if robot.pose is not None:
        p = robot.pose
        lines += [
            nt.triple(node, _X, nt.double(p.x)),
            nt.triple(node, _Y, nt.double(p.y)),
            nt.triple(node, _Z, nt.double(p.z)),
            nt.triple(node, _YAW, nt.double(p.yaw)),
        ]
    if robot.last_seen is not None:
        lines.append(nt.triple(node, nt.iri(v.LAST_SEEN), nt.datetime_from_stamp(robot.last_seen)))
    if robot.camera is not None:
        lines.append(nt.triple(node, _CAMERA, nt.string(pack_camera(robot.camera))))
    return lines


def scores_json(scores: dict[str, float] | None) -> str | None:
    """A detection's class distribution as compact JSON, or None."""
    return None if not scores else json.dumps(scores, separators=(",", ":"), sort_keys=True)


# ---------------------------------------------------------------------------------------------- reading
def settings_from_row(row: dict[str, object] | None) -> MapSettings:
    """The settings of a `map_settings.rq` row. A map stored before fusion modes existed has no `vm:fusionMode`:
    its objects were fused by the paper's rules, so it stays in paper mode."""
    if row is None:
        return MapSettings()
    defaults = MapSettings()

    def number(key: str, default: float) -> float:
        value = row.get(key)  # type: ignore[union-attr]
        return default if value is None else float(value)  # type: ignore[arg-type]

    negative = row.get("negativeEvidence")
    camera = row.get("camera")
    return MapSettings(
        min_score=float(row["minScore"]),  # type: ignore[arg-type]
        max_distance=float(row["maxDistance"]),  # type: ignore[arg-type]
        merge_distance=float(row["mergeDistance"]),  # type: ignore[arg-type]
        gamma=int(row["gamma"]),  # type: ignore[call-overload]
        mode=PAPER if row.get("mode") is None else str(row["mode"]),
        existence_threshold=number("existenceThreshold", defaults.existence_threshold),
        fusion_min_score=number("fusionMinScore", defaults.fusion_min_score),
        fusion_max_distance=number("fusionMaxDistance", defaults.fusion_max_distance),
        negative_evidence=defaults.negative_evidence if negative is None else _flag(negative),
        camera=None if camera is None else unpack_camera(str(camera)),
    )


def room_from_row(iris: MapIris, row: dict[str, object]) -> RoomRecord:
    category = row.get("category")
    return _room(str(row["label"]), str(row["wkt"]), str(category) if category else None)


@lru_cache(maxsize=4096)
def _room(label: str, text: str, category: str | None) -> RoomRecord:
    """A room from its stored statements (cached: every path query reads the layout, which rarely changes, and
    parsing its WKT costs more than the query)."""
    shape = wkt.loads(text)
    coords = tuple((float(x), float(y)) for x, y in list(shape.exterior.coords)[:-1])
    return RoomRecord(id=label, polygon=coords, category=category)


def object_from_row(iris: MapIris, row: dict[str, object]) -> ObjectRecord:
    number = iris.object_number(str(row["object"]))
    if number is None:
        raise ValueError(f"not an object IRI of map {iris.map_id}: {row['object']}")
    room = row.get("room")
    return ObjectRecord(
        number=number,
        class_iri=str(row["class"]),
        box=Box(*(float(row[k]) for k in ("x", "y", "z", "yaw", "sizeX", "sizeY", "sizeZ"))),  # type: ignore[arg-type]
        score=float(row["score"]),  # type: ignore[arg-type]
        detections=int(row["nDetections"]),  # type: ignore[call-overload]
        first_seen=nt.stamp_from_datetime(str(row["firstSeen"])),
        last_seen=nt.stamp_from_datetime(str(row["lastSeen"])),
        room=iris.room_id(str(room)) if room else None,
        shown=_flag(row.get("shown")),
        existence=None if row.get("existence") is None else float(row["existence"]),  # type: ignore[arg-type]
        categories=None if row.get("categories") is None else json.loads(str(row["categories"])),
        state=None if row.get("state") is None else str(row["state"]),
    )


def _flag(value: object) -> bool:
    """An xsd:boolean as `kb.store.python_value` reads it back (a bool; its lexical form from other readers)."""
    return value is True or str(value) in ("true", "1")
