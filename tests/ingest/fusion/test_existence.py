"""Existence from evidence: repeated detections across time and robots raise it, looks that miss an object lower it."""

from __future__ import annotations

import pytest

from ingest import Ingestion
from kb import KnowledgeBase
from tests.ingest.fusion.builders import WALLED, Robots, distance, objects, shown, thing


def test_a_hallucination_seen_once_never_shows(kb: KnowledgeBase) -> None:
    robots = Robots(Ingestion(kb))
    robots.send(robots.look(thing("chair", 2.0, score=0.99)))
    robots.send(*(robots.look(pose=(0.0, 0.0, 3.1)) for _ in range(5)))  # the robot looks elsewhere from then on
    (obj,) = objects(kb)
    assert obj.detections == 1 and not obj.shown
    assert obj.existence is not None and obj.existence < 0.8


def test_a_real_object_seen_a_few_times_shows(kb: KnowledgeBase) -> None:
    robots = Robots(Ingestion(kb))
    robots.send(*(robots.look(thing("chair", 2.0, score=0.9)) for _ in range(2)))
    (obj,) = shown(kb)
    assert obj.existence == pytest.approx(1 / (1 + 4 * 2.718281828459045 ** -4.4), rel=1e-3)  # prior 0.2, two hits of 2.2


def test_an_object_seen_by_two_robots_shows_sooner_than_seen_twice_by_one(kb: KnowledgeBase) -> None:
    robots = Robots(Ingestion(kb))
    robots.send(robots.look(thing("chair", 2.0, score=0.78)), robots.look(thing("chair", 2.0, score=0.78)))
    assert shown(kb) == []  # one robot, twice: not yet
    other = Robots(Ingestion(kb), map_id="other")
    other.send(other.look(thing("chair", 2.0, score=0.78)), other.look(thing("chair", 2.0, score=0.78), robot="r2"))
    assert len(other.shown()) == 1


def test_negative_evidence_removes_an_object_where_the_robot_looked_and_saw_nothing(kb: KnowledgeBase) -> None:
    robots = Robots(Ingestion(kb))
    robots.send(*(robots.look(thing("chair", 2.0)) for _ in range(3)))
    assert len(shown(kb)) == 1
    robots.send(*(robots.look() for _ in range(4)))  # the same camera, the same place, nothing there
    (obj,) = objects(kb)
    assert not obj.shown and obj.existence < 0.2
    assert obj.detections == 3  # its detections stay recorded with it


def test_a_wall_between_the_camera_and_the_object_is_no_negative_evidence(kb: KnowledgeBase) -> None:
    robots = Robots(Ingestion(kb), WALLED)
    robots.send(*(robots.look(thing("chair", 1.0), robot="r2", pose=(2.5, 0.0, 0.0)) for _ in range(3)))  # the chair at (3.5, 0)
    before = objects(kb)[0].existence
    robots.send(*(robots.look(pose=(0.0, 0.0, 0.0)) for _ in range(6)))  # r1, west of the wall, looks east
    (obj,) = shown(kb)
    assert obj.existence == before


def test_an_object_outside_the_field_of_view_or_range_keeps_its_existence(kb: KnowledgeBase) -> None:
    robots = Robots(Ingestion(kb))
    robots.send(*(robots.look(thing("chair", 2.0)) for _ in range(3)))
    before = objects(kb)[0].existence
    robots.send(*(robots.look(pose=(0.0, 0.0, 1.6)) for _ in range(4)))  # turned away
    robots.send(*(robots.look(pose=(-4.0, 0.0, 0.0)) for _ in range(4)))  # 6 m away: beyond the camera's range
    robots.send(*(robots.look(pose=(0.0, 0.0, 0.0), camera=None, frame="map") for _ in range(4)))  # no camera known...
    assert objects(kb)[0].existence < before  # ... but the robot's camera is remembered from its earlier messages


def test_without_a_camera_there_is_no_negative_evidence(kb: KnowledgeBase) -> None:
    robots = Robots(Ingestion(kb))
    robots.send(*(robots.look(thing("chair", 2.0), camera=None) for _ in range(3)))
    before = objects(kb)[0].existence
    robots.send(*(robots.look(camera=None) for _ in range(4)))
    assert objects(kb)[0].existence == before


def test_a_default_camera_in_the_settings_gives_negative_evidence_for_robots_that_send_none(kb: KnowledgeBase) -> None:
    robots = Robots(Ingestion(kb), camera={"hfov": 1.0, "max_range": 4.0})
    robots.send(*(robots.look(thing("chair", 2.0), camera=None) for _ in range(3)))
    robots.send(*(robots.look(camera=None) for _ in range(4)))
    assert shown(kb) == []


def test_negative_evidence_can_be_turned_off(kb: KnowledgeBase) -> None:
    robots = Robots(Ingestion(kb), negative_evidence=False)
    robots.send(*(robots.look(thing("chair", 2.0)) for _ in range(3)))
    robots.send(*(robots.look() for _ in range(6)))
    assert len(shown(kb)) == 1


def test_a_moved_object_fades_where_it_was_and_shows_where_it_is(kb: KnowledgeBase) -> None:
    robots = Robots(Ingestion(kb))
    robots.send(*(robots.look(thing("chair", 2.0, 0.0)) for _ in range(3)))
    robots.send(*(robots.look(thing("chair", 2.0, 1.2)) for _ in range(4)))  # moved 1.2 m to the left, still in view
    (now,) = shown(kb)
    assert distance(now, 2.0, 1.2) < 0.05
    (old,) = [o for o in objects(kb) if o is not now and distance(o, 2.0, 0.0) < 0.05]
    assert not old.shown and old.last_seen < now.last_seen
