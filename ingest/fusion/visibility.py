"""What a robot's camera should have seen: its field of view, depth range and the walls in its line of sight.

A `CameraView` is one look: the robot's pose plus its camera (yaw offset, height, fields of view, depth range).
`expected_detection` says how likely the detector was to fire on an object's box in that look: zero unless the box's
centre is inside the field of view (minus a margin for heading error), within the depth range, with enough of its
height in the vertical field of view and no wall in between; otherwise the detector's best rate, scaled by the share
of the box's footprint in view and by its apparent size (small or far things are found less often). `clipped` says
whether a detected box reaches the border of the image or the depth range, so that its edges there are censored
(see `extent`).

>>> from kb.records import Box, CameraRecord, Pose
>>> view = CameraView(Pose(0, 0, 0, 0), CameraRecord())
>>> round(view.expected_detection(Box(2.0, 0, 0.8, 0, 0.5, 0.5, 0.8), DEFAULT_PARAMETERS, None), 2)
0.9
>>> view.expected_detection(Box(0, 2.0, 0.8, 0, 0.5, 0.5, 0.8), DEFAULT_PARAMETERS, None)  # beside the robot
0.0
"""

from __future__ import annotations

import math

from ingest.fusion.parameters import DEFAULT_PARAMETERS, FusionParameters
from ingest.fusion.walls import Walls
from kb.records import Box, CameraRecord, Pose

_INSET = 0.85
_CORNERS = ((0.5, 0.5), (-0.5, 0.5), (-0.5, -0.5), (0.5, -0.5))
_CLIP_MARGIN = 0.03  # radians: a detected box this close to the image border is taken to be cut by it
_WALL_CLEARANCE = 0.1  # metres


class CameraView:
    """One look of one camera: where it stood, where it pointed and what it covers."""

    __slots__ = ("x", "y", "cos", "sin", "z", "near", "far", "tan_v", "tan_view", "tan_clip", "tan_clip_v", "camera")

    def __init__(self, pose: Pose, camera: CameraRecord, params: FusionParameters = DEFAULT_PARAMETERS) -> None:
        heading = pose.yaw + camera.yaw
        self.x, self.y = pose.x, pose.y
        self.cos, self.sin = math.cos(heading), math.sin(heading)
        self.z = pose.z + camera.z
        self.near, self.far = camera.min_range, camera.max_range
        self.tan_v = math.tan(camera.vfov / 2)
        self.tan_view = math.tan(max(0.0, camera.hfov / 2 - params.fov_margin))
        """The half field of view an object must be inside to count as seen (a margin off for heading error)."""
        self.tan_clip = math.tan(max(0.0, camera.hfov / 2 - _CLIP_MARGIN))
        self.tan_clip_v = math.tan(max(0.0, camera.vfov / 2 - _CLIP_MARGIN))
        self.camera = camera

    def _local(self, x: float, y: float) -> tuple[float, float]:
        dx, dy = x - self.x, y - self.y
        return self.cos * dx + self.sin * dy, -self.sin * dx + self.cos * dy

    def expected_detection(self, box: Box, params: FusionParameters, walls: Walls | None) -> float:
        """P(the detector fires on `box` in this look), 0 when the box is not in view (see the module docstring)."""
        depth, lateral = self._local(box.x, box.y)
        if depth < self.near + params.range_margin or depth > self.far - params.range_margin:
            return 0.0
        tan_h = self.tan_view
        if abs(lateral) > depth * tan_h:
            return 0.0
        reach = depth * self.tan_v
        low, high = box.z - box.sz / 2, box.z + box.sz / 2
        height = max(high - low, 1e-6)
        overlap = min(high, self.z + reach) - max(low, self.z - reach)
        if overlap < params.vertical_share * height:
            return 0.0
        if walls is not None:
            # The line of sight ends a little short of the centre: a box against a wall (a picture, a tv) may have
            # its estimated centre just behind it.
            distance = math.hypot(depth, lateral)
            short = min(_WALL_CLEARANCE, 0.5 * distance) / max(distance, 1e-6)
            if walls.blocks(self.x, self.y, box.x - short * (box.x - self.x), box.y - short * (box.y - self.y)):
                return 0.0
        c, s = math.cos(box.yaw), math.sin(box.yaw)
        inside = 1
        for u, v in _CORNERS:
            du, dv = _INSET * u * box.sx, _INSET * v * box.sy
            d, lat = self._local(box.x + c * du - s * dv, box.y + s * du + c * dv)
            if self.near <= d <= self.far and abs(lat) <= d * tan_h:
                inside += 1
        distance = math.hypot(depth, lateral)
        apparent = max(box.sx, box.sy, box.sz) / max(distance, 1e-6)
        return params.max_detection * (inside / 5.0) * min(1.0, apparent / params.apparent_size)

    def clipped(self, box: Box) -> tuple[bool, bool]:
        """Whether a box seen in this look reaches the border of the image or of the depth range: (in the plane,
        in height)."""
        c, s = math.cos(box.yaw), math.sin(box.yaw)
        tan_h = self.tan_clip
        nearest = math.inf
        plane = False
        for u, v in _CORNERS:
            du, dv = u * box.sx, v * box.sy
            d, lat = self._local(box.x + c * du - s * dv, box.y + s * du + c * dv)
            if d < self.near or d > self.far or abs(lat) > d * tan_h:
                plane = True
            nearest = min(nearest, d)
        reach = max(nearest, 0.0) * self.tan_clip_v
        return plane, box.z + box.sz / 2 > self.z + reach or box.z - box.sz / 2 < self.z - reach
