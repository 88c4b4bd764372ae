"""Shortest paths over an occupancy grid's passable cells: A* for one goal, Dijkstra for several.

Moves go to the 8 neighbours, diagonals only when both cells beside the diagonal are passable (a path never squeezes
between two obstacles that touch at a corner). The heuristic is the octile distance, exact on an empty grid, so A*
returns a shortest 8-connected path. End points that are not on a passable cell (an object on a table, a robot
pose close to a wall) are joined to the nearest passable cell within `reach`, optionally only to cells inside a given
polygon (the end point's room), so that a goal behind a wall is never reached from the wrong side.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely import Polygon

from queries.navigation.occupancy import OccupancyGrid
from queries.navigation.rooms import XY, Route

SQRT2 = math.sqrt(2.0)
DEFAULT_REACH = 1.0
"""How far (metres) an end point may be from the passable cell it is joined to."""


@dataclass(frozen=True)
class _End:
    index: int
    """Flat index of the passable cell in the padded grid."""
    offset: float
    """Straight distance from the end point to that cell's centre, metres."""
    xy: XY


class PassableGrid:
    """The cells where a robot of one radius may be, ready for searches.

    The mask is padded with one blocked cell on every side and flattened, so neighbours are index offsets and
    never fall off the grid.
    """

    def __init__(self, grid: OccupancyGrid, robot_radius: float) -> None:
        self.grid = grid
        self.robot_radius = robot_radius
        self.mask = grid.passable(robot_radius)
        height, width = self.mask.shape
        self.width = width + 2
        padded = np.zeros((height + 2, width + 2), dtype=bool)
        padded[1:-1, 1:-1] = self.mask
        self._flat = padded.ravel().tolist()  # a list indexes ~10x faster than a numpy array from Python
        w = self.width
        self._orthogonal = (1, -1, w, -w)
        self._diagonal = ((w + 1, 1, w), (w - 1, -1, w), (-w + 1, 1, -w), (-w - 1, -1, -w))

    @property
    def free_cells(self) -> int:
        return int(self.mask.sum())

    def _rc(self, index: int) -> tuple[int, int]:
        row, col = divmod(index, self.width)
        return row - 1, col - 1

    def _index(self, row: int, col: int) -> int:
        return (row + 1) * self.width + col + 1

    def join(self, point: XY, *, within: Polygon | None = None, reach: float = DEFAULT_REACH) -> _End | None:
        """The passable cell nearest to `point` (inside `within` when given), at most `reach` metres away."""
        res = self.grid.resolution
        cell = self.grid.cell_of(*point)
        if cell is not None and self.mask[cell]:
            centre = self.grid.centre_of(*cell)
            if within is None or shapely.contains_xy(within.buffer(res), *centre):
                return _End(self._index(*cell), math.dist(point, centre), point)
        # Search a square window of cells around the point (its cell may be off the grid: clamp the window).
        height, width = self.mask.shape
        span = math.ceil(reach / res) + 1
        ox, oy, _ = self.grid.metadata.origin
        row0 = math.floor((point[1] - oy) / res) if cell is None else cell[0]
        col0 = math.floor((point[0] - ox) / res) if cell is None else cell[1]
        r_lo, r_hi = max(row0 - span, 0), min(row0 + span + 1, height)
        c_lo, c_hi = max(col0 - span, 0), min(col0 + span + 1, width)
        if r_lo >= r_hi or c_lo >= c_hi:
            return None
        rows, cols = np.nonzero(self.mask[r_lo:r_hi, c_lo:c_hi])
        if rows.size == 0:
            return None
        rows, cols = rows + r_lo, cols + c_lo
        xs, ys = self.grid.centres(rows, cols)
        distance = np.hypot(xs - point[0], ys - point[1])
        keep = distance <= reach
        if within is not None:
            keep &= shapely.contains_xy(within.buffer(res), xs, ys)
        if not keep.any():
            return None
        best = int(np.argmin(np.where(keep, distance, np.inf)))
        return _End(self._index(int(rows[best]), int(cols[best])), float(distance[best]), point)

    def route(self, start: _End, goal: _End) -> Route | None:
        """The shortest path between two joined end points (A*), or None when the goal cannot be reached."""
        found = self._search(start.index, {goal.index}, heuristic_to=goal.index)
        if goal.index not in found:
            return None
        length_cells, parents = found[goal.index]
        cells = self._trace(parents, goal.index)
        length = length_cells * self.grid.resolution + start.offset + goal.offset
        return Route(length, (start.xy, *self._corners(cells), goal.xy), "grid")

    def lengths(self, start: _End, goals: Sequence[_End | None]) -> list[float | None]:
        """Path lengths from one end point to several (one Dijkstra run that stops once all are settled)."""
        wanted = {g.index for g in goals if g is not None}
        found = self._search(start.index, wanted, heuristic_to=None) if wanted else {}
        out: list[float | None] = []
        for goal in goals:
            if goal is None or goal.index not in found:
                out.append(None)
            else:
                out.append(found[goal.index][0] * self.grid.resolution + start.offset + goal.offset)
        return out

    def _search(self, source: int, targets: set[int], heuristic_to: int | None) -> dict[int, tuple[float, dict[int, int]]]:
        """Settle cells from `source` until every target is settled; for each, its length in cells and the parents."""
        flat, width = self._flat, self.width
        orthogonal, diagonal = self._orthogonal, self._diagonal
        if heuristic_to is not None:
            goal_row, goal_col = divmod(heuristic_to, width)

            def h(i: int) -> float:
                dr, dc = abs(i // width - goal_row), abs(i % width - goal_col)
                return (dr + dc) + (SQRT2 - 2.0) * min(dr, dc)
        else:

            def h(i: int) -> float:
                return 0.0

        best = {source: 0.0}
        parents: dict[int, int] = {}
        done: set[int] = set()
        remaining = set(targets)
        found: dict[int, tuple[float, dict[int, int]]] = {}
        heap = [(h(source), 0.0, source)]
        while heap and remaining:
            _, g, i = heapq.heappop(heap)
            if i in done:
                continue
            done.add(i)
            if i in remaining:
                remaining.discard(i)
                found[i] = (g, parents)
            for step in orthogonal:
                j = i + step
                if flat[j] and j not in done:
                    cost = g + 1.0
                    if cost < best.get(j, math.inf):
                        best[j] = cost
                        parents[j] = i
                        heapq.heappush(heap, (cost + h(j), cost, j))
            for step, side_a, side_b in diagonal:
                j = i + step
                if flat[j] and flat[i + side_a] and flat[i + side_b] and j not in done:
                    cost = g + SQRT2
                    if cost < best.get(j, math.inf):
                        best[j] = cost
                        parents[j] = i
                        heapq.heappush(heap, (cost + h(j), cost, j))
        return found

    def _trace(self, parents: dict[int, int], goal: int) -> list[int]:
        cells = [goal]
        while cells[-1] in parents:
            cells.append(parents[cells[-1]])
        return cells[::-1]

    def _corners(self, cells: list[int]) -> list[XY]:
        """The cells where the path turns (and its two ends), as map-frame points."""
        keep = [cells[0]]
        for a, b, c in zip(cells, cells[1:], cells[2:]):
            if b - a != c - b:
                keep.append(b)
        if len(cells) > 1:
            keep.append(cells[-1])
        return [self.grid.centre_of(*self._rc(i)) for i in keep]
