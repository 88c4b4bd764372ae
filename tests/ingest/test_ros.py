"""ROS messages of the original ViMantic and tf as v1 messages: corners -> yaw boxes, stamps, tf, sequence numbers."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from ingest.geometry import footprint
from ingest.ros import (
    DetectionArray,
    Header,
    RosMessageError,
    SemanticObjectArray,
    SequenceNumbers,
    TFMessage,
    Time,
    detections_from_array,
    detections_from_semantic_objects,
    detections_of,
    parse,
    uses_ros2_time,
)
from ingest.rosgeometry import TfTree, Transform, box_from_corners, quaternion_of_yaw
from ingest.rostf import TfLocalizer, pose_frame, robot_name_of
from kb.records import Box
from tests.rosbridge_builders import box_corners

YAWS = [math.radians(d) for d in range(-180, 180, 15)]


def same_box(got: Box, want: Box, *, tolerance: float) -> bool:
    """The same footprint (whatever the yaw's representation) and the same height interval."""
    area = footprint(got).symmetric_difference(footprint(want)).area
    perimeter = 2 * (want.sx + want.sy)
    return area <= tolerance * perimeter and abs(got.z - want.z) <= tolerance and abs(got.sz - want.sz) <= 2 * tolerance


def point(x: float, y: float, z: float) -> dict[str, float]:
    return {"x": x, "y": y, "z": z}


def detection(corners: np.ndarray, *scores: tuple[str, float]) -> dict[str, Any]:
    return {"scores": [{"id": c, "score": s} for c, s in scores], "corners": [point(*p) for p in corners.tolist()], "occluded_corners": 0}


def pose(x: float, y: float, z: float, yaw: float) -> dict[str, Any]:
    qx, qy, qz, qw = quaternion_of_yaw(yaw)
    return {"position": point(x, y, z), "orientation": {"x": qx, "y": qy, "z": qz, "w": qw}}


# ---------------------------------------------------------------- corners -> box


@pytest.mark.parametrize("yaw", YAWS)
def test_corners_in_open3d_order_give_the_box_in_every_yaw(yaw: float) -> None:
    want = Box(1.0, -2.0, 0.45, yaw, 0.8, 0.4, 0.9)
    got = box_from_corners(box_corners((1.0, -2.0, 0.45), (0.8, 0.4, 0.9), yaw))
    assert same_box(got, want, tolerance=1e-9)
    assert (got.sx, got.sy) == pytest.approx((0.8, 0.4))
    assert -math.pi / 2 < got.yaw <= math.pi / 2  # the longer side's heading, a rectangle being the same turned by π
    assert math.sin(got.yaw - yaw) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("yaw", YAWS)
def test_noisy_corners_give_the_box_within_the_noise(yaw: float) -> None:
    rng = np.random.default_rng(round(math.degrees(yaw)) + 1000)
    corners = box_corners((2.0, 1.0, 0.3), (0.6, 0.3, 0.6), yaw) + rng.normal(0.0, 0.005, (8, 3))
    got = box_from_corners(corners)
    assert same_box(got, Box(2.0, 1.0, 0.3, yaw, 0.6, 0.3, 0.6), tolerance=0.02)
    assert abs(math.sin(got.yaw - yaw)) < math.radians(3)


@pytest.mark.parametrize("yaw", YAWS[::3])
def test_the_corner_order_does_not_matter(yaw: float) -> None:
    corners = box_corners((0.5, 0.5, 1.0), (1.2, 0.5, 0.7), yaw)
    want = box_from_corners(corners)
    rng = np.random.default_rng(7)
    for _ in range(5):
        shuffled = box_from_corners(rng.permutation(corners))
        assert same_box(shuffled, want, tolerance=1e-9)
    # The order in Detection.msg's old comment: the top face's four corners, then the bottom's.
    top_then_bottom = corners[[2, 7, 4, 5, 0, 1, 6, 3]]
    assert same_box(box_from_corners(top_then_bottom), want, tolerance=1e-9)


def test_a_tilted_box_keeps_its_true_sizes_about_its_most_vertical_axis() -> None:
    got = box_from_corners(box_corners((1.0, 1.0, 0.8), (0.8, 0.4, 0.9), 0.7, pitch=math.radians(8)))
    assert (got.sx, got.sy, got.sz) == pytest.approx((0.8, 0.4, 0.9))
    assert math.sin(got.yaw - 0.7) == pytest.approx(0.0, abs=1e-9)
    assert (got.x, got.y, got.z) == pytest.approx((1.0, 1.0, 0.8))


@pytest.mark.parametrize("yaw", [0.0, 0.3, 1.2, -2.5])
def test_square_footprints_and_thin_boxes(yaw: float) -> None:
    cube = box_from_corners(box_corners((0, 0, 0.25), (0.5, 0.5, 0.5), yaw))
    assert same_box(cube, Box(0, 0, 0.25, yaw, 0.5, 0.5, 0.5), tolerance=1e-9)
    tv = box_from_corners(box_corners((3, 1, 1.2), (1.0, 0.04, 0.6), yaw))
    assert same_box(tv, Box(3, 1, 1.2, yaw, 1.0, 0.04, 0.6), tolerance=1e-9)
    rug = box_from_corners(box_corners((1, 1, 0.0), (2.0, 1.0, 0.0), yaw))  # no height at all
    assert same_box(rug, Box(1, 1, 0.0, yaw, 2.0, 1.0, 0.0), tolerance=1e-9)


def test_corners_that_are_not_eight_finite_points_are_refused() -> None:
    with pytest.raises(ValueError, match="8 corners"):
        box_from_corners([(0.0, 0.0, 0.0)] * 7)
    with pytest.raises(ValueError, match="NaN"):
        box_from_corners([(math.nan, 0.0, 0.0)] + [(0.0, 0.0, 0.0)] * 7)


# ---------------------------------------------------------------- stamps and shapes


@pytest.mark.parametrize(
    "stamp",
    [
        {"secs": 1607510400, "nsecs": 250_000_000},
        {"data": {"secs": 1607510400, "nsecs": 250_000_000}},  # the Unity publishers' wrapping
        {"sec": 1607510400, "nanosec": 250_000_000},  # ROS 2
        {"data": {"sec": 1607510400, "nanosec": 250_000_000}},
    ],
)
def test_stamps_wrapped_or_not_read_the_same(stamp: dict[str, Any]) -> None:
    header = parse(Header, {"seq": 3, "stamp": stamp, "frame_id": "/map"})
    assert header.stamp.seconds == pytest.approx(1607510400.25)
    assert header.stamp.microseconds == 1607510400_250000


def test_ros2_stamps_are_recognised() -> None:
    assert uses_ros2_time({"header": {"stamp": {"data": {"sec": 1, "nanosec": 2}}}})
    assert uses_ros2_time({"transforms": [{"header": {"stamp": {"sec": 1, "nanosec": 2}}}]})
    assert not uses_ros2_time({"header": {"stamp": {"secs": 1, "nsecs": 2}}})


@pytest.mark.parametrize(
    ("msg", "where"),
    [
        ({"stamp": {"secs": -1, "nsecs": 0}}, "stamp.secs"),
        ({"stamp": {"secs": 1, "nsecs": 2_000_000_000}}, "stamp.nsecs"),
        ({"stamp": "yesterday"}, "stamp"),
        ({"frame_id": 3}, "frame_id"),
    ],
)
def test_bad_headers_say_which_field(msg: dict[str, Any], where: str) -> None:
    with pytest.raises(RosMessageError, match=where):
        parse(Header, msg)


def test_bad_detection_arrays_are_refused_with_the_field_at_fault() -> None:
    good = detection(box_corners((1, 1, 0.5), (0.2, 0.2, 0.2), 0.0), ("cup", 0.9))
    cases = [
        ({"detections": [{**good, "corners": good["corners"][:7]}]}, "detections.0.corners"),
        ({"detections": [{**good, "scores": []}]}, "detections.0.scores"),
        ({"detections": [{**good, "scores": [{"id": "cup", "score": 1.5}]}]}, "detections.0.scores.0.score"),
        ({"detections": [{**good, "corners": [point(math.nan, 0, 0)] * 8}]}, "detections.0.corners.0.x"),
        ({"origin": {"position": {"x": "far"}}}, "origin.position.x"),
        ({"detections": "many"}, "detections"),
    ]
    for msg, where in cases:
        with pytest.raises(RosMessageError, match=where.replace(".", r"\.")):
            parse(DetectionArray, msg)
    with pytest.raises(RosMessageError, match="JSON object"):
        parse(DetectionArray, [good])


# ---------------------------------------------------------------- DetectionArray, SemanticObjectArray


def test_a_detection_array_becomes_v1_detections_in_the_map_frame() -> None:
    corners = box_corners((2.0, 1.0, 0.45), (0.5, 0.5, 0.9), 0.4)
    array = parse(
        DetectionArray,
        {
            "header": {"seq": 7, "stamp": {"data": {"secs": 1000, "nsecs": 500_000_000}}, "frame_id": "/map"},
            "origin": pose(1.0, 0.5, 1.2, 0.3),
            "detections": [detection(corners, ("couch", 0.1), ("chair", 0.85), ("chair", 0.6))],
        },
    )
    message = detections_from_array(array, robot="giraff", seq=42, stamp=1000.5)
    assert (message.robot, message.seq, message.stamp, message.frame) == ("giraff", 42, 1000.5, "map")
    assert message.robot_pose is not None
    assert (message.robot_pose.x, message.robot_pose.y, message.robot_pose.z) == (1.0, 0.5, 0.0)  # on the ground
    assert message.robot_pose.yaw == pytest.approx(0.3)
    (det,) = message.detections
    assert (det.category, det.score) == ("chair", 0.85)
    assert det.scores == {"couch": 0.1, "chair": 0.85}
    box = Box(det.position.x, det.position.y, det.position.z, det.yaw, det.size.x, det.size.y, det.size.z)
    assert same_box(box, Box(2.0, 1.0, 0.45, 0.4, 0.5, 0.5, 0.9), tolerance=1e-9)


def test_a_box_over_the_v1_limits_is_refused_with_where() -> None:
    huge = {"detections": [detection(box_corners((0, 0, 1), (150.0, 1.0, 1.0), 0.0), ("sofa", 0.9))]}
    with pytest.raises(RosMessageError, match=r"detections\.0\.size\.x: Input should be less than or equal to 100"):
        detections_from_array(parse(DetectionArray, huge), robot="r", seq=1, stamp=1.0)


def test_a_detection_array_in_another_frame_is_placed_by_tf() -> None:
    tree = TfTree()
    tree.set("map", "odom", Transform.of((10.0, 0.0, 0.0), quaternion_of_yaw(math.pi / 2)))
    corners = box_corners((1.0, 0.0, 0.5), (0.4, 0.2, 1.0), 0.0)
    msg = {"header": {"frame_id": "odom"}, "origin": pose(0, 0, 1, 0), "detections": [detection(corners, ("tv", 0.9))]}
    message = detections_from_array(parse(DetectionArray, msg), robot="r", seq=1, stamp=1.0, tf=tree)
    (det,) = message.detections
    assert (det.position.x, det.position.y, det.position.z) == pytest.approx((10.0, 1.0, 0.5))
    assert math.sin(det.yaw - math.pi / 2) == pytest.approx(0.0, abs=1e-9)
    assert message.robot_pose is not None and message.robot_pose.x == pytest.approx(10.0)
    with pytest.raises(RosMessageError, match="no tf from 'map' to 'odom'"):
        detections_from_array(parse(DetectionArray, msg), robot="r", seq=1, stamp=1.0, tf=TfTree())


def test_paper_era_semantic_objects_become_detections() -> None:
    msg = {
        "header": {"stamp": {"secs": 5, "nsecs": 0}, "frame_id": "map"},
        "semanticObjects": [
            {"id": "Bed_3", "scores": [{"id": "bed", "score": 0.95}], "pose": pose(3.0, 2.0, 0.3, 1.0), "roomId": "x", "detections": 4,
             "roomType": "Bedroom", "size": point(2.0, 1.6, 0.6)},
        ],
    }
    message = detections_from_semantic_objects(parse(SemanticObjectArray, msg), robot="r", seq=9, stamp=5.0)
    (det,) = message.detections
    assert (det.category, det.score, det.scores) == ("bed", 0.95, None)
    assert (det.position.x, det.position.y, det.position.z, det.yaw) == pytest.approx((3.0, 2.0, 0.3, 1.0))
    assert (det.size.x, det.size.y, det.size.z) == (2.0, 1.6, 0.6)
    assert message.robot_pose is None and message.frame == "map"


def test_detections_of_numbers_a_resent_message_the_same() -> None:
    msg = {"header": {"stamp": {"secs": 50, "nsecs": 0}}, "detections": []}
    first = detections_of("detections", msg, robot="r", seqs=SequenceNumbers(started=1.0), received=60.0, tf=None)
    after_reconnect = detections_of("detections", msg, robot="r", seqs=SequenceNumbers(started=70.0), received=80.0, tf=None)
    assert first.seq == after_reconnect.seq == 4 * 50_000_000
    assert first.stamp == 50.0
    unstamped = detections_of("detections", {}, robot="r", seqs=SequenceNumbers(started=1.0), received=60.0, tf=None)
    assert unstamped.stamp == 60.0  # the time of arrival stands in for a zero stamp


# ---------------------------------------------------------------- tf -> localization


def tf_message(*transforms: tuple[str, str, float, float, float], secs: int = 100, nsecs: int = 0) -> TFMessage:
    return parse(
        TFMessage,
        {
            "transforms": [
                {"header": {"stamp": {"secs": secs, "nsecs": nsecs}, "frame_id": parent}, "child_frame_id": child,
                 "transform": {"translation": point(x, y, 0.0), "rotation": dict(zip("xyzw", quaternion_of_yaw(yaw), strict=True))}}
                for parent, child, x, y, yaw in transforms
            ]
        },
    )


def test_tf_through_odom_gives_the_robots_pose_on_the_ground() -> None:
    localizer = TfLocalizer(robot="giraff")
    msg = tf_message(("/map", "odom", 1.0, 0.0, math.pi / 2), ("odom", "base_link", 2.0, 0.0, 0.1))
    localizer.accept(msg)
    got = localizer.localization(msg, seqs=SequenceNumbers(started=0.0), received=200.0)
    assert got is not None
    assert (got.robot, got.stamp, got.seq % 4) == ("giraff", 100.0, 2)
    assert (got.pose.x, got.pose.y, got.pose.z, got.pose.yaw) == pytest.approx((1.0, 2.0, 0.0, math.pi / 2 + 0.1))


def test_robot_names_and_pose_frames_come_from_the_tf_frames() -> None:
    assert robot_name_of(tf_message(("odom", "rb1/base_link", 0, 0, 0))) == "rb1"
    assert robot_name_of(tf_message(("map", "odom", 0, 0, 0), ("map", "giraff_camera", 1, 1, 0))) == "giraff_camera"
    assert robot_name_of(tf_message(("map", "odom", 0, 0, 0), ("odom", "base_link", 0, 0, 0))) is None
    tree = TfTree()
    tree.set("map", "camera", Transform.of((1, 2, 1.2), (0, 0, 0, 1)))
    assert pose_frame(tree, "giraff") == "camera"  # the original robots' map -> camera
    tree.set("camera", "base_link", Transform.of((0, 0, -1.2), (0, 0, 0, 1)))
    assert pose_frame(tree, "giraff") == "base_link"
    assert pose_frame(tree, "giraff", "camera") == "camera"
    assert pose_frame(tree, "giraff", "nowhere") is None


def test_localizations_are_throttled_and_only_follow_the_robots_frames() -> None:
    localizer = TfLocalizer(robot="r", min_interval=0.1)
    seqs = SequenceNumbers(started=0.0)
    poses = []
    for i in range(10):  # 50 Hz for 0.2 s of stamp time
        msg = tf_message(("map", "base_link", 0.01 * i, 0.0, 0.0), secs=100, nsecs=20_000_000 * i)
        localizer.accept(msg)
        poses.append(localizer.localization(msg, seqs=seqs, received=0.0))
    assert [p.stamp for p in poses if p is not None] == pytest.approx([100.0, 100.1])
    other = tf_message(("map", "some_marker", 5.0, 5.0, 0.0), secs=101)
    localizer.accept(other)
    assert localizer.localization(other, seqs=seqs, received=0.0) is None


# ---------------------------------------------------------------- sequence numbers


def test_sequence_numbers_come_from_stamps_and_keep_lanes_apart() -> None:
    seqs = SequenceNumbers(started=1000.0)
    stamped = parse(Header, {"seq": 0, "stamp": {"secs": 10, "nsecs": 1000}})
    assert seqs.number("detections", stamped, 0.0) == 4 * 10_000_001
    assert seqs.number("tf", stamped, 0.0) == 4 * 10_000_001 + 2  # same stamp, other lane: no collision
    assert seqs.number("detections", stamped, 0.0) == 4 * 10_000_001  # an exact repeat: the same number
    same_stamp_new_seq = parse(Header, {"seq": 1, "stamp": {"secs": 10, "nsecs": 1000}})
    assert seqs.number("detections", same_stamp_new_seq, 0.0) == 4 * 10_000_002  # a new message: never lost


def test_unstamped_headers_number_by_their_seq_offset_by_the_connection() -> None:
    first = SequenceNumbers(started=100.0)
    numbers = [first.number("detections", parse(Header, {"seq": s}), 0.0) for s in (0, 1, 2)]
    assert numbers == [4 * (100_000_000 + s) for s in (0, 1, 2)]
    later = SequenceNumbers(started=200.0)  # the node restarted: its seq starts at 0 again, and is not a duplicate
    assert later.number("detections", parse(Header, {"seq": 0}), 0.0) > numbers[-1]
    bare = SequenceNumbers(started=0.0)
    assert bare.number("detections", None, 5.0) < bare.number("detections", None, 5.0)  # arrivals never collide


def test_time_reads_defaults_when_fields_are_missing() -> None:
    assert Time.model_validate({}).seconds == 0.0
    assert parse(DetectionArray, {}).detections == []
