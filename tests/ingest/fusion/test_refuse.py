"""Re-fusion from the stored detections and frames gives what live ingestion gave; "as of" answers from the same."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ingest import Ingestion, parse_body
from ingest.refuse import objects_as_of
from kb import KnowledgeBase
from kb.errors import InvalidInput, NotFound
from tests.helpers import layout, map_statements
from tests.ingest.fusion.builders import Robots, thing
from vimantic.simulator import generate


@pytest.fixture(scope="module")
def simulation():  # type: ignore[no-untyped-def]
    return generate(3, robots=2, duration=40.0)


def ingest_stream(ingestion: Ingestion, map_id: str, messages: list[dict], mode: str, batch: int = 37) -> None:  # type: ignore[type-arg]
    for start in range(0, len(messages), batch):
        parsed, rejected = parse_body("\n".join(json.dumps(m) for m in messages[start : start + batch]).encode())
        ingestion.ingest(map_id, parsed, rejected=rejected, partial=True).result(60)


def new_map(ingestion: Ingestion, map_id: str, simulation, mode: str) -> None:  # type: ignore[no-untyped-def]
    ingestion.put_map(map_id, layout({**simulation.layout, "settings": {"mode": mode}})).result()


@pytest.mark.parametrize("mode", ["default", "paper"])
def test_refusing_a_map_reproduces_what_live_ingestion_made(kb: KnowledgeBase, simulation, mode: str) -> None:  # type: ignore[no-untyped-def]
    ingestion = Ingestion(kb)
    new_map(ingestion, "live", simulation, mode)
    ingest_stream(ingestion, "live", simulation.messages, mode)
    live = map_statements(kb, "live")
    report = ingestion.refuse("live").result(120)
    assert report.relinked == 0 and report.objects > 10 and report.detections == sum(len(m.get("detections", [])) for m in simulation.messages)
    assert map_statements(kb, "live") == live  # every object, every link, every counter exactly as it was


def test_a_restart_in_the_middle_of_a_stream_changes_nothing(tmp_path: Path, simulation) -> None:  # type: ignore[no-untyped-def]
    half = len(simulation.messages) // 2
    whole_kb = KnowledgeBase.open(tmp_path / "a")
    try:
        ingestion = Ingestion(whole_kb)
        new_map(ingestion, "m", simulation, "default")
        ingest_stream(ingestion, "m", simulation.messages, "default", batch=50)
        whole = map_statements(whole_kb, "m")
    finally:
        whole_kb.close()
    first = KnowledgeBase.open(tmp_path / "b")
    try:
        ingestion = Ingestion(first)
        new_map(ingestion, "m", simulation, "default")
        ingest_stream(ingestion, "m", simulation.messages[:half], "default", batch=50)
    finally:
        first.close()
    second = KnowledgeBase.open(tmp_path / "b")  # fusion resumes from the objects' stored state
    try:
        ingest_stream(Ingestion(second), "m", simulation.messages[half:], "default", batch=50)
        assert map_statements(second, "m") == whole
    finally:
        second.close()


def test_refusing_in_the_paper_mode_gives_the_map_the_paper_mode_makes_live(kb: KnowledgeBase, simulation) -> None:  # type: ignore[no-untyped-def]
    ingestion = Ingestion(kb)
    new_map(ingestion, "paper", simulation, "paper")
    ingest_stream(ingestion, "paper", simulation.messages, "paper")
    new_map(ingestion, "switched", simulation, "default")
    ingest_stream(ingestion, "switched", simulation.messages, "default")
    report = ingestion.refuse("switched", "paper").result(120)
    assert report.mode == "paper" and report.relinked > 0
    label = '<http://www.w3.org/2000/01/rdf-schema#label> "paper"'
    rename = lambda lines: {line.replace("/map/paper", "/map/switched").replace(label, label.replace("paper", "switched")) for line in lines}  # noqa: E731
    assert map_statements(kb, "switched") == rename(map_statements(kb, "paper"))
    back = ingestion.refuse("switched", "default").result(120)
    assert back.mode == "default" and back.relinked == report.relinked


def test_detections_a_person_removed_stay_removed_when_the_map_is_refused(kb: KnowledgeBase) -> None:
    robots = Robots(Ingestion(kb))
    robots.send(*(robots.look(thing("chair", 2.0), thing("bottle", 2.0, 1.0, z=0.8, size=(0.08, 0.08, 0.25))) for _ in range(3)))
    chair = next(o for o in robots.objects() if o.class_iri.endswith("Chair"))
    robots.ingestion.delete_object(robots.map_id, chair.number).result()
    report = robots.ingestion.refuse(robots.map_id).result()
    assert report.filtered == {"removed": 3} and [o.class_iri.rsplit("#")[-1] for o in robots.objects()] == ["Bottle"]


def test_the_map_as_of_a_time_is_fused_from_the_frames_up_to_then(kb: KnowledgeBase) -> None:
    robots = Robots(Ingestion(kb))
    robots.send(*(robots.look(thing("chair", 2.0)) for _ in range(3)))
    seen = robots.stamp
    robots.send(*(robots.look() for _ in range(4)))  # then it is gone
    robots.send(*(robots.look(thing("bottle", 2.0, 1.0, z=0.8, size=(0.08, 0.08, 0.25))) for _ in range(3)))
    context = robots.ingestion.fusion
    then = objects_as_of(kb, context, robots.map_id, seen)
    assert [(o.class_iri.rsplit("#")[-1], o.shown) for o in then] == [("Chair", True)]
    now = objects_as_of(kb, context, robots.map_id, robots.stamp)
    assert [(o.class_iri.rsplit("#")[-1], o.shown) for o in now] == [("Chair", False), ("Bottle", True)]
    assert [(o.number, o.shown, o.existence) for o in now] == [(o.number, o.shown, o.existence) for o in robots.objects()]
    assert objects_as_of(kb, context, robots.map_id, 0.0) == []


def test_refusing_needs_a_known_map_and_mode(kb: KnowledgeBase) -> None:
    ingestion = Ingestion(kb)
    with pytest.raises(NotFound):
        ingestion.refuse("nowhere").result()
    Robots(ingestion)
    with pytest.raises(InvalidInput):
        ingestion.refuse("fusion", "magic").result()
