"""The map layout and settings a client PUTs (DESIGN.md, "Map layout"), validated into records."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, StringConstraints
from shapely import Polygon

from ingest.messages import Camera, Finite
from kb.errors import InvalidInput
from kb.iris import validate_name
from kb.ontology import Vocabulary
from kb.records import DEFAULT, CameraRecord, DoorRecord, LayoutRecord, MapSettings, RoomRecord

RoomId = Annotated[str, StringConstraints(min_length=1, max_length=128, pattern=r"^[^\x00-\x20\x7f]+$")]
Point2 = Annotated[list[Finite], Field(min_length=2, max_length=2)]


class RoomIn(BaseModel):
    model_config = ConfigDict(extra="ignore")
    id: RoomId
    polygon: Annotated[list[Point2], Field(min_length=3, max_length=1000)]
    category: str | None = None


class DoorIn(BaseModel):
    model_config = ConfigDict(extra="ignore")
    rooms: Annotated[list[RoomId], Field(min_length=2, max_length=2)]
    at: Point2


class SettingsIn(BaseModel):
    """The object manager's settings; omitted fields take their defaults (the paper's Table 2 for the first four).

    `mode` "default" fuses with label distributions, association under position noise and existence from evidence
    (`ingest.fusion`); "paper" by the paper's rules exactly. `camera` is the camera of robots that send none.
    """

    model_config = ConfigDict(extra="forbid")
    min_score: Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False)] = 0.8
    max_distance: Annotated[float, Field(gt=0.0, le=1000.0, allow_inf_nan=False)] = 2.0
    merge_distance: Annotated[float, Field(ge=0.0, le=100.0, allow_inf_nan=False)] = 0.1
    gamma: Annotated[int, Field(ge=1, le=1_000_000)] = 2
    mode: Literal["default", "paper"] = DEFAULT
    existence_threshold: Annotated[float, Field(gt=0.0, lt=1.0, allow_inf_nan=False)] = 0.8
    fusion_min_score: Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False)] = 0.4
    fusion_max_distance: Annotated[float, Field(gt=0.0, le=1000.0, allow_inf_nan=False)] = 4.0
    negative_evidence: bool = True
    camera: Camera | None = None

    def to_record(self) -> MapSettings:
        camera = None if self.camera is None else CameraRecord(
            self.camera.yaw, self.camera.z, self.camera.hfov, self.camera.vfov, self.camera.min_range, self.camera.max_range
        )
        return MapSettings(
            self.min_score, self.max_distance, self.merge_distance, self.gamma, self.mode, self.existence_threshold,
            self.fusion_min_score, self.fusion_max_distance, self.negative_evidence, camera,
        )


class LayoutIn(BaseModel):
    """`{"map": "anto", "rooms": [...], "doors": [...], "settings": {...}}`; `map` is optional (the URL names it)."""

    model_config = ConfigDict(extra="ignore")
    map: str | None = None
    rooms: Annotated[list[RoomIn], Field(max_length=1000)] = []
    doors: Annotated[list[DoorIn], Field(max_length=5000)] = []
    settings: SettingsIn | None = None


def layout_record(layout: LayoutIn, room_categories: Vocabulary) -> LayoutRecord:
    """Check a layout's geometry and references and resolve its room categories.

    Raises:
        InvalidInput: a duplicate room id, an invalid polygon, a door to an unknown room, an unknown category.
    """
    rooms: list[RoomRecord] = []
    seen: set[str] = set()
    for room in layout.rooms:
        validate_name("room id", room.id)
        if room.id in seen:
            raise InvalidInput(f"room id {room.id!r} appears twice; room ids must be unique")
        seen.add(room.id)
        polygon = Polygon([tuple(p) for p in room.polygon])
        if not polygon.is_valid or polygon.area <= 0:
            raise InvalidInput(f"room {room.id!r}: the polygon must be simple (not self-intersecting) with a positive area")
        category = None
        if room.category is not None:
            category = room_categories.resolve(room.category)
            if category is None:
                hint = ", ".join(room_categories.suggest(room.category)) or ", ".join(room_categories.labels)
                raise InvalidInput(f"room {room.id!r}: unknown room category {room.category!r}; did you mean: {hint}")
        rooms.append(RoomRecord(id=room.id, polygon=tuple((float(x), float(y)) for x, y in room.polygon), category=category))
    doors = []
    for door in layout.doors:
        for rid in door.rooms:
            if rid not in seen:
                raise InvalidInput(f"a door at {door.at} connects room {rid!r}, which the layout does not have")
        if door.rooms[0] == door.rooms[1]:
            raise InvalidInput(f"a door at {door.at} connects room {door.rooms[0]!r} to itself")
        doors.append(DoorRecord(rooms=(door.rooms[0], door.rooms[1]), at=(float(door.at[0]), float(door.at[1]))))
    return LayoutRecord(rooms=tuple(rooms), doors=tuple(doors))
