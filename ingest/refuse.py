"""Re-fusion: a map's objects rebuilt from its stored detections and frames, after a change of mode or parameters.

Every detection is stored with its frame (robot, stamp, pose, camera, and the order the map received it), exactly as
fusion saw it (`kb.mapping.quantise_*`), so replaying the frames in arrival order through a fresh object manager gives
what live ingestion of the same stream gives: the same objects, numbered the same, with the same detections in each.
`refuse_map` then replaces the map's objects and rewrites the link of every detection whose fate changed; `replay`
with `until` answers "as of" questions (the map as it was at a time, from the frames stamped up to it).

Detections a person removed with their object (`vm:filteredOut "removed"`) stay removed and are not replayed; the
equality with live ingestion holds for maps where nothing was removed.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace

from pyoxigraph import NamedNode

from ingest.fusion import FusionContext
from ingest.managers import ObjectManager, make_manager
from ingest.map_state import MapState
from ingest.observation import REMOVED, FrameView, Observation, Outcome
from kb import mapping, maps
from kb import ntriples as nt
from kb.changes import ChangeSet
from kb.errors import InvalidInput, NotFound
from kb.iris import MapIris
from kb.records import FUSION_MODES, Box, CameraRecord, LayoutRecord, MapSettings, ObjectRecord, Pose
from kb.store import KnowledgeBase


@dataclass(frozen=True, slots=True)
class StoredDetection:
    index: int
    label: str
    score: float
    box: Box
    scores: str | None
    object_number: int | None
    reason: str | None


@dataclass(slots=True)
class StoredFrame:
    robot: str
    seq: int
    stamp: float
    pose: Pose | None
    camera: CameraRecord | None
    arrival: int | None
    detections: list[StoredDetection] = field(default_factory=list)


@dataclass
class Replay:
    """What a replay made: the object manager at the end, and what became of each detection."""

    manager: ObjectManager
    outcomes: dict[tuple[str, int, int], Outcome]
    frames: int = 0
    detections: int = 0
    fused: int = 0
    filtered: dict[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class RefuseReport:
    map_id: str
    mode: str
    frames: int
    detections: int
    fused: int
    filtered: dict[str, int]
    objects: int
    shown: int
    relinked: int
    """Detections whose object (or reason for none) changed."""


def read_history(kb: KnowledgeBase, iris: MapIris) -> list[StoredFrame]:
    """The map's detections frames with their detections, in the order the map received them."""
    graph = {"graph": NamedNode(iris.graph)}
    frames: dict[str, StoredFrame] = {}
    for row in kb.select_named("ingest", "replay_frames", graph):
        robot = iris.robot_name(str(row["robot"]))
        if robot is None:
            continue
        frames[str(row["frame"])] = StoredFrame(
            robot=robot,
            seq=int(row["seq"]),
            stamp=nt.stamp_from_datetime(str(row["time"])),
            pose=None if row["pose"] is None else mapping.unpack_pose(str(row["pose"])),
            camera=None if row["camera"] is None else mapping.unpack_camera(str(row["camera"])),
            arrival=None if row["arrival"] is None else int(row["arrival"]),
        )
    for row in kb.select_named("ingest", "replay_detections", graph):
        frame = frames.get(str(row["frame"]))
        if frame is None:
            continue
        _, _, index = iris.detection_key(str(row["detection"]))
        frame.detections.append(
            StoredDetection(
                index=index,
                label=str(row["label"]),
                score=float(row["score"]),
                box=mapping.unpack_box(str(row["box"])),
                scores=None if row["scores"] is None else str(row["scores"]),
                object_number=None if row["object"] is None else iris.object_number(str(row["object"])),
                reason=None if row["reason"] is None else str(row["reason"]),
            )
        )
    ordered = sorted(frames.values(), key=lambda f: (f.arrival is None, f.arrival or 0, f.stamp, f.robot, f.seq))
    for frame in ordered:
        frame.detections.sort(key=lambda d: d.index)
    return ordered


def replay(
    history: list[StoredFrame], settings: MapSettings, layout: LayoutRecord, context: FusionContext, *, until: float | None = None
) -> Replay:
    """Fuse `history` afresh with `settings` (only the frames stamped up to `until`, when given)."""
    manager = make_manager(settings, [], 1, layout, context)
    result = Replay(manager, {})
    resolve = context.objects.resolve
    for frame in history:
        if until is not None and frame.stamp > until:
            continue
        result.frames += 1
        pose = frame.pose
        manager.begin_frame(FrameView(frame.robot, frame.seq, frame.stamp, pose, frame.camera))
        for det in frame.detections:
            key = (frame.robot, frame.seq, det.index)
            result.detections += 1
            if det.reason == REMOVED:
                outcome = Outcome(None, REMOVED)
            else:
                box = det.box
                distance = None if pose is None else math.hypot(box.x - pose.x, box.y - pose.y)
                scores = None if det.scores is None else json.loads(det.scores)
                obs = Observation(det.label, resolve(det.label), det.score, box, distance, frame.stamp, frame.robot, scores)
                outcome = manager.fuse(obs)
            result.outcomes[key] = outcome
            if outcome.is_fused:
                result.fused += 1
            else:
                reason = outcome.filtered or "?"
                result.filtered[reason] = result.filtered.get(reason, 0) + 1
        manager.end_frame()
    manager.locate_touched()
    aliases = manager.aliases
    if aliases:
        result.outcomes = {k: Outcome(aliases.get(o.object_number, o.object_number), o.filtered) if o.object_number in aliases else o
                           for k, o in result.outcomes.items()}
    return result


def refuse_map(kb: KnowledgeBase, state: MapState, changes: ChangeSet, mode: str | None = None) -> RefuseReport:
    """Rebuild a map's objects from its detections (in a write job), with its settings, or in `mode`.

    Raises:
        InvalidInput: an unknown mode.
    """
    if mode is not None and mode not in FUSION_MODES:
        raise InvalidInput(f"unknown fusion mode {mode!r}; expected one of {', '.join(FUSION_MODES)}")
    assert state.context is not None
    iris, graph = state.iris, state.iris.graph
    settings = state.settings if mode is None else replace(state.settings, mode=mode)
    history = read_history(kb, iris)
    result = replay(history, settings, state.layout, state.context)
    manager = result.manager
    if settings != state.settings:
        changes.replace(graph, iris.settings, mapping.settings_statements(iris, settings))
    for number in set(state.manager.objects) - set(manager.objects):
        changes.replace(graph, iris.object(number), [])
    for number, obj in manager.objects.items():
        changes.replace(graph, iris.object(number), mapping.object_statements(iris, obj))
    relinked = 0
    for frame in history:
        for det in frame.detections:
            outcome = result.outcomes[(frame.robot, frame.seq, det.index)]
            if (det.object_number, det.reason) == (outcome.object_number, outcome.filtered):
                continue
            relinked += 1
            if det.object_number is not None or det.reason is not None:
                old = mapping.detection_link_statement(iris, frame.robot, frame.seq, det.index, det.object_number, det.reason)
                changes.delete(graph, [old])
            new = mapping.detection_link_statement(iris, frame.robot, frame.seq, det.index, outcome.object_number, outcome.filtered)
            changes.insert(graph, [new])
    changes.replace(graph, iris.counters, mapping.counter_statements(iris, manager.next_number, state.next_arrival))
    state.settings = settings
    state.manager = manager
    state.counter_written = manager.next_number
    state.arrival_written = state.next_arrival
    manager.touched.clear()
    return RefuseReport(
        iris.map_id, settings.mode, result.frames, result.detections, result.fused, result.filtered,
        len(manager.objects), sum(1 for o in manager.objects.values() if o.shown), relinked,
    )


def objects_as_of(kb: KnowledgeBase, context: FusionContext, map_id: str, stamp: float) -> list[ObjectRecord]:
    """The map's objects as fusion had them with the frames stamped up to `stamp` (the map's current settings).

    Raises:
        NotFound: no such map.
    """
    iris = MapIris.of(map_id)
    if not maps.map_exists(kb, map_id):
        raise NotFound(f"there is no map {map_id!r}")
    settings, layout = maps.read_settings(kb, iris), maps.read_layout(kb, iris)
    result = replay(read_history(kb, iris), settings, layout, context, until=stamp)
    return sorted(result.manager.objects.values(), key=lambda o: o.number)
