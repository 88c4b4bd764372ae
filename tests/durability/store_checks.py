"""What a map graph holds, read straight from the store, and the invariants every map must keep.

Shared by the durability and fuzz tests: after crashes, resends and arbitrary input, every committed message's
detections are in the map exactly once, no detection outlives its frame, and each object's `vm:nDetections`
equals the number of detections that are part of it.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

from pyoxigraph import NamedNode, Store

from kb import vocabulary as v
from kb.iris import MapIris, decode

# The statements every stored detection has exactly one of (see kb.mapping.detection_statements).
ONE_EACH = (v.TYPE, v.IN_FRAME, v.DETECTED_LABEL, v.SCORE, v.BOX)


@dataclass
class MapContents:
    """A map graph's frames, detections and objects, as stored."""

    frames: set[tuple[str, int]] = field(default_factory=set)
    """(robot, seq) of every committed frame (one with `vm:seq`)."""
    frame_iris: set[str] = field(default_factory=set)
    detections: dict[str, Counter[str]] = field(default_factory=dict)
    """Detection IRI -> how many statements it has per predicate."""
    detection_frames: dict[str, str] = field(default_factory=dict)
    parts: dict[str, list[str]] = field(default_factory=dict)
    """Detection IRI -> the objects it is `vm:isPartOf` (one at most)."""
    objects: dict[str, int] = field(default_factory=dict)
    """Object IRI -> its `vm:nDetections`."""
    object_classes: dict[str, set[str]] = field(default_factory=dict)

    @property
    def orphans(self) -> set[str]:
        """Detections whose frame was never committed (what a crash after a bulk load leaves)."""
        return {d for d, frame in self.detection_frames.items() if frame not in self.frame_iris}


def read_map(store: Store, map_id: str) -> MapContents:
    """Every frame, detection and object of `map_id`, read quad by quad (no query can hide a duplicate)."""
    iris = MapIris.of(map_id)
    contents = MapContents()
    frame_prefix = iris.base + "frame/"
    detection_prefix = iris.base + "detection/"
    object_prefix = iris.base + "object/"
    for quad in store.quads_for_pattern(None, None, None, NamedNode(iris.graph)):
        subject, predicate, value = quad.subject.value, quad.predicate.value, quad.object.value
        if subject.startswith(detection_prefix):
            contents.detections.setdefault(subject, Counter())[predicate] += 1
            if predicate == v.IN_FRAME:
                contents.detection_frames[subject] = value
            elif predicate == v.IS_PART_OF:
                contents.parts.setdefault(subject, []).append(value)
        elif subject.startswith(frame_prefix) and predicate == v.SEQ:
            contents.frame_iris.add(subject)
            robot_segment = subject[len(frame_prefix) :].rsplit("/", 1)[0]
            contents.frames.add((decode(robot_segment), int(value)))
        elif subject.startswith(object_prefix):
            if predicate == v.N_DETECTIONS:
                contents.objects[subject] = int(value)
            elif predicate == v.TYPE:
                contents.object_classes.setdefault(subject, set()).add(value)
    return contents


def exactly_once_problems(
    contents: MapContents, map_id: str, expected: dict[tuple[str, int], int], *, orphans_allowed: bool = False
) -> list[str]:
    """What is wrong with the map, given the detection count of every message that must be in it.

    Every expected message's frame is committed and its detections `0..n-1` are stored exactly once (one
    statement of each of `ONE_EACH`, and exactly one of `vm:isPartOf` / `vm:filteredOut`); no other detection
    exists; no detection is an orphan (unless `orphans_allowed`: a store just after a crash, before recovery);
    every object's count equals its `isPartOf` links.
    """
    iris = MapIris.of(map_id)
    problems: list[str] = []
    missing_frames = set(expected) - contents.frames
    if missing_frames:
        problems.append(f"{len(missing_frames)} acknowledged frames are missing, e.g. {sorted(missing_frames)[:3]}")
    wanted = {iris.detection(robot, seq, i) for (robot, seq), n in expected.items() for i in range(n)}
    missing = wanted - contents.detections.keys()
    if missing:
        problems.append(f"{len(missing)} acknowledged detections are missing, e.g. {sorted(missing)[:3]}")
    problems.extend(_detection_problems(contents, orphans_allowed))
    problems.extend(link_count_problems(contents, without=contents.orphans if orphans_allowed else set()))
    return problems


def exact_problems(contents: MapContents, map_id: str, expected: dict[tuple[str, int], int]) -> list[str]:
    """`exactly_once_problems`, and also: nothing beyond the expected frames and detections is stored."""
    iris = MapIris.of(map_id)
    problems = exactly_once_problems(contents, map_id, expected)
    extra_frames = contents.frames - set(expected)
    if extra_frames:
        problems.append(f"{len(extra_frames)} frames were never sent, e.g. {sorted(extra_frames)[:3]}")
    wanted = {iris.detection(robot, seq, i) for (robot, seq), n in expected.items() for i in range(n)}
    extra = contents.detections.keys() - wanted
    if extra:
        problems.append(f"{len(extra)} detections were never sent, e.g. {sorted(extra)[:3]}")
    return problems


def _detection_problems(contents: MapContents, orphans_allowed: bool) -> list[str]:
    problems = []
    for detection, counts in contents.detections.items():
        wrong = {p: counts[p] for p in ONE_EACH if counts[p] != 1}
        outcome = counts[v.IS_PART_OF] + counts[v.FILTERED_OUT]
        if wrong or outcome != 1:
            problems.append(f"{detection}: statements per predicate {dict(counts)} (want one of each, one outcome)")
            if len(problems) >= 5:
                break
    orphans = contents.orphans
    if orphans and not orphans_allowed:
        problems.append(f"{len(orphans)} detections of uncommitted frames, e.g. {sorted(orphans)[:3]}")
    return problems


def link_count_problems(contents: MapContents, without: set[str] | None = None) -> list[str]:
    """Objects whose `vm:nDetections` differs from the number of detections `vm:isPartOf` them.

    `without`: detections not to count (orphans, whose objects' new counts were never committed)."""
    skip = without or set()
    links = Counter(obj for detection, targets in contents.parts.items() if detection not in skip for obj in targets)
    problems = [
        f"{obj}: vm:nDetections {count}, but {links.get(obj, 0)} detections are part of it"
        for obj, count in contents.objects.items()
        if links.get(obj, 0) != count
    ]
    dangling = set(links) - set(contents.objects)
    if dangling:
        problems.append(f"detections are part of objects that do not exist: {sorted(dangling)[:3]}")
    return problems
