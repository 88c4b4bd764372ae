"""Choose a robot for a task such as "check the sink in the bathroom near the bedrooms".

1. The rooms of `room_category` (asserted or inferred, see `queries.room_categories`).
2. With `near_room_category`: the one whose path to the nearest room of that category is shortest (paths between
   points well inside each room); without it, the one a robot can reach soonest.
3. Its object of `category` shown in the map (count ≥ γ): the most credible one (highest P(real), see
   `queries.evidence`); when it has none, the room itself is the target.
4. The goal: a pose to look at the target from (`queries.viewpoint`), or the room's inner point.
5. Each robot's path length to the goal (robots and poses from the store), and the chosen robot: the shortest path;
   robots within `tie_tolerance` metres of it are tied, and ties go to the higher battery, then the lower workload
   (a robot that reports neither ranks after one that does), then the shorter path, then the name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from kb.errors import InvalidInput, NotFound
from kb.ontology import Vocabulary
from kb.store import KnowledgeBase
from queries.evidence import belief
from queries.explain import Trace
from queries.map_facts import RobotState, read_objects, read_robots, require_map
from queries.navigation import Navigator
from queries.objects import ObjectView, resolve_category
from queries.room_categories import class_ancestors, read_room_categories
from queries.boxes import footprint
from queries.viewpoint import look_from

XY = tuple[float, float]
DEFAULT_TIE_TOLERANCE = 0.25


@dataclass(frozen=True)
class RoomOption:
    room: str
    category: str
    """The room's category that matched, as a label."""
    source: str
    """'asserted', 'inferred' or 'score'."""
    near_room: str | None
    distance_to_near: float | None


@dataclass(frozen=True)
class Target:
    room: str
    position: XY
    goal: tuple[float, float, float]
    """Where to send the robot: x, y, yaw facing the target."""
    object: ObjectView | None = None
    p_real: float | None = None


@dataclass(frozen=True)
class RobotOption:
    name: str
    position: XY | None
    yaw: float | None
    path_length: float | None
    battery: float | None
    workload: int | None
    note: str | None = None


@dataclass(frozen=True)
class RobotChoice:
    category: str | None
    room_category: str
    near_room_category: str | None
    rooms: list[RoomOption]
    near_rooms: list[str]
    room: str | None
    target: Target | None
    robots: list[RobotOption]
    chosen: str | None
    reason: str
    via: str
    trace: Trace = field(default_factory=Trace)


def choose_robot(
    kb: KnowledgeBase,
    vocabulary: Vocabulary,
    room_vocabulary: Vocabulary,
    map_id: str,
    room_category: str,
    *,
    category: str | None = None,
    near_room_category: str | None = None,
    robots: list[str] | None = None,
    robot_status: dict[str, tuple[float | None, int | None]] | None = None,
    tie_tolerance: float = DEFAULT_TIE_TOLERANCE,
    robot_radius: float | None = None,
    view_distance: float = 0.8,
) -> RobotChoice:
    """The room, its target and the robot to send (see the module's docstring).

    Raises:
        InvalidInput: an unknown object class or room category, bad numbers.
        NotFound: no such map, or a named robot the map does not have.
    """
    if not (0.0 <= tie_tolerance <= 100.0 and 0.1 <= view_distance <= 10.0):
        raise InvalidInput(f"tie_tolerance must be 0..100 m and view_distance 0.1..10 m, got {tie_tolerance} and {view_distance}")
    class_iri = None if category is None else resolve_category(vocabulary, category)
    room_class = _resolve_room(room_vocabulary, room_category)
    near_class = None if near_room_category is None else _resolve_room(room_vocabulary, near_room_category)
    trace = Trace()
    iris = require_map(kb, map_id, trace)
    navigator = Navigator.load(kb, iris, trace, robot_radius)
    ancestors = class_ancestors(kb)
    categories = {k: c for k, c in read_room_categories(kb, iris, trace).items() if k in navigator.rooms.rooms}
    candidates = sorted(r for r, c in categories.items() if c.is_a(room_class, ancestors))
    near_rooms = [] if near_class is None else sorted(r for r, c in categories.items() if c.is_a(near_class, ancestors) and r not in candidates)
    fleet = _robots(read_robots(kb, iris, trace), robots, robot_status or {}, map_id)
    labels = (None if class_iri is None else vocabulary.label(class_iri), room_vocabulary.label(room_class), None if near_class is None else room_vocabulary.label(near_class))

    options = []
    for room in candidates:
        matched = _matched_category(categories[room], room_class, ancestors)
        near, distance = _nearest(navigator, room, near_rooms)
        options.append(RoomOption(room, room_vocabulary.label(matched), categories[room].source or "asserted", near, distance))
    if not options:
        return RobotChoice(*labels, [], near_rooms, None, None, _options(navigator, fleet, None), None,
                           f"map {map_id!r} has no room of category {labels[1]!r} (asserted or inferred)", navigator.via, trace)

    radius = navigator.grid.robot_radius if navigator.grid is not None else (robot_radius if robot_radius is not None else 0.2)
    objects = [] if class_iri is None else read_objects(kb, iris, vocabulary, trace, class_iri)
    obstacles = [footprint(o.box) for o in read_objects(kb, iris, vocabulary, trace, "https://w3id.org/vimantic/ontology#Furniture")]

    def target_of(room: str) -> Target:
        here = sorted((o for o in objects if o.room == room), key=lambda o: (-belief(o.score, o.detections, o.existence), o.id))
        if not here:
            x, y = navigator.rooms.representative_point(room)
            return Target(room, (x, y), (x, y, 0.0))
        best = here[0]
        others = [f for f in obstacles if not f.equals(footprint(best.box))]
        pose = look_from(navigator, best.box, room, others, distance=view_distance, robot_radius=radius)
        goal = (pose.x, pose.y, pose.yaw) if pose is not None else (*navigator.rooms.representative_point(room), 0.0)
        return Target(room, (best.box.x, best.box.y), goal, best, belief(best.score, best.detections, best.existence))

    if near_class is not None and any(o.distance_to_near is not None for o in options):
        chosen_room = min(options, key=lambda o: (o.distance_to_near is None, o.distance_to_near or 0.0, o.room)).room
        target = target_of(chosen_room)
        listed = _options(navigator, fleet, target)
    else:
        # No nearness to weigh (or no room of that category): the room a robot reaches soonest.
        best_pick: tuple[float, str, Target, list[RobotOption]] | None = None
        for option in options:
            target = target_of(option.room)
            listed = _options(navigator, fleet, target)
            reach = min((r.path_length for r in listed if r.path_length is not None), default=math.inf)
            if best_pick is None or (reach, option.room) < (best_pick[0], best_pick[1]):
                best_pick = (reach, option.room, target, listed)
        assert best_pick is not None
        _, chosen_room, target, listed = best_pick
    chosen, reason = _choose(listed, tie_tolerance)
    if near_class is not None and not near_rooms:
        reason += f"; the map has no room of category {labels[2]!r}, so nearness was not weighed"
    return RobotChoice(*labels, options, near_rooms, chosen_room, target, listed, chosen, reason, navigator.via, trace)


def _resolve_room(vocabulary: Vocabulary, label: str) -> str:
    class_iri = vocabulary.resolve(label)
    if class_iri is None:
        hint = ", ".join(vocabulary.suggest(label)) or ", ".join(vocabulary.labels)
        raise InvalidInput(f"unknown room category {label!r}; did you mean: {hint}")
    return class_iri


def _matched_category(categories, room_class: str, ancestors: dict[str, frozenset[str]]) -> str:  # type: ignore[no-untyped-def]
    known = categories.asserted or categories.inferred or set(categories.scores)
    matching = sorted(c for c in known if room_class in ancestors.get(c, frozenset({c})))
    return matching[0] if matching else room_class


def _nearest(navigator: Navigator, room: str, near_rooms: list[str]) -> tuple[str | None, float | None]:
    if not near_rooms:
        return None, None
    start = navigator.rooms.representative_point(room)
    lengths = navigator.lengths(start, [(navigator.rooms.representative_point(n), n) for n in near_rooms], start_room=room)
    reachable = [(length, n) for length, n in zip(lengths, near_rooms) if length is not None]
    if not reachable:
        return None, None
    length, near = min(reachable)
    return near, length


def _robots(found: list[RobotState], names: list[str] | None, status: dict[str, tuple[float | None, int | None]], map_id: str) -> list[RobotState]:
    by_name = {r.name: r for r in found}
    if names is not None:
        missing = [n for n in names if n not in by_name]
        if missing:
            raise NotFound(f"map {map_id!r} has no robot {missing[0]!r}")
        found = [by_name[n] for n in names]
    out = []
    for robot in found:
        battery, workload = status.get(robot.name, (None, None))
        out.append(RobotState(robot.name, robot.position, robot.yaw, battery if battery is not None else robot.battery,
                              workload if workload is not None else robot.workload))
    return out


def _options(navigator: Navigator, fleet: list[RobotState], target: Target | None) -> list[RobotOption]:
    placed = [r for r in fleet if r.position is not None]
    lengths: list[float | None] = []
    if target is not None and placed:
        goal = (target.goal[0], target.goal[1])
        # Paths are symmetric: one search from the goal measures every robot.
        lengths = navigator.lengths(goal, [(r.position, None) for r in placed], start_room=target.room)  # type: ignore[misc]
    measured = dict(zip((r.name for r in placed), lengths))
    out = []
    for robot in fleet:
        length = measured.get(robot.name)
        note = None
        if robot.position is None:
            note = "no known pose"
        elif target is not None and length is None:
            note = "cannot reach the target"
        out.append(RobotOption(robot.name, robot.position, robot.yaw, length, robot.battery, robot.workload, note))
    return out


def _choose(robots: list[RobotOption], tolerance: float) -> tuple[str | None, str]:
    reachable = [r for r in robots if r.path_length is not None]
    if not reachable:
        return None, "no robot with a known pose can reach the target"
    shortest = min(r.path_length for r in reachable)  # type: ignore[type-var]
    tied = [r for r in reachable if r.path_length <= shortest + tolerance]  # type: ignore[operator]

    def rank(r: RobotOption) -> tuple[float, float, float, str]:
        return (-(r.battery if r.battery is not None else -1.0), r.workload if r.workload is not None else math.inf, r.path_length, r.name)  # type: ignore[return-value]

    ordered = sorted(tied, key=rank)
    best = ordered[0]
    if len(tied) == 1:
        return best.name, f"shortest path ({best.path_length:.2f} m)"
    runner = ordered[1]
    if best.battery != runner.battery:
        why = f"the highest battery ({best.battery:.0%})"
    elif best.workload != runner.workload:
        why = f"the lowest workload ({best.workload} tasks)"
    elif best.path_length != runner.path_length:
        why = f"the shortest path ({best.path_length:.2f} m)"
    else:
        why = "the first name"
    return best.name, f"{len(tied)} robots within {tolerance:g} m of the shortest path ({shortest:.2f} m); {best.name} has {why}"
