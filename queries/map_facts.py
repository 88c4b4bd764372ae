"""What every task reads first about a map: that it exists, its settings, its objects and its robots.

Reads go through a `Trace`, so a task's answer can show each query it ran.

Robots may report a battery level and a workload; they are read from optional statements of the robot,
`vm:battery` (a fraction, 0–1) and `vm:workload` (tasks queued, an integer), which a transport or a fleet manager
writes (through SPARQL Update or the graph store protocol); a task request may also give them (`robot_status`),
which wins over the store.
"""

from __future__ import annotations

from dataclasses import dataclass

from pyoxigraph import Literal, NamedNode

from kb import mapping
from kb.errors import NotFound
from kb.iris import MapIris
from kb.ontology import Vocabulary
from kb.records import MapSettings
from kb.store import KnowledgeBase
from queries.explain import Trace
from queries.objects import ObjectView, object_view, shown_bindings


@dataclass(frozen=True)
class RobotState:
    name: str
    position: tuple[float, float] | None
    yaw: float | None
    battery: float | None = None
    workload: int | None = None


def require_map(kb: KnowledgeBase, map_id: str, trace: Trace) -> MapIris:
    """The map's IRIs; NotFound when there is no such map (InvalidInput for a malformed id)."""
    iris = MapIris.of(map_id)
    if not trace.ask(kb, "kb", "map_exists", {"graph": NamedNode(iris.graph)}):
        raise NotFound(f"there is no map {map_id!r}")
    return iris


def read_settings(kb: KnowledgeBase, iris: MapIris, trace: Trace) -> MapSettings:
    rows = trace.select(kb, "kb", "map_settings", {"graph": NamedNode(iris.graph)})
    return mapping.settings_from_row(rows[0] if rows else None)


def read_objects(
    kb: KnowledgeBase,
    iris: MapIris,
    vocabulary: Vocabulary,
    trace: Trace,
    class_iri: str,
    *,
    min_detections: int | None = None,
    min_score: float = 0.0,
) -> list[ObjectView]:
    """The map's objects of a class (and its subclasses): those the map shows, or, with `min_detections`, every
    object with at least that many detections."""
    rows = trace.select(
        kb,
        "queries",
        "objects",
        {"graph": NamedNode(iris.graph), "class": NamedNode(class_iri), "minScore": Literal(float(min_score)), **shown_bindings(min_detections)},
    )
    return sorted((object_view(iris, vocabulary, r) for r in rows), key=lambda o: o.id)


def read_robots(kb: KnowledgeBase, iris: MapIris, trace: Trace) -> list[RobotState]:
    """Every robot of the map, with its last pose and its battery and workload when known."""
    robots = []
    for r in trace.select(kb, "queries", "robots", {"graph": NamedNode(iris.graph)}):
        position = None if r["x"] is None else (float(r["x"]), float(r["y"]))
        battery = None if r["battery"] is None else float(r["battery"])
        workload = None if r["workload"] is None else int(r["workload"])
        robots.append(RobotState(str(r["name"]), position, None if r["yaw"] is None else float(r["yaw"]), battery, workload))
    return robots


def robot_state(kb: KnowledgeBase, iris: MapIris, trace: Trace, name: str) -> RobotState:
    """One robot with a known pose; NotFound otherwise."""
    for robot in read_robots(kb, iris, trace):
        if robot.name == name and robot.position is not None:
            return robot
    raise NotFound(f"map {iris.map_id!r} has no robot {name!r} with a known pose")
