"""Boxes rotated about z (`kb.records.Box`): footprints, the distance between their nearest points, footprint IoU.

A box is a prism: its footprint (a rectangle turned by its yaw) times its height interval. The distance between
two such prisms is exact: sqrt(d_xy² + d_z²), with d_xy the distance between the footprints and d_z the gap between
the height intervals (the distance between Cartesian products of convex sets).

>>> a, b = Box(0, 0, 0.5, 0, 1, 1, 1), Box(1.3, 0, 0.5, 0, 1, 1, 1)
>>> round(box_distance(a, b), 3), round(footprint_iou(a, Box(0.5, 0, 0.5, 0, 1, 1, 1)), 3)
(0.3, 0.333)
"""

from __future__ import annotations

import math

from shapely import Polygon
from shapely.affinity import rotate

from kb.records import Box


def footprint(box: Box) -> Polygon:
    """A box's footprint in the plane (its rectangle turned about its centre by its yaw)."""
    half_x, half_y = max(box.sx, 1e-3) / 2, max(box.sy, 1e-3) / 2
    rectangle = Polygon([(-half_x, -half_y), (half_x, -half_y), (half_x, half_y), (-half_x, half_y)])
    placed = rotate(rectangle, box.yaw, origin=(0, 0), use_radians=True)
    return Polygon([(x + box.x, y + box.y) for x, y in placed.exterior.coords])


def box_distance(a: Box, b: Box, footprint_a: Polygon | None = None, footprint_b: Polygon | None = None) -> float:
    """The distance between the nearest points of two boxes, metres (0 when they touch or overlap)."""
    d_xy = (footprint_a or footprint(a)).distance(footprint_b or footprint(b))
    d_z = max(0.0, abs(a.z - b.z) - (a.sz + b.sz) / 2)
    return math.hypot(d_xy, d_z)


def footprint_iou(a: Box, b: Box, footprint_a: Polygon | None = None, footprint_b: Polygon | None = None) -> float:
    """Intersection over union of two boxes' footprints."""
    fa, fb = footprint_a or footprint(a), footprint_b or footprint(b)
    if not fa.intersects(fb):
        return 0.0
    inter = fa.intersection(fb).area
    union = fa.area + fb.area - inter
    return inter / union if union > 0 else 0.0
