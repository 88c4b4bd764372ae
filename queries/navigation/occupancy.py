"""ROS map_server occupancy grids: the YAML metadata, the PGM image, free cells, and inflation by a robot's radius.

The semantics are map_server's (wiki.ros.org/map_server, "Image format"): a pixel of value v (of maxval m) has
occupancy p = (m − v) / m, or v / m when `negate` is 1; p > occupied_thresh is occupied, p < free_thresh is free,
anything between is unknown. A robot's centre may only be on a free cell farther than its radius from every cell
that is not free (occupied or unknown): unknown space is treated as an obstacle.

Arrays are indexed [row, col] with row 0 at the *bottom* of the map (the image's last line), so that row grows with y:
cell (row, col) covers x ∈ [ox + col·res, ox + (col+1)·res), y ∈ [oy + row·res, …) before the origin's yaw is applied.

>>> grid = OccupancyGrid.from_files("image: m.pgm\\nresolution: 0.5\\norigin: [0, 0, 0]", b"P5 3 2 255\\n" + bytes([254, 0, 254, 254, 254, 205]))
>>> grid.free.astype(int).tolist()      # bottom row first
[[1, 1, 0], [1, 0, 1]]
>>> grid.cell_of(0.9, 0.2), grid.centre_of(0, 1)
((0, 1), (0.75, 0.25))
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
import yaml

from kb.errors import InvalidInput

MAX_CELLS = 25_000_000
"""The largest grid accepted (5000 × 5000 cells): a house at 5 cm/cell is far smaller."""
MODES = ("trinary", "scale")
_PGM_FIELD = re.compile(rb"\s+|#[^\n]*\n|(\d+)")


@dataclass(frozen=True)
class MapMetadata:
    """The fields of a map_server YAML file that vimantic uses."""

    image: str
    resolution: float
    origin: tuple[float, float, float]
    negate: bool = False
    occupied_thresh: float = 0.65
    free_thresh: float = 0.196
    mode: str = "trinary"


def _number(data: dict[str, object], key: str, default: float | None = None) -> float:
    value = data.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InvalidInput(f"the map YAML's {key!r} must be a finite number, got {value!r}")
    return float(value)


def parse_map_yaml(text: str) -> MapMetadata:
    """The metadata of a map_server YAML file.

    Raises:
        InvalidInput: not YAML, not a mapping, a missing or malformed field, thresholds out of order, mode 'raw'.
    """
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise InvalidInput(f"the map YAML does not parse: {error}") from error
    if not isinstance(data, dict):
        raise InvalidInput(f"the map YAML must be a mapping with image, resolution and origin; got {type(data).__name__}")
    image = data.get("image")
    if not isinstance(image, str) or not image:
        raise InvalidInput(f"the map YAML needs 'image', the PGM file's name; got {image!r}")
    resolution = _number(data, "resolution")
    if not 0.001 <= resolution <= 10.0:
        raise InvalidInput(f"the map YAML's resolution must be between 0.001 and 10 m/cell, got {resolution}")
    origin = data.get("origin")
    if not isinstance(origin, list) or len(origin) != 3:
        raise InvalidInput(f"the map YAML's origin must be [x, y, yaw], got {origin!r}")
    ox, oy, oyaw = (_number({"origin": c}, "origin") for c in origin)
    negate = data.get("negate", 0)
    if negate not in (0, 1) or isinstance(negate, float):
        raise InvalidInput(f"the map YAML's negate must be 0 or 1, got {negate!r}")
    occupied, free = _number(data, "occupied_thresh", 0.65), _number(data, "free_thresh", 0.196)
    if not 0.0 <= free < occupied <= 1.0:
        raise InvalidInput(f"the map YAML needs 0 <= free_thresh < occupied_thresh <= 1, got {free} and {occupied}")
    mode = data.get("mode", "trinary")
    if mode not in MODES:
        raise InvalidInput(f"the map YAML's mode must be one of {', '.join(MODES)}, got {mode!r}")
    return MapMetadata(image, resolution, (ox, oy, oyaw), bool(negate), occupied, free, str(mode))


def parse_pgm(data: bytes) -> tuple[np.ndarray, int]:
    """The pixels of a PGM image (binary P5 or plain P2), top line first, and its maxval.

    Raises:
        InvalidInput: not a PGM, a truncated raster, a grid larger than `MAX_CELLS`.
    """
    magic = data[:2]
    if magic not in (b"P5", b"P2"):
        raise InvalidInput("the grid image must be a PGM file (starting with P5 or P2)")
    tokens: list[int] = []
    position = 2
    while len(tokens) < 3:
        match = _PGM_FIELD.match(data, position)
        if match is None or match.end() == position:
            raise InvalidInput("the PGM header must give width, height and maxval as numbers")
        position = match.end()
        if match.group(1) is not None:
            tokens.append(int(match.group(1)))
    width, height, maxval = tokens
    if not (0 < width and 0 < height and width * height <= MAX_CELLS):
        raise InvalidInput(f"the PGM must be at most {MAX_CELLS} cells, got {width} × {height}")
    if not 0 < maxval < 65536:
        raise InvalidInput(f"the PGM maxval must be between 1 and 65535, got {maxval}")
    if magic == b"P2":
        values = data[position:].split()
        if len(values) < width * height:
            raise InvalidInput(f"the PGM raster has {len(values)} values, {width * height} expected")
        return np.array(values[: width * height], dtype=np.int64).reshape(height, width), maxval
    raster = data[position + 1 :]  # exactly one whitespace byte ends the header
    depth = 1 if maxval < 256 else 2
    if len(raster) < width * height * depth:
        raise InvalidInput(f"the PGM raster is truncated: {len(raster)} bytes for {width} × {height} pixels")
    dtype = np.uint8 if depth == 1 else np.dtype(">u2")
    return np.frombuffer(raster, dtype=dtype, count=width * height).reshape(height, width), maxval


@dataclass(frozen=True)
class OccupancyGrid:
    """An occupancy grid in the map frame: which cells are free, and how cells map to metres."""

    metadata: MapMetadata
    free: np.ndarray
    """bool[height, width], row 0 at the bottom."""

    @classmethod
    def from_files(cls, yaml_text: str, pgm: bytes) -> OccupancyGrid:
        """Read a map_server map from its YAML text and its PGM bytes."""
        metadata = parse_map_yaml(yaml_text)
        pixels, maxval = parse_pgm(pgm)
        occupancy = pixels.astype(np.float64) / maxval if metadata.negate else (maxval - pixels.astype(np.float64)) / maxval
        return cls(metadata, np.ascontiguousarray((occupancy < metadata.free_thresh)[::-1]))

    @property
    def shape(self) -> tuple[int, int]:
        return self.free.shape  # type: ignore[return-value]

    @property
    def resolution(self) -> float:
        return self.metadata.resolution

    def cell_of(self, x: float, y: float) -> tuple[int, int] | None:
        """The (row, col) holding a point of the map frame, or None outside the grid."""
        ox, oy, yaw = self.metadata.origin
        dx, dy = x - ox, y - oy
        if yaw:
            c, s = math.cos(-yaw), math.sin(-yaw)
            dx, dy = c * dx - s * dy, s * dx + c * dy
        row, col = math.floor(dy / self.resolution), math.floor(dx / self.resolution)
        height, width = self.shape
        return (row, col) if 0 <= row < height and 0 <= col < width else None

    def centre_of(self, row: int, col: int) -> tuple[float, float]:
        """The map-frame point at the centre of a cell."""
        xs, ys = self.centres(np.array([row]), np.array([col]))
        return (float(xs[0]), float(ys[0]))

    def centres(self, rows: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cell centres in the map frame, vectorised."""
        ox, oy, yaw = self.metadata.origin
        dx, dy = (cols + 0.5) * self.resolution, (rows + 0.5) * self.resolution
        if yaw:
            c, s = math.cos(yaw), math.sin(yaw)
            dx, dy = c * dx - s * dy, s * dx + c * dy
        return ox + dx, oy + dy

    def passable(self, robot_radius: float) -> np.ndarray:
        """Where a robot of `robot_radius` metres may put its centre: free cells away from every non-free cell."""
        if robot_radius < 0 or not math.isfinite(robot_radius):
            raise InvalidInput(f"the robot radius must be a finite number of metres >= 0, got {robot_radius}")
        return self.free & ~dilate(~self.free, robot_radius / self.resolution)


def dilate(mask: np.ndarray, radius_cells: float) -> np.ndarray:
    """`mask` grown by a disk: a cell is set when a set cell's centre is within `radius_cells` of its centre.

    The disk is split into horizontal spans, one per row offset dy, of half-width ⌊√(r² − dy²)⌋. The mask grown
    along its rows by every half-width k = 0..r is built incrementally (span k = span k−1 | the mask shifted by ±k),
    then each row offset ORs in its span shifted by dy: about 4r whole-array boolean operations instead of the
    πr² of one shift per disk cell.

    >>> dilate(np.eye(1, 5, 2, dtype=bool), 1.0).astype(int).tolist()
    [[0, 1, 1, 1, 0]]
    """
    r = math.floor(radius_cells + 1e-9)
    if r <= 0:
        return mask.copy()
    height, width = mask.shape
    padded = np.pad(mask, r, constant_values=False)
    spans = [padded]
    for k in range(1, r + 1):
        grown = spans[-1].copy()
        grown[:, k:] |= padded[:, :-k]
        grown[:, :-k] |= padded[:, k:]
        spans.append(grown)
    out = np.zeros((height, width), dtype=bool)
    for dy in range(-r, r + 1):
        half = math.floor(math.sqrt(max(radius_cells**2 - dy**2, 0.0)) + 1e-9)
        out |= spans[half][r + dy : r + dy + height, r : r + width]
    return out
