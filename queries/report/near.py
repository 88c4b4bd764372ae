"""Which of many boxes are near which others: the measures of `queries.boxes`, over arrays at once.

The report manager looks, among every detection of a map, for those near the reference objects (thousands against
dozens); one shapely call per pair would take seconds, so pairs are first kept by the circles around the footprints
(numpy), then measured with shapely's vectorised functions. The measures are those of `queries.boxes`: the distance
between the boxes' nearest points (footprints in the plane, height intervals in z) and the footprints' IoU.

>>> from kb.records import Box
>>> a = box_array([Box(0, 0, 0.5, 0, 1, 1, 1), Box(5, 5, 0.5, 0, 1, 1, 1)])
>>> b = box_array([Box(1.1, 0, 0.5, 0, 1, 1, 1), Box(0.5, 0, 0.5, 0, 1, 1, 1)])
>>> [(int(i), int(j), round(float(d), 3), round(float(u), 3)) for i, j, d, u in zip(*close_pairs(a, b, 0.2))]
[(0, 0, 0.1, 0.0), (0, 1, 0.0, 0.333)]
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely

from kb.records import Box

_BLOCK = 4096
"""Rows of `a` compared with all of `b` at once (bounds the memory of the centre-distance matrix)."""


def box_array(boxes: Sequence[Box]) -> np.ndarray:
    """Boxes as an (n, 7) array of x, y, z, yaw, sx, sy, sz."""
    return np.array([(b.x, b.y, b.z, b.yaw, b.sx, b.sy, b.sz) for b in boxes], dtype=float).reshape(-1, 7)


def footprints(boxes: np.ndarray) -> np.ndarray:
    """The footprint polygons of an (n, 7) box array (as `queries.boxes.footprint`: sides at least 1 mm)."""
    half_x, half_y = np.maximum(boxes[:, 4], 1e-3) / 2, np.maximum(boxes[:, 5], 1e-3) / 2
    cos, sin = np.cos(boxes[:, 3]), np.sin(boxes[:, 3])
    u = np.stack([-half_x, half_x, half_x, -half_x], axis=1)  # the corners in the box's frame, (n, 4)
    v = np.stack([-half_y, -half_y, half_y, half_y], axis=1)
    x = boxes[:, None, 0] + u * cos[:, None] - v * sin[:, None]
    y = boxes[:, None, 1] + u * sin[:, None] + v * cos[:, None]
    return shapely.polygons(np.stack([x, y], axis=-1))


def near_any(a: np.ndarray, b: np.ndarray, limit: float) -> np.ndarray:
    """Which boxes of `a` may be within `limit` of some box of `b` (their footprints' circles are): a boolean mask."""
    mask = np.zeros(len(a), dtype=bool)
    if len(a) == 0 or len(b) == 0:
        return mask
    ra, rb = 0.5 * np.hypot(a[:, 4], a[:, 5]), 0.5 * np.hypot(b[:, 4], b[:, 5])
    for start in range(0, len(a), _BLOCK):
        block = a[start : start + _BLOCK]
        centre = np.hypot(block[:, None, 0] - b[None, :, 0], block[:, None, 1] - b[None, :, 1])
        mask[start : start + _BLOCK] = (centre <= ra[start : start + _BLOCK, None] + rb[None, :] + limit).any(axis=1)
    return mask


def close_pairs(a: np.ndarray, b: np.ndarray, limit: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every pair (i, j) of boxes a[i], b[j] whose nearest points are closer than `limit`: the indices, the distances
    and the footprints' IoU, as four arrays."""
    empty = (np.zeros(0, dtype=int), np.zeros(0, dtype=int), np.zeros(0), np.zeros(0))
    if len(a) == 0 or len(b) == 0:
        return empty
    ra, rb = 0.5 * np.hypot(a[:, 4], a[:, 5]), 0.5 * np.hypot(b[:, 4], b[:, 5])
    rows, cols = [], []
    for start in range(0, len(a), _BLOCK):
        block = a[start : start + _BLOCK]
        centre = np.hypot(block[:, None, 0] - b[None, :, 0], block[:, None, 1] - b[None, :, 1])
        i, j = np.nonzero(centre <= ra[start : start + _BLOCK, None] + rb[None, :] + limit)
        rows.append(i + start)
        cols.append(j)
    i, j = np.concatenate(rows), np.concatenate(cols)
    if len(i) == 0:
        return empty
    used = np.unique(i)
    shapes_a = np.empty(len(a), dtype=object)
    shapes_a[used] = footprints(a[used])
    shapes_b = footprints(b)
    pa, pb = shapes_a[i], shapes_b[j]
    d_xy = shapely.distance(pa, pb)
    d_z = np.maximum(0.0, np.abs(a[i, 2] - b[j, 2]) - (a[i, 6] + b[j, 6]) / 2)
    distance = np.hypot(d_xy, d_z)
    keep = distance < limit
    i, j, distance, pa, pb = i[keep], j[keep], distance[keep], pa[keep], pb[keep]
    inter = shapely.area(shapely.intersection(pa, pb))
    union = shapely.area(pa) + shapely.area(pb) - inter
    iou = np.divide(inter, union, out=np.zeros_like(inter), where=union > 0)
    return i, j, distance, iou
