"""The paper's object manager (ViMantic, KBS 2021, Table 2): filter detections, merge them into objects.

Rules, each configurable per map (`kb.records.MapSettings`):
- a detection whose class the ontology does not know is recorded but never becomes an object;
- a detection below the confidence threshold (0.8) or farther than 2 m from the robot is filtered out;
- a detection merges into an existing object of the same class when the nearest points of their boxes are
  at most 0.1 m apart (the nearest such object if several): the object's score becomes the mean score of its
  detections, its box the union of the boxes, its count one more; otherwise it starts a new object;
- an object shows in the map once its count reaches γ = 2 (`ObjectRecord.shown`, recomputed whenever its count or γ
  changes; queries read that flag).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from ingest.geometry import bounding_radius, box_distance, union_box
from ingest.observation import LOW_SCORE, TOO_FAR, UNKNOWN_CATEGORY, FrameView, Observation, Outcome
from ingest.rooms import RoomLocator
from ingest.spatial import GridIndex
from kb.records import LayoutRecord, MapSettings, ObjectRecord


class PaperObjectManager:
    """Fuses observations into objects by the paper's rules, keeping every object of one map in memory.

    >>> from kb.records import Box, LayoutRecord
    >>> manager = PaperObjectManager(MapSettings(), [], 1, RoomLocator(LayoutRecord()))
    >>> seen = Observation("bottle", "vm:Bottle", 0.9, Box(1, 0, 0.7, 0, 0.08, 0.08, 0.25), 1.0, 0.0, "r1")
    >>> manager.fuse(seen), manager.fuse(seen)
    (Outcome(object_number=1, filtered=None), Outcome(object_number=1, filtered=None))
    >>> manager.objects[1].detections
    2
    >>> manager.locate_touched()
    """

    def __init__(self, settings: MapSettings, objects: Iterable[ObjectRecord], next_number: int, rooms: RoomLocator) -> None:
        self.settings = settings
        self.rooms = rooms
        self.objects: dict[int, ObjectRecord] = {}
        self._grid = GridIndex(cell=1.0)
        self.next_number = next_number
        self.touched: set[int] = set()
        """Numbers of the objects changed since the caller last cleared this set."""
        self.merged: dict[int, int] = {}
        """Objects merged into others (the paper's rules never merge objects): always empty."""
        self.aliases: dict[int, int] = {}
        for obj in objects:
            self._index(obj)
            self.next_number = max(self.next_number, obj.number + 1)

    def fuse(self, obs: Observation) -> Outcome:
        """Filter one observation, then merge it into the nearest matching object or start a new one."""
        if obs.class_iri is None:
            return Outcome(None, UNKNOWN_CATEGORY)
        if obs.score < self.settings.min_score:
            return Outcome(None, LOW_SCORE)
        if obs.robot_distance is not None and obs.robot_distance > self.settings.max_distance:
            return Outcome(None, TOO_FAR)
        match = self._nearest_match(obs)
        if match is None:
            return Outcome(self._create(obs))
        n = match.detections
        match.score = (match.score * n + obs.score) / (n + 1)
        match.box = union_box(match.box, obs.box)
        match.detections = n + 1
        match.shown = match.detections >= self.settings.gamma
        match.first_seen = min(match.first_seen, obs.stamp)
        match.last_seen = max(match.last_seen, obs.stamp)
        self._index(match)
        self.touched.add(match.number)
        return Outcome(match.number)

    def begin_frame(self, frame: FrameView) -> None:
        """The paper's rules take no account of frames (no negative evidence)."""

    def end_frame(self) -> None:
        """The paper's rules take no account of frames (no negative evidence)."""

    def apply_settings(self, settings: MapSettings) -> None:
        """Use new settings: every object whose shown flag changes with the new γ is marked touched."""
        self.settings = settings
        for obj in self.objects.values():
            shown = obj.detections >= settings.gamma
            if shown != obj.shown:
                obj.shown = shown
                self.touched.add(obj.number)

    def locate_touched(self) -> None:
        """Assign the touched objects to the rooms holding their centres.

        Done once per batch rather than per detection: an object's room only matters once the batch is stored.
        """
        for number in self.touched:
            obj = self.objects.get(number)
            if obj is not None:
                obj.room = self.rooms.locate(obj.box.x, obj.box.y)

    def remove(self, number: int) -> ObjectRecord:
        """Forget an object (a person removed it); raises KeyError when there is none."""
        obj = self.objects.pop(number)
        self._grid.remove(number)
        self.touched.add(number)
        return obj

    def relocate(self, rooms: RoomLocator, layout: LayoutRecord | None = None) -> None:
        """Use a new layout: every object whose room changes is marked touched."""
        self.rooms = rooms
        for obj in self.objects.values():
            room = rooms.locate(obj.box.x, obj.box.y)
            if room != obj.room:
                obj.room = room
                self.touched.add(obj.number)

    def _nearest_match(self, obs: Observation) -> ObjectRecord | None:
        limit = self.settings.merge_distance
        box = obs.box
        best: tuple[float, int] | None = None
        for number in self._grid.near(obs.class_iri or "", box.x, box.y, bounding_radius(box) + limit):
            obj = self.objects[number]
            b = obj.box
            centre = math.sqrt((b.x - box.x) ** 2 + (b.y - box.y) ** 2 + (b.z - box.z) ** 2)
            if centre - bounding_radius(box) - bounding_radius(b) > limit:
                continue  # the spheres around the boxes are already too far apart
            distance = box_distance(b, box)
            if distance <= limit and (best is None or (distance, number) < best):
                best = (distance, number)
        return None if best is None else self.objects[best[1]]

    def _create(self, obs: Observation) -> int:
        number = self.next_number
        self.next_number += 1
        assert obs.class_iri is not None
        obj = ObjectRecord(
            number=number,
            class_iri=obs.class_iri,
            box=obs.box,
            score=obs.score,
            detections=1,
            first_seen=obs.stamp,
            last_seen=obs.stamp,
            room=None,
            shown=1 >= self.settings.gamma,
        )
        self._index(obj)
        self.touched.add(number)
        return number

    def _index(self, obj: ObjectRecord) -> None:
        self.objects[obj.number] = obj
        b = obj.box
        self._grid.put(obj.number, obj.class_iri, b.x, b.y, math.hypot(b.sx, b.sy) / 2)
