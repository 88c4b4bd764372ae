"""Applying a batch of validated messages to a map: deduplicate, place, fuse, and record the changes.

Runs inside a write job (see `ingest.service`): it mutates the map's in-memory state and fills the job's
change set; the writer commits both together or the state is reloaded.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

from pyoxigraph import NamedNode

from ingest.frames import compose
from ingest.map_state import MapState
from ingest.messages import DetectionsMessage, LocalizationMessage
from ingest.observation import FrameView, Observation
from ingest.parse import IngestMessage, Rejected
from kb import mapping
from kb.changes import ChangeSet
from kb.errors import InvalidInput
from kb.queryfiles import load_query
from kb.store import KnowledgeBase
from kb.ontology import Vocabulary
from kb.records import Box, CameraRecord, DetectionRecord, FrameRecord, Pose, RobotRecord


@dataclass
class BatchReport:
    """What became of a batch: counts by outcome, and the messages refused with why."""

    accepted: int = 0
    duplicates: int = 0
    rejected: list[Rejected] = field(default_factory=list)
    detections: int = 0
    fused: int = 0
    filtered: dict[str, int] = field(default_factory=dict)
    objects_created: int = 0
    objects_touched: set[int] = field(default_factory=set)
    robots_touched: set[str] = field(default_factory=set)


class BatchRejected(InvalidInput):
    """Some messages of a batch cannot be applied and the caller asked for all or nothing."""

    def __init__(self, rejected: list[Rejected]) -> None:
        self.rejected = rejected
        first = rejected[0]
        more = f" (and {len(rejected) - 1} more)" if len(rejected) > 1 else ""
        super().__init__(f"message {first.index}: {first.error}{more}; nothing was written")


def _pose(p: object) -> Pose:
    return Pose(p.x, p.y, p.z, p.yaw)  # type: ignore[attr-defined]


def check_batch(state: MapState, messages: list[tuple[int, IngestMessage]]) -> list[Rejected]:
    """The messages that cannot be placed in the map: robot-frame detections of a robot with no known pose."""
    known = {name for name, robot in state.robots.items() if robot.pose is not None}
    rejected = []
    for index, message in messages:
        if isinstance(message, LocalizationMessage) or message.robot_pose is not None:
            known.add(message.robot)
        elif message.frame == "robot" and message.detections and message.robot not in known:
            rejected.append(
                Rejected(index, f"detections in the robot frame need robot_pose or an earlier localization of robot {message.robot!r}")
            )
    return rejected


def apply_batch(
    state: MapState,
    objects: Vocabulary,
    messages: list[tuple[int, IngestMessage]],
    changes: ChangeSet,
    *,
    rejected: list[Rejected] | None = None,
    partial: bool = False,
    kb: KnowledgeBase | None = None,
    coalesce: bool = False,
) -> BatchReport:
    """Apply `messages` (in order) to the map and record the statements to commit in `changes`.

    Args:
        rejected: messages already refused by parsing; with `partial` False any refusal refuses the batch.
        partial: apply the messages that can be applied and report the others, instead of all or nothing.
        kb: the store, to relink the committed detections of objects that fusion merged into others.
        coalesce: other clients' batches of the map are under way: objects written whole a moment ago get only their
            count (see `ingest.object_writes`); False writes every touched and every lagging object whole.

    Raises:
        BatchRejected: something was refused and `partial` is False; nothing was changed.
    """
    refused = sorted([*(rejected or []), *check_batch(state, messages)], key=lambda r: r.index)
    if refused and not partial:
        raise BatchRejected(refused)
    refused_at = {r.index for r in refused}
    report = BatchReport(rejected=refused)
    graph = state.iris.graph
    robots_touched: set[str] = set()
    manager = state.manager
    manager.touched.clear()
    manager.merged.clear()
    batch_seen: set[tuple[str, int]] = set()
    records: list[DetectionRecord] = []
    for index, message in messages:
        if index in refused_at:
            continue
        key = (message.robot, message.seq)
        if state.is_duplicate(*key) or key in batch_seen:
            report.duplicates += 1
            continue
        batch_seen.add(key)
        report.accepted += 1
        robot = state.robots.setdefault(message.robot, RobotRecord(name=message.robot))
        robots_touched.add(message.robot)
        if isinstance(message, LocalizationMessage):
            pose = _pose(message.pose)
            _update_robot(robot, pose, message.stamp)
            changes.insert(graph, mapping.frame_statements(state.iris, FrameRecord(message.robot, message.seq, message.stamp, pose)))
            continue
        pose = _pose(message.robot_pose) if message.robot_pose is not None else robot.pose
        if message.robot_pose is not None:
            _update_robot(robot, pose, message.stamp)  # type: ignore[arg-type]
        else:
            robot.last_seen = max(robot.last_seen or message.stamp, message.stamp)
        if message.camera is not None:
            c = message.camera
            robot.camera = mapping.quantise_camera(CameraRecord(c.yaw, c.z, c.hfov, c.vfov, c.min_range, c.max_range))
        camera = robot.camera if robot.camera is not None else state.settings.camera
        # Fusion sees each value exactly as the store keeps it, so that re-fusing from the store gives the same map.
        pose = None if pose is None else mapping.quantise_pose(pose)
        camera = None if camera is None else mapping.quantise_camera(camera)
        stamp = mapping.quantise_stamp(message.stamp)
        frame = FrameRecord(message.robot, message.seq, message.stamp, pose, state.next_arrival, camera)
        state.next_arrival += 1
        changes.insert(graph, mapping.frame_statements(state.iris, frame))
        manager.begin_frame(FrameView(message.robot, message.seq, stamp, pose, camera))
        _fuse_detections(state, objects, message, pose, stamp, records, report)
        manager.end_frame()
    _record_detections(state, records, changes, kb)
    manager.locate_touched()
    caught_up = state.writes.record(state.iris, changes, manager.objects, manager.touched, coalesce=coalesce, now=time.monotonic())
    report.objects_touched = manager.touched | caught_up
    report.robots_touched = robots_touched
    for name in robots_touched:
        changes.replace(graph, state.iris.robot(name), mapping.robot_statements(state.iris, state.robots[name]))
    report.objects_created = manager.next_number - state.counter_written
    write_counters(state, changes)
    for robot_name, seq in batch_seen:
        state.seen.setdefault(robot_name, set()).add(seq)
    return report


def write_counters(state: MapState, changes: ChangeSet) -> None:
    """Record the map's counters (and whether objects lag their detections) when they differ from what is stored."""
    writes = state.writes
    behind = bool(writes.behind)
    if state.manager.next_number != state.counter_written or state.next_arrival != state.arrival_written or behind != writes.marked:
        lines = mapping.counter_statements(state.iris, state.manager.next_number, state.next_arrival, objects_behind=behind)
        changes.replace(state.iris.graph, state.iris.counters, lines)
        state.counter_written = state.manager.next_number
        state.arrival_written = state.next_arrival
        writes.marked = behind


def catch_up_objects(state: MapState, changes: ChangeSet) -> set[int]:
    """Write whole every object whose stored values lag (the map is quiet, or the store closes); returns their
    numbers."""
    caught_up = state.writes.record(state.iris, changes, state.manager.objects, set(), coalesce=False, now=time.monotonic())
    write_counters(state, changes)
    return caught_up


def flush_objects(state: MapState, changes: ChangeSet) -> set[int]:
    """Write whole every object whose stored values lag (before a job that writes objects by other means: a new
    layout or settings, a removal, a re-fusion); returns their numbers."""
    flushed = state.writes.flush(state.iris, changes, state.manager.objects, time.monotonic())
    write_counters(state, changes)
    return flushed


def _update_robot(robot: RobotRecord, pose: Pose, stamp: float) -> None:
    """Move the robot to `pose` unless a later pose is already known (messages may arrive out of order)."""
    if robot.last_seen is None or stamp >= robot.last_seen:
        robot.pose = pose
        robot.last_seen = stamp


def _fuse_detections(
    state: MapState,
    objects: Vocabulary,
    message: DetectionsMessage,
    pose: Pose | None,
    stamp: float,
    records: list[DetectionRecord],
    report: BatchReport,
) -> None:
    for i, det in enumerate(message.detections):
        local = Box(det.position.x, det.position.y, det.position.z, det.yaw, det.size.x, det.size.y, det.size.z)
        if message.frame == "robot":
            assert pose is not None  # check_batch refused robot-frame detections without a pose
            box = compose(pose, local)
        else:
            box = local
        box = mapping.quantise_box(box)
        distance = None if pose is None else math.hypot(box.x - pose.x, box.y - pose.y)
        scores = dict(det.scores) if det.scores else None
        obs = Observation(det.category, objects.resolve(det.category), det.score, box, distance, stamp, message.robot, scores)
        outcome = state.manager.fuse(obs)
        report.detections += 1
        if outcome.is_fused:
            report.fused += 1
        else:
            report.filtered[outcome.filtered or "?"] = report.filtered.get(outcome.filtered or "?", 0) + 1
        records.append(
            DetectionRecord(
                robot=message.robot,
                seq=message.seq,
                index=i,
                label=det.category,
                score=det.score,
                box=box,
                object_number=outcome.object_number,
                filtered=outcome.filtered,
                scores=mapping.scores_json(scores),
            )
        )


def _record_detections(state: MapState, records: list[DetectionRecord], changes: ChangeSet, kb: KnowledgeBase | None) -> None:
    """The statements of the batch's detections, each linked to its object as it is after the batch's merges; the
    earlier detections of objects merged away are relinked to the objects that took them over.

    Those earlier detections are in the store, or, when an earlier job of the same commit group linked them, only in
    that job's change set, which this job cannot read: `state.pending_links` keeps them while the writer builds that
    group (`Writer.segment`); the groups before it are in the store once `Writer.barrier` returns.
    """
    iris, merged = state.iris, state.manager.merged
    segment = -1 if kb is None else kb.writer.segment
    if segment != state.pending_commit:
        state.pending_links.clear()
        state.pending_commit = segment
    if merged and kb is not None:
        kb.writer.barrier()
        for gone, keep in sorted(merged.items()):
            rows = kb.select(load_query("kb", "object_detection_links"), {"graph": NamedNode(iris.graph), "object": NamedNode(iris.object(gone))})
            keys = {iris.detection_key(str(row["detection"])) for row in rows} | set(state.pending_links.pop(gone, ()))
            for robot, seq, index in sorted(keys):
                changes.delete(iris.graph, [mapping.detection_link_statement(iris, robot, seq, index, gone, None)])
                changes.insert(iris.graph, [mapping.detection_link_statement(iris, robot, seq, index, keep, None)])
            state.pending_links.setdefault(keep, []).extend(sorted(keys))
    lines: list[str] = []
    pending = state.pending_links
    for record in records:
        if record.object_number is not None:
            if record.object_number in merged:
                record = replace(record, object_number=merged[record.object_number])
            pending.setdefault(record.object_number, []).append((record.robot, record.seq, record.index))  # type: ignore[arg-type]
        lines.extend(mapping.detection_statements(iris, record))
    changes.append(iris.graph, lines)
