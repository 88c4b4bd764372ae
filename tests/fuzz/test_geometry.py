"""The frame transform and yaw-box geometry under arbitrary finite input.

Properties: composing a box with a pose and then with the pose's inverse gives the box back; the composed yaw
is normalised to (-π, π] and means the same angle; extents never change; the union of two boxes holds both
footprints and height intervals, keeps the first box's yaw and is the smallest such box; the distance between
boxes is symmetric, non-negative, zero for a box and itself and never more than the centres' distance.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ingest.frames import compose, normalise_angle
from ingest.geometry import box_distance, contains_point, footprint_corners, union_box
from kb.records import Box, Pose

pytestmark = pytest.mark.fuzz  # quick here, long under `make fuzz` (see tests.fuzz.profiles)

COORDINATE = st.floats(min_value=-1e3, max_value=1e3, allow_nan=False, allow_infinity=False)
ANGLE = st.floats(min_value=-50.0, max_value=50.0, allow_nan=False, allow_infinity=False)
EXTENT = st.floats(min_value=0.0, max_value=10.0, allow_nan=False, allow_infinity=False)
POSES = st.builds(Pose, COORDINATE, COORDINATE, COORDINATE, ANGLE)
BOXES = st.builds(Box, COORDINATE, COORDINATE, COORDINATE, ANGLE, EXTENT, EXTENT, EXTENT)
EPS = 1e-7


def inverse(pose: Pose) -> Pose:
    """The pose that undoes `pose`: rotate back by -yaw, then translate by -Rᵀt."""
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    return Pose(-(c * pose.x + s * pose.y), -(-s * pose.x + c * pose.y), -pose.z, -pose.yaw)


def same_angle(a: float, b: float) -> bool:
    return abs(math.remainder(a - b, math.tau)) <= 1e-9


@given(POSES, BOXES)
def test_composing_with_the_inverse_pose_gives_the_box_back(pose: Pose, box: Box) -> None:
    back = compose(inverse(pose), compose(pose, box))
    scale = 1.0 + abs(pose.x) + abs(pose.y) + abs(box.x) + abs(box.y)
    assert abs(back.x - box.x) <= EPS * scale and abs(back.y - box.y) <= EPS * scale
    assert abs(back.z - box.z) <= EPS * scale
    assert same_angle(back.yaw, box.yaw)
    assert (back.sx, back.sy, back.sz) == (box.sx, box.sy, box.sz)


@given(POSES, BOXES)
def test_the_composed_yaw_is_normalised_and_means_the_same_angle(pose: Pose, box: Box) -> None:
    composed = compose(pose, box)
    assert -math.pi < composed.yaw <= math.pi
    assert same_angle(composed.yaw, pose.yaw + box.yaw)
    # the centre keeps its distance from the pose (a rigid motion)
    assert math.isclose(math.hypot(composed.x - pose.x, composed.y - pose.y), math.hypot(box.x, box.y), rel_tol=1e-9, abs_tol=1e-6)


@given(st.floats(min_value=-1e6, max_value=1e6, allow_nan=False))
def test_normalise_angle_lands_in_the_half_open_interval(angle: float) -> None:
    wrapped = normalise_angle(angle)
    assert -math.pi < wrapped <= math.pi
    assert math.isclose(math.cos(wrapped), math.cos(angle), abs_tol=1e-6) and math.isclose(math.sin(wrapped), math.sin(angle), abs_tol=1e-6)


def _in_frame(base: Box, x: float, y: float) -> tuple[float, float]:
    c, s = math.cos(base.yaw), math.sin(base.yaw)
    dx, dy = x - base.x, y - base.y
    return c * dx + s * dy, -s * dx + c * dy


@given(BOXES, BOXES)
def test_the_union_holds_both_boxes_and_is_the_smallest_with_the_first_yaw(a: Box, b: Box) -> None:
    union = union_box(a, b)
    assert union.yaw == a.yaw
    corners = footprint_corners(a) + footprint_corners(b)
    us, vs = zip(*(_in_frame(union, x, y) for x, y in corners), strict=True)
    scale = 1.0 + max(abs(a.x), abs(a.y), abs(b.x), abs(b.y))
    tolerance = EPS * scale
    assert max(abs(u) for u in us) <= union.sx / 2 + tolerance and max(abs(v) for v in vs) <= union.sy / 2 + tolerance
    # smallest: the corners reach every side
    assert max(us) - min(us) >= union.sx - tolerance and max(vs) - min(vs) >= union.sy - tolerance
    low, high = min(a.z - a.sz / 2, b.z - b.sz / 2), max(a.z + a.sz / 2, b.z + b.sz / 2)
    assert math.isclose(union.z - union.sz / 2, low, abs_tol=tolerance) and math.isclose(union.z + union.sz / 2, high, abs_tol=tolerance)


@given(BOXES, BOXES)
def test_box_distance_is_a_symmetric_lower_bound_of_the_centre_distance(a: Box, b: Box) -> None:
    d = box_distance(a, b)
    assert d >= 0.0
    assert math.isclose(d, box_distance(b, a), rel_tol=1e-9, abs_tol=1e-9)
    assert d <= math.dist((a.x, a.y, a.z), (b.x, b.y, b.z)) + 1e-9
    assert box_distance(a, a) == 0.0
    assert contains_point(a, a.x, a.y)
