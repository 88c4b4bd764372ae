"""Attaching a ROS map_server occupancy grid to a map: stored in the map's own graph, read back for path lengths.

Where it lives, and why: the grid is one resource `<…/map/{m}/grid>` (a `vm:OccupancyGrid`) in the map graph, its
map_server metadata as numbers and its PGM image zlib-compressed as one `xsd:base64Binary` literal (a 800 × 800 house
map is ~10–40 kB that way). In the store it survives restarts with everything else, is written in the same
single-writer transaction discipline, goes away with `DELETE /maps/{m}` (the graph is dropped), travels with an export
of the map, and works for in-memory and remote stores alike — a file beside the store would need its own lifecycle,
locking and clean-up, and has no home in memory. The one cost, reading a large literal, is paid once per grid: the
decoded and inflated grids are cached in memory by checksum and robot radius.

The grid is the one thing the task layer writes; it goes through `kb.writer` with terms from `kb.ntriples`, like
every other write.
"""

from __future__ import annotations

import base64
import binascii
import hashlib
import json
import threading
import zlib
from collections import OrderedDict
from concurrent.futures import Future
from dataclasses import dataclass

from pyoxigraph import NamedNode

from kb import maps
from kb import ntriples as nt
from kb import vocabulary as v
from kb.changes import ChangeSet
from kb.errors import InvalidInput, NotFound
from kb.iris import MapIris, validate_map_id
from kb.store import KnowledgeBase
from queries.explain import Trace
from queries.navigation.gridsearch import PassableGrid
from queries.navigation.occupancy import MAX_CELLS, MapMetadata, OccupancyGrid

OCCUPANCY_GRID = v.VM + "OccupancyGrid"
_P = {name: nt.iri(v.VM + name) for name in (
    "imageName", "resolution", "originX", "originY", "originYaw", "negate", "occupiedThresh", "freeThresh",
    "gridMode", "width", "height", "robotRadius", "sha256", "freeCells", "pgmDeflated",
)}
BASE64_BINARY = v.XSD + "base64Binary"
DEFAULT_ROBOT_RADIUS = 0.2
"""Metres; a Giraff or TurtleBot-sized robot. Set per grid at upload, and per request."""


@dataclass(frozen=True)
class GridInfo:
    """What `GET /maps/{map}/grid` shows: the metadata of the attached grid, without its image."""

    map_id: str
    metadata: MapMetadata
    width: int
    height: int
    robot_radius: float
    sha256: str
    free_cells: int


def grid_iri(iris: MapIris) -> str:
    return iris.base + "grid"


def checksum(metadata: MapMetadata, pgm: bytes) -> str:
    """What identifies a grid's cells: the PGM bytes and the metadata that decides which pixels are free."""
    described = json.dumps([metadata.resolution, metadata.origin, metadata.negate, metadata.occupied_thresh, metadata.free_thresh])
    return hashlib.sha256(pgm + b"\0" + described.encode()).hexdigest()


def grid_statements(iris: MapIris, info: GridInfo, pgm: bytes) -> list[str]:
    node = nt.iri(grid_iri(iris))
    m = info.metadata
    packed = base64.b64encode(zlib.compress(pgm, 6)).decode("ascii")
    return [
        nt.triple(node, nt.iri(v.TYPE), nt.iri(OCCUPANCY_GRID)),
        nt.triple(node, _P["imageName"], nt.string(m.image)),
        nt.triple(node, _P["resolution"], nt.double(m.resolution)),
        nt.triple(node, _P["originX"], nt.double(m.origin[0])),
        nt.triple(node, _P["originY"], nt.double(m.origin[1])),
        nt.triple(node, _P["originYaw"], nt.double(m.origin[2])),
        nt.triple(node, _P["negate"], nt.integer(int(m.negate))),
        nt.triple(node, _P["occupiedThresh"], nt.double(m.occupied_thresh)),
        nt.triple(node, _P["freeThresh"], nt.double(m.free_thresh)),
        nt.triple(node, _P["gridMode"], nt.string(m.mode)),
        nt.triple(node, _P["width"], nt.integer(info.width)),
        nt.triple(node, _P["height"], nt.integer(info.height)),
        nt.triple(node, _P["robotRadius"], nt.double(info.robot_radius)),
        nt.triple(node, _P["sha256"], nt.string(info.sha256)),
        nt.triple(node, _P["freeCells"], nt.integer(info.free_cells)),
        nt.triple(node, _P["pgmDeflated"], nt.typed(packed, BASE64_BINARY)),
    ]


def put_grid(kb: KnowledgeBase, map_id: str, yaml_text: str, pgm: bytes, robot_radius: float = DEFAULT_ROBOT_RADIUS) -> Future[GridInfo]:
    """Attach (or replace) a map's occupancy grid; the future resolves once it is committed.

    Raises (at once):
        InvalidInput: a bad map id, YAML, PGM or radius. Through the future: NotFound, no such map.
    """
    validate_map_id(map_id)
    if not 0.0 <= robot_radius <= 5.0:
        raise InvalidInput(f"robot_radius must be between 0 and 5 m, got {robot_radius}")
    grid = OccupancyGrid.from_files(yaml_text, pgm)
    height, width = grid.shape
    iris = MapIris.of(map_id)
    info = GridInfo(map_id, grid.metadata, width, height, robot_radius, checksum(grid.metadata, pgm), int(grid.free.sum()))
    lines = grid_statements(iris, info, pgm)

    def job(changes: ChangeSet) -> GridInfo:
        if not maps.map_exists(kb, map_id):
            raise NotFound(f"there is no map {map_id!r}; PUT /maps/{map_id} with its layout first")
        changes.replace(iris.graph, grid_iri(iris), lines)
        return info

    return kb.writer.submit(job)


def delete_grid(kb: KnowledgeBase, map_id: str) -> Future[None]:
    """Detach a map's grid (path lengths fall back to the room graph)."""
    iris = MapIris.of(map_id)

    def job(changes: ChangeSet) -> None:
        if read_grid_info(kb, iris, Trace()) is None:
            raise NotFound(f"map {map_id!r} has no occupancy grid")
        changes.replace(iris.graph, grid_iri(iris), [])

    return kb.writer.submit(job)


def read_grid_info(kb: KnowledgeBase, iris: MapIris, trace: Trace) -> GridInfo | None:
    graph = {"graph": NamedNode(iris.graph)}
    # Most maps have no grid: a one-pattern ASK says so in a tenth of the time Oxigraph takes to plan grid_info.
    if not trace.ask(kb, "queries", "has_grid", graph):
        return None
    rows = trace.select(kb, "queries", "grid_info", graph)
    if not rows:
        return None
    r = rows[0]
    metadata = MapMetadata(
        image=str(r["image"]),
        resolution=float(r["resolution"]),
        origin=(float(r["originX"]), float(r["originY"]), float(r["originYaw"])),
        negate=bool(int(r["negate"])),
        occupied_thresh=float(r["occupiedThresh"]),
        free_thresh=float(r["freeThresh"]),
        mode=str(r["mode"]),
    )
    return GridInfo(iris.map_id, metadata, int(r["width"]), int(r["height"]), float(r["robotRadius"]), str(r["sha256"]), int(r["freeCells"]))


def read_grid_image(kb: KnowledgeBase, iris: MapIris, trace: Trace) -> bytes | None:
    """The PGM bytes of a map's grid, as they were uploaded."""
    rows = trace.select(kb, "queries", "grid_image", {"graph": NamedNode(iris.graph)})
    if not rows:
        return None
    try:
        packed = base64.b64decode(str(rows[0]["pgm"]), validate=True)
        inflater = zlib.decompressobj()
        pgm = inflater.decompress(packed, 2 * MAX_CELLS + 1024)
    except (binascii.Error, zlib.error) as error:
        raise InvalidInput(f"the stored grid of map {iris.map_id!r} is corrupt ({error}); attach it again") from error
    return pgm


class GridCache:
    """Decoded grids and their inflations by robot radius, kept by checksum (least recently used dropped first)."""

    def __init__(self, max_entries: int = 8) -> None:
        self._entries: OrderedDict[tuple[str, float], PassableGrid] = OrderedDict()
        self._max = max_entries
        self._lock = threading.Lock()

    def passable(self, kb: KnowledgeBase, iris: MapIris, info: GridInfo, robot_radius: float, trace: Trace) -> PassableGrid | None:
        key = (info.sha256, round(robot_radius, 4))
        with self._lock:
            if key in self._entries:
                self._entries.move_to_end(key)
                return self._entries[key]
        pgm = read_grid_image(kb, iris, trace)
        if pgm is None:
            return None
        grid = OccupancyGrid(info.metadata, OccupancyGrid.from_files(_yaml_of(info.metadata), pgm).free)
        passable = PassableGrid(grid, robot_radius)
        with self._lock:
            self._entries[key] = passable
            while len(self._entries) > self._max:
                self._entries.popitem(last=False)
        return passable


def _yaml_of(metadata: MapMetadata) -> str:
    """The metadata back in map_server's YAML form (JSON is valid YAML)."""
    return json.dumps({
        "image": metadata.image, "resolution": metadata.resolution, "origin": list(metadata.origin),
        "negate": int(metadata.negate), "occupied_thresh": metadata.occupied_thresh, "free_thresh": metadata.free_thresh,
        "mode": metadata.mode,
    })


GRIDS = GridCache()
"""The process's grid cache. It holds derived data only (keyed by content checksum), never state of record."""
