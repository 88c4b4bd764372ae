"""The finder's kept object rows and layouts: after every kind of write the answer is the one a full read gives,
and only what changed is read again."""

from __future__ import annotations

import threading
from typing import Any

import pytest

from kb import ntriples as nt
from kb.iris import MapIris
from kb.vocabulary import VM
from queries import find_object
from queries.kept_objects import ONE_BY_ONE, kept_objects
from tests.helpers import layout
from tests.queries.houses import BEHIND_A_WALL, House
from vimantic.service import Service


@pytest.fixture
def house(service: Service) -> House:
    house = House(service, "kept", BEHIND_A_WALL)
    house.place("bottle", 1.0, 1.0)
    house.place("bottle", 2.0, 4.0)
    house.place("bottle", 6.0, 2.0)
    return house


def _answer(house: House, *, audit: bool, category: str = "bottle") -> list[tuple[Any, ...]]:
    result = find_object(house.service.kb, house.service.objects, house.map_id, category, start=(0.5, 0.5), limit=1000, audit=audit)
    return [
        (c.object.id, c.object.box, c.object.score, c.object.detections, c.object.room, c.object.shown, c.path_length)
        for c in result.candidates
    ]


def _same_as_a_full_read(house: House) -> list[tuple[Any, ...]]:
    kept = _answer(house, audit=False)
    assert kept == _answer(house, audit=True)
    return kept


def _reads(house: House) -> int:
    return kept_objects(house.service.kb).reads


def test_a_second_question_reads_no_object_and_a_merge_reads_only_the_merged_one(house: House) -> None:
    first = _same_as_a_full_read(house)
    assert len(first) == 3
    before = _reads(house)
    assert _answer(house, audit=False) == first and _reads(house) == before  # nothing changed: nothing read
    house.place("bottle", 1.0, 1.0, n=1, score=0.85)  # merges into the bottle at (1, 1)
    merged = _same_as_a_full_read(house)
    assert _reads(house) == before + 1
    assert [c[3] for c in merged if c[1].x == pytest.approx(1.0)] == [3]


def test_a_new_object_and_a_removed_one_show_at_once(house: House) -> None:
    _same_as_a_full_read(house)
    house.place("bottle", 7.0, 5.0)
    assert len(_same_as_a_full_read(house)) == 4
    doomed = _answer(house, audit=False)[0][0]
    house.service.ingestion.delete_object(house.map_id, doomed).result()
    answer = _same_as_a_full_read(house)
    assert doomed not in [c[0] for c in answer] and len(answer) == 3


def test_a_changed_layout_changes_rooms_and_paths(house: House) -> None:
    before = _same_as_a_full_read(house)
    assert {c[4] for c in before} == {"west", "east"}
    # The same two rooms under new ids, and the door moved to the bottom of the wall.
    plan = {
        "rooms": [dict(BEHIND_A_WALL["rooms"][0], id="galley"), dict(BEHIND_A_WALL["rooms"][1], id="lounge")],
        "doors": [{"rooms": ["galley", "lounge"], "at": [4, 0.5]}],
    }
    house.service.ingestion.put_map(house.map_id, layout(dict(plan, settings={"mode": "paper"}))).result()
    after = _same_as_a_full_read(house)
    assert {c[4] for c in after} == {"galley", "lounge"}
    east = [c for c in after if c[1].x == pytest.approx(6.0)]
    assert east and east[0][6] < [c for c in before if c[1].x == pytest.approx(6.0)][0][6]  # the door is nearer now


def test_a_raw_sparql_update_is_seen(house: House) -> None:
    _same_as_a_full_read(house)
    iris = MapIris.of(house.map_id)
    number = _answer(house, audit=False)[0][0]
    subject = nt.iri(iris.object(number))
    house.service.kb.writer.run(lambda c: c.update(
        f"DELETE {{ GRAPH <{iris.graph}> {{ {subject} <{VM}score> ?s }} }} "
        f"INSERT {{ GRAPH <{iris.graph}> {{ {subject} <{VM}score> 0.99 }} }} "
        f"WHERE {{ GRAPH <{iris.graph}> {{ {subject} <{VM}score> ?s }} }}"
    ))
    answer = _same_as_a_full_read(house)
    assert [c[2] for c in answer if c[0] == number] == [pytest.approx(0.99)]


def test_a_map_deleted_and_made_again_has_none_of_the_old_objects(house: House) -> None:
    _same_as_a_full_read(house)
    house.service.ingestion.delete_map(house.map_id).result()
    again = House(house.service, house.map_id, BEHIND_A_WALL)
    assert _same_as_a_full_read(again) == []
    again.place("bottle", 3.0, 3.0)
    assert len(_same_as_a_full_read(again)) == 1


def test_many_stale_objects_are_read_with_one_query_over_the_class(house: House) -> None:
    for i in range(ONE_BY_ONE + 2):
        house.place("cup", 0.5 + 0.4 * i, 5.0)
    result = find_object(house.service.kb, house.service.objects, house.map_id, "cup", start=(0.5, 0.5))
    names = [e.name for e in result.trace.entries]
    assert "queries/objects" in names and "queries/object_properties" not in names
    house.place("cup", 0.5, 5.0, n=1)
    result = find_object(house.service.kb, house.service.objects, house.map_id, "cup", start=(0.5, 0.5))
    assert [e.name for e in result.trace.entries].count("queries/object_properties") == 1
    assert _answer(house, audit=False, category="cup") == _answer(house, audit=True, category="cup")


def test_answers_read_during_a_stream_end_equal_to_a_full_read(house: House) -> None:
    # Questions race the commits of a stream of merges and new objects; whatever they kept must not outlive a change.
    stop = threading.Event()
    errors: list[BaseException] = []

    def ask() -> None:
        try:
            while not stop.is_set():
                _answer(house, audit=False)
        except BaseException as error:  # noqa: BLE001 - reported below
            errors.append(error)

    askers = [threading.Thread(target=ask) for _ in range(2)]
    for thread in askers:
        thread.start()
    try:
        for i in range(40):
            house.place("bottle", 1.0 + (i % 4) * 1.5, 1.0 + (i % 3) * 1.5, n=1, score=0.8 + (i % 5) * 0.04)
    finally:
        stop.set()
        for thread in askers:
            thread.join()
    assert not errors
    assert len(_same_as_a_full_read(house)) > 3


def test_a_store_without_revisions_is_read_in_full(house: House, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(house.service.kb, "revisions", None)  # as a remote store, which others may write
    before = _reads(house)
    result = find_object(house.service.kb, house.service.objects, house.map_id, "bottle", start=(0.5, 0.5))
    assert len(result.candidates) == 3 and _reads(house) == before
    assert "queries/objects" in [e.name for e in result.trace.entries]
