"""Maps: create, read, list and delete them; every read is a packaged `.rq` query bound to the map graph."""

from __future__ import annotations

from pyoxigraph import NamedNode, QuerySolutions

from kb import mapping
from kb.changes import ChangeSet
from kb.iris import MapIris, map_id_of_graph
from kb.queryfiles import load_query
from kb.records import DoorRecord, LayoutRecord, MapSettings, ObjectRecord, Pose, RobotRecord
from kb.store import KnowledgeBase


def _graph(iris: MapIris) -> dict[str, NamedNode]:
    return {"graph": NamedNode(iris.graph)}


def map_exists(kb: KnowledgeBase, map_id: str) -> bool:
    return kb.ask(load_query("kb", "map_exists"), _graph(MapIris.of(map_id)))


def list_maps(kb: KnowledgeBase) -> list[str]:
    rows = kb.select_named("kb", "list_maps")
    return [m for m in (map_id_of_graph(str(r["graph"])) for r in rows) if m is not None]


def read_settings(kb: KnowledgeBase, iris: MapIris) -> MapSettings:
    rows = kb.select_named("kb", "map_settings", _graph(iris))
    return mapping.settings_from_row(rows[0] if rows else None)


def read_layout(kb: KnowledgeBase, iris: MapIris) -> LayoutRecord:
    rooms = tuple(mapping.room_from_row(iris, r) for r in kb.select_named("kb", "map_rooms", _graph(iris)))
    doors = tuple(
        DoorRecord(rooms=(str(r["roomA"]), str(r["roomB"])), at=(float(r["x"]), float(r["y"])))
        for r in kb.select_named("kb", "map_doors", _graph(iris))
    )
    return LayoutRecord(rooms=rooms, doors=doors)


def read_objects(kb: KnowledgeBase, iris: MapIris) -> list[ObjectRecord]:
    rows = kb.select_named("kb", "map_objects", _graph(iris))
    return sorted((mapping.object_from_row(iris, r) for r in rows), key=lambda o: o.number)


def read_robots(kb: KnowledgeBase, iris: MapIris) -> list[RobotRecord]:
    robots = []
    for r in kb.select_named("kb", "map_robots", _graph(iris)):
        pose = None if r["x"] is None else Pose(float(r["x"]), float(r["y"]), float(r["z"]), float(r["yaw"]))
        last_seen = None if r["lastSeen"] is None else mapping.nt.stamp_from_datetime(str(r["lastSeen"]))
        camera = None if r.get("camera") is None else mapping.unpack_camera(str(r["camera"]))
        robots.append(RobotRecord(name=str(r["name"]), pose=pose, last_seen=last_seen, camera=camera))
    return robots


def read_seen_seqs(kb: KnowledgeBase, iris: MapIris) -> dict[str, set[int]]:
    """Every committed (robot, seq) of the map, by robot name."""
    seen: dict[str, set[int]] = {}
    for r in kb.select_named("kb", "map_frame_seqs", _graph(iris)):
        name = iris.robot_name(str(r["robot"]))
        if name is not None:
            seen.setdefault(name, set()).add(int(r["seq"]))
    return seen


def read_next_object(kb: KnowledgeBase, iris: MapIris) -> int:
    rows = kb.select_named("kb", "map_next_object", _graph(iris))
    return int(rows[0]["next"]) if rows else 1


def read_next_arrival(kb: KnowledgeBase, iris: MapIris) -> int:
    """The arrival number the map's next detections frame gets (1 for a map that has had none)."""
    rows = kb.select_named("kb", "map_next_arrival", _graph(iris))
    return int(rows[0]["next"]) if rows else 1


def stored_statements(kb: KnowledgeBase, query_name: str, iris: MapIris) -> list[str]:
    """The statements a packaged `?s ?p ?o` query finds, serialised exactly as they are stored."""
    solutions = kb.query(load_query("kb", query_name), _graph(iris))
    assert isinstance(solutions, QuerySolutions)
    return [f"{row['s']} {row['p']} {row['o']} ." for row in solutions]


def create_map(changes: ChangeSet, iris: MapIris, layout: LayoutRecord, settings: MapSettings) -> None:
    """Record a new map: its house node, settings, object counter and layout."""
    changes.insert(iris.graph, mapping.house_statements(iris))
    changes.replace(iris.graph, iris.settings, mapping.settings_statements(iris, settings))
    changes.replace(iris.graph, iris.counters, mapping.counter_statements(iris, 1))
    changes.insert(iris.graph, mapping.layout_statements(iris, layout))


def replace_layout(kb: KnowledgeBase, changes: ChangeSet, iris: MapIris, layout: LayoutRecord, settings: MapSettings) -> None:
    """Replace an existing map's layout and settings; its robots, objects and detections stay."""
    changes.delete(iris.graph, stored_statements(kb, "map_layout_statements", iris))
    changes.insert(iris.graph, mapping.layout_statements(iris, layout))
    changes.replace(iris.graph, iris.settings, mapping.settings_statements(iris, settings))


def delete_map(changes: ChangeSet, iris: MapIris) -> None:
    """Drop the map's graph and its inferred graph."""
    changes.drop_graph(iris.graph)
    changes.drop_graph(iris.inferred)
