"""Association under position noise that grows with range, and robust extents for partial and bled boxes."""

from __future__ import annotations

import pytest

from ingest import Ingestion
from ingest.fusion import DEFAULT_PARAMETERS
from ingest.fusion.association import excess
from ingest.fusion.extent import Extent
from kb import KnowledgeBase
from kb.records import Box
from tests.ingest.fusion.builders import Robots, objects, thing

BOTTLE = (0.08, 0.08, 0.25)


def bottle(x: float, y: float = 0.0) -> dict:  # type: ignore[type-arg]
    return thing("bottle", x, y, z=0.75, size=BOTTLE)


def test_position_noise_grows_with_range() -> None:
    sigma = DEFAULT_PARAMETERS.position_sigma
    assert sigma(0.5) < sigma(2.0) < sigma(4.0)
    assert sigma(0.5) == pytest.approx(0.08, abs=0.01) and sigma(4.0) == pytest.approx(0.2, abs=0.01)


def test_two_detections_0_4_m_apart_are_two_objects_up_close_and_one_far_away(kb: KnowledgeBase) -> None:
    robots = Robots(Ingestion(kb), negative_evidence=False)
    # Up close (0.6 m) the noise is ~8 cm: 0.4 m apart are two bottles.
    robots.send(robots.look(bottle(0.6, 0.2)), robots.look(bottle(0.6, -0.2)))
    assert len(objects(kb)) == 2
    # From 3.6 m the noise is ~18 cm: 0.4 m apart is within it (the paper's fixed 0.1 m would make two).
    far = Robots(Ingestion(kb), map_id="far", negative_evidence=False)
    far.send(far.look(bottle(3.6, 0.2)), far.look(bottle(3.6, -0.2)))
    assert len(far.objects()) == 1


def test_two_objects_seen_in_one_frame_stay_two_even_when_close(kb: KnowledgeBase) -> None:
    robots = Robots(Ingestion(kb), negative_evidence=False)
    robots.send(*(robots.look(bottle(3.6, 0.15), bottle(3.6, -0.15)) for _ in range(3)))
    assert len(objects(kb)) == 2 and all(o.detections == 3 for o in objects(kb))


def test_a_box_seen_in_part_grows_as_more_of_it_is_seen(kb: KnowledgeBase) -> None:
    robots = Robots(Ingestion(kb), negative_evidence=False)
    # A 2 m couch at (1.5, 0) seen from 1.5 m does not fit in the image: turned left, the robot sees its left part,
    # cut by the image border; from 3 m away, all of it. (Boxes in the map frame.)
    left = thing("couch", 1.5, 0.35, z=0.4, size=(0.9, 1.3, 0.8))
    whole = thing("couch", 1.5, 0.0, z=0.4, size=(0.9, 2.0, 0.8))
    robots.send(*(robots.look(left, frame="map", pose=(0.0, 0.0, 0.3)) for _ in range(3)))
    (obj,) = robots.objects()
    assert obj.box.sy == pytest.approx(1.3)
    robots.send(robots.look(whole, frame="map", pose=(-1.5, 0.0, 0.0)))
    (obj,) = robots.objects()
    assert obj.box.sy == pytest.approx(2.0) and obj.box.y == pytest.approx(0.0, abs=1e-9)  # the bound gave way
    robots.send(*(robots.look(left, frame="map", pose=(0.0, 0.0, 0.3)) for _ in range(5)))
    (obj,) = robots.objects()
    assert obj.detections == 9 and obj.box.sy == pytest.approx(2.0)  # more views of a part never shrink it


def test_a_box_that_bled_into_the_background_is_averaged_away_not_kept_as_the_union_keeps_it(kb: KnowledgeBase) -> None:
    robots = Robots(Ingestion(kb), negative_evidence=False)
    chair = [thing("chair", 2.0) for _ in range(9)]
    bled = thing("chair", 2.15, size=(0.75, 0.7, 1.1))  # 1.5 × too big and pushed back
    robots.send(*(robots.look(d) for d in [*chair[:4], bled, *chair[4:]]))
    (obj,) = objects(kb)
    assert obj.box.sx < 0.6 and obj.box.sy < 0.6
    paper = Robots(Ingestion(kb), map_id="paper", mode="paper")
    paper.send(*(paper.look(thing("chair", 1.5)) for _ in range(4)), paper.look(thing("chair", 1.65, size=(0.75, 0.7, 1.1))))
    (union,) = paper.objects()
    assert union.box.sx == pytest.approx(0.775)  # (1.65 + 0.375) - (1.5 - 0.25): the bled box stays in it


def test_the_excess_offset_is_zero_for_a_part_inside_and_counts_beyond_it() -> None:
    extent = Extent.of(Box(0.0, 0.0, 0.5, 0.0, 2.0, 1.0, 1.0))
    inside = extent.project(Box(0.5, 0.0, 0.5, 0.0, 1.0, 1.0, 1.0))
    assert excess(extent.edges, inside) == (0.0, 0.0, 0.0)
    beside = extent.project(Box(2.0, 0.0, 0.5, 0.0, 1.0, 1.0, 1.0))
    assert excess(extent.edges, beside)[0] == pytest.approx(1.5)  # centres 2.0 apart, half-lengths differ by 0.5
