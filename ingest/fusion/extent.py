"""An object's box estimated robustly from its detections' boxes, instead of the paper's ever-growing union.

The box is six edges along the object's own axes (u, v in the plane, turned by the object's yaw, and z). Each
detection's box is projected onto those axes and pulls every edge towards its own edge, by a running-mean gain
(at most `extent_window` detections, weighted by the detection's precision), fully when it lies outside the
estimate and by `inside_gain` when inside:
- a box the camera saw whole (no side at the border of the image or its depth range) is a full measurement:
  inside gain 1, a plain running mean, so noise does not inflate the box;
- a box cut by the border of the image is censored: the object goes on beyond the border, so its edges there say
  only "at least this far": inside gain 0, it can widen the estimate (a box that grows as more of it is seen) but
  never shrink it; and an estimate made only of such boxes is a bound, not a measurement: the first whole view
  that reaches beyond it replaces it;
- when the camera is unknown, a compromise (`FusionParameters.inside_gain`): the edges are then expectiles, which a
  few partial views barely move.
A box that bled into the background is one pull among many and is averaged away, where the union keeps it for ever.

>>> from kb.records import Box
>>> extent = Extent.of(Box(0, 0, 0.5, 0, 1.0, 1.0, 1.0))
>>> for _ in range(10):
...     extent.update(extent.project(Box(0.25, 0, 0.5, 0, 0.5, 1.0, 1.0)), 1.0, None, 20, (True, False))  # cut
>>> round(extent.box().sx, 2)  # censored views never shrink it
1.0
>>> extent.update(extent.project(Box(0.1, 0, 0.5, 0, 1.4, 1.0, 1.0)), 1.0, None, 20, (True, False))  # wider
>>> round(extent.box().sx, 2)
1.03
"""

from __future__ import annotations

import math

from kb.records import Box

_CORNERS = ((0.5, 0.5), (-0.5, 0.5), (-0.5, -0.5), (0.5, -0.5))
MIN_SIZE = 0.005


class Extent:
    """Edges [u_low, u_high, v_low, v_high, z_low, z_high] of a box turned by `yaw`, and how many boxes made them."""

    __slots__ = ("yaw", "cos", "sin", "edges", "count", "bounds")

    def __init__(self, yaw: float, edges: list[float], count: int, bounds: list[bool] | None = None) -> None:
        self.yaw = yaw
        self.cos, self.sin = math.cos(yaw), math.sin(yaw)
        self.edges = edges
        self.count = count
        self.bounds = [False] * 6 if bounds is None else bounds
        """Which edges are only bounds (made by censored boxes alone) rather than measurements."""

    @classmethod
    def of(cls, box: Box, censored: tuple[bool, bool] = (False, False)) -> Extent:
        """The extent of one box, in its own axes; its edges only bounds where it is `censored` (plane, height)."""
        extent = cls(box.yaw, [0.0] * 6, 1, [censored[0]] * 4 + [censored[1]] * 2)
        extent.edges = list(extent.project(box))
        return extent

    def project(self, box: Box) -> tuple[float, float, float, float, float, float]:
        """The box's bounds along this extent's axes."""
        c, s = self.cos, self.sin
        bc, bs = math.cos(box.yaw), math.sin(box.yaw)
        # Half-extents of the box along u and v: the support of a turned rectangle along a direction.
        du = c * bc + s * bs  # cos(box.yaw - yaw)
        dv = s * bc - c * bs  # sin(yaw - box.yaw)
        half_u = 0.5 * (abs(du) * box.sx + abs(dv) * box.sy)
        half_v = 0.5 * (abs(dv) * box.sx + abs(du) * box.sy)
        u = c * box.x + s * box.y
        v = -s * box.x + c * box.y
        half_z = 0.5 * box.sz
        return (u - half_u, u + half_u, v - half_v, v + half_v, box.z - half_z, box.z + half_z)

    def update(
        self, projected: tuple[float, ...], weight: float, inside_gain: float | None, window: int, censored: tuple[bool, bool] = (False, False)
    ) -> None:
        """Pull the edges towards a detection's `projected` edges (see the module docstring).

        `inside_gain` None: the camera is known, and `censored` (plane, height) says which edges are bounds only
        (inside gain 0) and which measurements (inside gain 1); otherwise the given gain for every edge.
        """
        self.count += 1
        gain = weight / min(self.count, window)
        edges, bounds = self.edges, self.bounds
        for k in range(6):
            edge, seen = edges[k], projected[k]
            outward = seen < edge if k % 2 == 0 else seen > edge
            cut = censored[0] if k < 4 else censored[1]
            if inside_gain is None:
                if bounds[k] and not cut:
                    # A measurement of an edge known so far only as a bound: beyond it, it is the edge; inside it,
                    # noise around it.
                    edges[k] = seen if outward else edge + gain * (seen - edge)
                    bounds[k] = False
                    continue
                inside = 0.0 if cut else 1.0
            else:
                inside = inside_gain
            edges[k] = edge + (gain if outward else gain * inside) * (seen - edge)
        for k in (0, 2, 4):
            if edges[k + 1] - edges[k] < MIN_SIZE:
                middle = 0.5 * (edges[k] + edges[k + 1])
                edges[k], edges[k + 1] = middle - MIN_SIZE / 2, middle + MIN_SIZE / 2

    def box(self) -> Box:
        """The estimated box (in the map frame)."""
        u_low, u_high, v_low, v_high, z_low, z_high = self.edges
        u, v = 0.5 * (u_low + u_high), 0.5 * (v_low + v_high)
        c, s = self.cos, self.sin
        return Box(c * u - s * v, s * u + c * v, 0.5 * (z_low + z_high), self.yaw, u_high - u_low, v_high - v_low, z_high - z_low)

    def centre(self) -> tuple[float, float]:
        u_low, u_high, v_low, v_high = self.edges[:4]
        u, v = 0.5 * (u_low + u_high), 0.5 * (v_low + v_high)
        return self.cos * u - self.sin * v, self.sin * u + self.cos * v
