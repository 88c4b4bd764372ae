"""Task queries: A* and inflation on the upstream House20 grid, find-object and the report on a simulated house."""

from __future__ import annotations

import json
import math
import statistics
import time
from pathlib import Path

import networkx as nx
import numpy as np

from bench.common import Result
from ingest import LayoutIn, parse_body
from queries import find_object
from queries.navigation import OccupancyGrid, PassableGrid, dilate
from queries.report import build_report
from vimantic.api.report import GroundTruthIn, ground_truth_references
from vimantic.service import Service
from vimantic.simulator import generate

TOPIC = "tasks"
UPSTREAM = Path(__file__).resolve().parents[2] / "shared" / "data" / "upstream-vimantic"


def _median_ms(action, repeats: int) -> float:  # type: ignore[no-untyped-def]
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        action()
        times.append(time.perf_counter() - start)
    return statistics.median(times) * 1e3


def _grid_results(repeats: int) -> list[Result]:
    yaml_file, pgm_file = UPSTREAM / "ViMantic_House20.yaml", UPSTREAM / "ViMantic_House20.pgm"
    if not yaml_file.exists():
        return []
    grid = OccupancyGrid.from_files(yaml_file.read_text(), pgm_file.read_bytes())
    passable = PassableGrid(grid, 0.1)
    rows, cols = np.nonzero(passable.mask)
    west, east = int(np.argmin(cols)), int(np.argmax(cols))
    a, b = grid.centre_of(rows[west], cols[west]), grid.centre_of(rows[east], cols[east])
    start, goal = passable.join(a), passable.join(b)
    assert start is not None and goal is not None
    route = passable.route(start, goal)
    assert route is not None
    astar = _median_ms(lambda: passable.route(start, goal), repeats)
    graph = nx.Graph()
    mask = passable.mask
    for r, c in zip(rows.tolist(), cols.tolist()):
        for dr, dc, w in ((0, 1, 1.0), (1, 0, 1.0), (1, 1, math.sqrt(2)), (1, -1, math.sqrt(2))):
            rr, cc = r + dr, c + dc
            if mask[rr, cc] and (abs(dr) + abs(dc) == 1 or (mask[r, cc] and mask[rr, c])):
                graph.add_edge((r, c), (rr, cc), weight=w)
    ra, rb = grid.cell_of(*a), grid.cell_of(*b)
    networkx = _median_ms(lambda: nx.astar_path_length(graph, ra, rb, weight="weight"), max(3, repeats // 4))
    blocked = ~grid.free
    radius = 0.25 / grid.resolution
    offsets = [(dy, dx) for dy in range(-5, 6) for dx in range(-5, 6) if dy * dy + dx * dx <= radius * radius]

    def shifted() -> np.ndarray:
        out = np.zeros_like(blocked)
        padded = np.pad(blocked, 5)
        for dy, dx in offsets:
            out |= padded[5 + dy : 5 + dy + blocked.shape[0], 5 + dx : 5 + dx + blocked.shape[1]]
        return out

    assert (shifted() == dilate(blocked, radius)).all()
    return [
        Result(TOPIC, "A* across House20 (800×800, r = 0.1 m)", astar, "ms", peer="networkx A* on the same cells", peer_value=networkx,
               higher_is_better=False, note=f"{route.length:.2f} m path; vimantic's heap A* on a flat list"),
        Result(TOPIC, "inflate House20 by 0.25 m", _median_ms(lambda: dilate(blocked, radius), repeats), "ms",
               peer="one shifted OR per disk cell", peer_value=_median_ms(shifted, repeats), higher_is_better=False,
               note=f"≈4r row-span ORs vs {len(offsets)} shifts"),
    ]


def _house_results(repeats: int, duration: float) -> list[Result]:
    simulation = generate(5, robots=1, duration=duration)
    with Service.open(None) as service:
        map_id = simulation.layout["map"]
        service.ingestion.put_map(map_id, LayoutIn.model_validate(simulation.layout)).result()
        messages, rejected = parse_body("\n".join(json.dumps(m) for m in simulation.messages).encode())
        service.ingestion.ingest(map_id, messages, rejected=rejected, partial=True).result()
        start = (simulation.layout["rooms"][0]["polygon"][0][0] + 0.5, simulation.layout["rooms"][0]["polygon"][0][1] + 0.5)
        find = _median_ms(lambda: find_object(service.kb, service.objects, map_id, "object", start=start, limit=5), repeats)
        references, rooms = ground_truth_references(GroundTruthIn.model_validate(simulation.ground_truth), service.objects, service.ingestion.room_categories)
        report = build_report(service.kb, service.objects, service.ingestion.room_categories, map_id, references, reference_rooms=rooms)
        report_ms = _median_ms(
            lambda: build_report(service.kb, service.objects, service.ingestion.room_categories, map_id, references, reference_rooms=rooms),
            max(3, repeats // 4),
        )
    d = report.distance
    return [
        Result(TOPIC, "find-object 'object' over rooms (simulated house)", find, "ms", higher_is_better=False,
               note=f"{report.map_objects} objects ranked by expected cost, one Dijkstra"),
        Result(TOPIC, "report against ground truth (simulated house)", report_ms, "ms", higher_is_better=False,
               note=f"precision {d.precision:.1%}, recall {d.recall:.1%} at 0.20 m; IoU≥0.25 precision {report.iou.precision:.1%}"),
    ]


def run(quick: bool) -> list[Result]:
    repeats = 5 if quick else 30
    return _grid_results(repeats) + _house_results(repeats, 60.0 if quick else 240.0)
