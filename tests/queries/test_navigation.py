"""Navigation: the room graph, map_server grids, inflation, A*, and grids kept in the store."""

from __future__ import annotations

import math
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

from kb.errors import InvalidInput, NotFound
from kb.iris import MapIris
from kb.records import DoorRecord, LayoutRecord, RoomRecord
from queries.explain import Trace
from queries.navigation import Navigator, OccupancyGrid, PassableGrid, RoomGraph, dilate, parse_map_yaml, parse_pgm, put_grid
from tests.conftest import upstream_file
from tests.helpers import layout
from tests.queries.houses import BEHIND_A_WALL
from vimantic.service import Service

HOUSE20_YAML = "ViMantic_House20.yaml"
# Two free points of ViMantic House20 (found by flood fill of the inflated grid): A in the big west room, B in the
# middle room; a robot of radius 0.25 m passes the door between them, one of 0.30 m does not.
A, B = (-4.475, 0.075), (-0.725, 0.875)


def _layout(plan: dict) -> LayoutRecord:  # type: ignore[type-arg]
    return LayoutRecord(
        rooms=tuple(RoomRecord(r["id"], tuple(map(tuple, r["polygon"]))) for r in plan["rooms"]),
        doors=tuple(DoorRecord(tuple(d["rooms"]), tuple(d["at"])) for d in plan["doors"]),  # type: ignore[arg-type]
    )


def test_a_path_behind_a_wall_goes_through_the_door() -> None:
    route = RoomGraph(_layout(BEHIND_A_WALL)).route((3.5, 0.5), (4.6, 0.5))
    assert route is not None and route.via == "rooms"
    # |(3.5,0.5)-(4,5.5)| + |(4,5.5)-(4.6,0.5)| = sqrt(0.25+25) + sqrt(0.36+25)
    assert route.length == pytest.approx(math.sqrt(25.25) + math.sqrt(25.36))
    assert route.waypoints == ((3.5, 0.5), (4.0, 5.5), (4.6, 0.5))


def test_a_path_in_a_non_convex_room_bends_at_its_corner() -> None:
    # An L-shaped room: the straight segment from (1, 3.5) to (3.5, 1) would cut through the missing square (2..4 × 2..4).
    ell = LayoutRecord(rooms=(RoomRecord("ell", ((0, 0), (4, 0), (4, 2), (2, 2), (2, 4), (0, 4))),))
    route = RoomGraph(ell).route((1.0, 3.5), (3.5, 1.0))
    assert route is not None
    assert route.waypoints == ((1.0, 3.5), (2.0, 2.0), (3.5, 1.0))
    assert route.length == pytest.approx(2 * math.sqrt(1 + 1.5**2))


def test_rooms_without_a_door_between_them_are_unreachable_and_points_off_the_layout_too() -> None:
    closed = LayoutRecord(rooms=tuple(RoomRecord(r["id"], tuple(map(tuple, r["polygon"]))) for r in BEHIND_A_WALL["rooms"]))
    graph = RoomGraph(closed)
    assert graph.route((1, 1), (5, 1)) is None
    assert graph.route((1, 1), (50, 50)) is None
    # A point just outside a wall (localization noise) joins the nearest room.
    assert graph.route((-0.2, 1.0), (1.0, 1.0)).length == pytest.approx(1.2)  # type: ignore[union-attr]


def test_map_server_yaml_and_pgm_are_read_with_their_semantics() -> None:
    meta = parse_map_yaml(upstream_file(HOUSE20_YAML).read_text())
    assert (meta.resolution, meta.origin, meta.negate, meta.occupied_thresh, meta.free_thresh) == (0.05, (-20.0, -20.0, 0.0), False, 0.65, 0.196)
    pixels, maxval = parse_pgm(upstream_file("ViMantic_House20.pgm").read_bytes())
    assert pixels.shape == (800, 800) and maxval == 255
    grid = OccupancyGrid.from_files(upstream_file(HOUSE20_YAML).read_text(), upstream_file("ViMantic_House20.pgm").read_bytes())
    # 254 is free; 205 ((255-205)/255 = 0.196... > free_thresh) is unknown; 0 is occupied: free = the 254 pixels.
    assert int(grid.free.sum()) == int((pixels == 254).sum()) == 8506
    # Negated, white means occupied: the free cells are then the black ones.
    negated = OccupancyGrid.from_files("image: m.pgm\nresolution: 1\norigin: [0, 0, 0]\nnegate: 1", b"P2 2 1 255 0 254")
    assert negated.free.tolist() == [[True, False]]


@pytest.mark.parametrize(
    ("yaml_text", "pgm", "message"),
    [
        ("image: [", b"P5 1 1 255\n\x00", "does not parse"),
        ("just text", b"P5 1 1 255\n\x00", "must be a mapping"),
        ("image: m.pgm\norigin: [0, 0, 0]", b"P5 1 1 255\n\x00", "resolution"),
        ("image: m.pgm\nresolution: .nan\norigin: [0, 0, 0]", b"P5 1 1 255\n\x00", "finite"),
        ("image: m.pgm\nresolution: 0.05\norigin: [0, 0]", b"P5 1 1 255\n\x00", "origin"),
        ("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nfree_thresh: 0.9", b"P5 1 1 255\n\x00", "free_thresh < occupied_thresh"),
        ("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nmode: raw", b"P5 1 1 255\n\x00", "mode"),
        ("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]", b"\x89PNG....", "PGM file"),
        ("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]", b"P5 4 4 255\n\x00\x00", "truncated"),
        ("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]", b"P5 100000 100000 255\n", "at most"),
    ],
)
def test_bad_grid_files_are_refused_clearly(yaml_text: str, pgm: bytes, message: str) -> None:
    with pytest.raises(InvalidInput, match=message):
        OccupancyGrid.from_files(yaml_text, pgm)


def test_vectorised_inflation_equals_the_disk_definition() -> None:
    rng = np.random.default_rng(4)
    mask = rng.random((40, 50)) < 0.03
    for radius in (0.0, 1.0, 2.5, 4.0):
        fast = dilate(mask, radius)
        rows, cols = np.nonzero(mask)
        slow = np.zeros_like(mask)
        for r in range(mask.shape[0]):
            for c in range(mask.shape[1]):
                slow[r, c] = bool(((rows - r) ** 2 + (cols - c) ** 2 <= radius**2 + 1e-9).any())
        assert (fast == slow).all(), radius


def _house20() -> OccupancyGrid:
    return OccupancyGrid.from_files(upstream_file(HOUSE20_YAML).read_text(), upstream_file("ViMantic_House20.pgm").read_bytes())


def test_a_star_on_house20_is_a_shortest_path_and_stays_on_free_cells() -> None:
    grid = PassableGrid(_house20(), 0.1)
    route = grid.route(grid.join(A), grid.join(B))  # type: ignore[arg-type]
    assert route is not None and route.via == "grid"
    assert route.length >= math.dist(A, B)
    # The same search by networkx over the same moves (8-connected, no corner cutting) gives the same length.
    mask = grid.mask
    g = nx.Graph()
    for r, c in zip(*np.nonzero(mask)):
        for dr, dc, w in ((0, 1, 1.0), (1, 0, 1.0), (1, 1, math.sqrt(2)), (1, -1, math.sqrt(2))):
            rr, cc = r + dr, c + dc
            if 0 <= rr < mask.shape[0] and 0 <= cc < mask.shape[1] and mask[rr, cc] and (abs(dr) + abs(dc) == 1 or (mask[r, cc] and mask[rr, c])):
                g.add_edge((r, c), (rr, cc), weight=w)
    a, b = grid.grid.cell_of(*A), grid.grid.cell_of(*B)
    assert nx.dijkstra_path_length(g, a, b) * 0.05 == pytest.approx(route.length)
    for x, y in route.waypoints:
        assert grid.mask[grid.grid.cell_of(x, y)]


def test_inflation_by_a_wider_robot_closes_the_door_on_house20() -> None:
    house = _house20()
    narrow, wide = PassableGrid(house, 0.25), PassableGrid(house, 0.30)
    assert narrow.route(narrow.join(A), narrow.join(B)) is not None
    a, b = wide.join(A), wide.join(B)
    assert a is not None and b is not None  # both points are still free for the wide robot ...
    assert wide.route(a, b) is None  # ... but the door between them is not
    assert wide.lengths(a, [b]) == [None]


def test_a_grid_attached_to_a_map_survives_a_restart_and_paths_use_it(tmp_path: Path) -> None:
    yaml_text, pgm = upstream_file(HOUSE20_YAML).read_text(), upstream_file("ViMantic_House20.pgm").read_bytes()
    with Service.open(tmp_path / "store") as service:
        service.ingestion.put_map("h20", layout({"rooms": [], "doors": []})).result()
        info = put_grid(service.kb, "h20", yaml_text, pgm, robot_radius=0.25).result()
        assert (info.width, info.height, info.free_cells) == (800, 800, 8506)
        with pytest.raises(NotFound):
            put_grid(service.kb, "nomap", yaml_text, pgm).result()
    with Service.open(tmp_path / "store") as service:
        iris = MapIris.of("h20")
        navigator = Navigator.load(service.kb, iris, Trace())
        assert navigator.via == "grid" and navigator.grid.robot_radius == 0.25  # type: ignore[union-attr]
        assert navigator.length(A, B) == pytest.approx(PassableGrid(_house20(), 0.25).route(*(PassableGrid(_house20(), 0.25).join(p) for p in (A, B))).length)  # type: ignore[union-attr, arg-type]
        assert Navigator.load(service.kb, iris, Trace(), robot_radius=0.3).length(A, B) is None
