"""What the room models see of a map: its rooms, their objects with scores and counts, and the map's thresholds."""

from __future__ import annotations

from dataclasses import dataclass

from kb import maps
from kb.errors import NotFound
from kb.iris import MapIris
from kb.records import LayoutRecord, MapSettings, ObjectRecord
from kb.store import KnowledgeBase


@dataclass(frozen=True)
class ObjectEvidence:
    """A fused object as evidence: its class, mean score and number of detections."""

    id: int
    iri: str
    class_iri: str
    score: float
    detections: int
    confirmed: bool
    """Shown in the map and trusted: detections >= γ and score >= the map's threshold (vm:ConfirmedObject)."""


@dataclass(frozen=True)
class RoomEvidence:
    id: str
    iri: str
    asserted: str | None
    """The category class the layout asserts, if any."""
    objects: tuple[ObjectEvidence, ...]


@dataclass(frozen=True)
class MapEvidence:
    iris: MapIris
    settings: MapSettings
    rooms: tuple[RoomEvidence, ...]
    objects: tuple[ObjectEvidence, ...]
    """Every object of the map, also those outside any room."""

    def room(self, room_id: str) -> RoomEvidence:
        """The room with this id.

        Raises:
            NotFound: the map has no such room (the message lists the rooms).
        """
        for room in self.rooms:
            if room.id == room_id:
                return room
        known = ", ".join(r.id for r in self.rooms) or "none"
        raise NotFound(f"map {self.iris.map_id!r} has no room {room_id!r}; its rooms are: {known}")


def is_confirmed(obj: ObjectRecord, settings: MapSettings) -> bool:
    """Whether an object counts as confirmed: at least γ detections and a mean score of at least the threshold."""
    return obj.detections >= settings.gamma and obj.score >= settings.min_score


def read_evidence(kb: KnowledgeBase, map_id: str, layout: LayoutRecord | None = None) -> MapEvidence:
    """The rooms and objects of a map, from the store (the layout too, unless given).

    Raises:
        NotFound: there is no such map.
    """
    iris = MapIris.of(map_id)
    if not maps.map_exists(kb, map_id):
        raise NotFound(f"there is no map {map_id!r}")
    settings = maps.read_settings(kb, iris)
    layout = layout if layout is not None else maps.read_layout(kb, iris)
    records = sorted(maps.read_objects(kb, iris), key=lambda o: o.number)
    objects = tuple(
        ObjectEvidence(o.number, iris.object(o.number), o.class_iri, o.score, o.detections, is_confirmed(o, settings)) for o in records
    )
    by_room: dict[str, list[ObjectEvidence]] = {}
    for record, evidence in zip(records, objects):
        if record.room is not None:
            by_room.setdefault(record.room, []).append(evidence)
    rooms = tuple(RoomEvidence(r.id, iris.room(r.id), r.category, tuple(by_room.get(r.id, ()))) for r in layout.rooms)
    return MapEvidence(iris, settings, rooms, objects)
