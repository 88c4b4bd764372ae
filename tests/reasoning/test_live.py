"""Freshness and retraction: after every committed change the inferred graph says what the map now entails."""

from __future__ import annotations

import threading
from collections.abc import Iterator

import pytest
from pyoxigraph import NamedNode

from ingest.layout import SettingsIn
from kb import ntriples as nt
from kb.changes import ChangeSet
from kb.iris import MapIris
from ingest.parse import parse_body
from reasoning import LiveReasoning, reason_map
from reasoning import live as live_module
from tests.helpers import detection, detections_message, eventually, ndjson
from tests.reasoning.builders import PLACES, new_map, see
from vimantic.service import Service

VM = "https://w3id.org/vimantic/ontology#"
TYPE = "<http://www.w3.org/1999/02/22-rdf-syntax-ns#type>"


@pytest.fixture(params=["thread", "process"])
def live(service: Service, request: pytest.FixtureRequest) -> Iterator[LiveReasoning]:
    """Each test twice: the mirrors in the reasoner's thread, and in a child process (as `vimantic serve` runs)."""
    reasoner = LiveReasoning(service.kb, service.ingestion, process=request.param == "process")
    yield reasoner
    reasoner.close()


def inferred(service: Service, iris: MapIris) -> set[tuple[str, str, str]]:
    graph = NamedNode(iris.inferred)
    return {(str(q.subject), str(q.predicate), str(q.object)) for q in service.kb.store.quads_for_pattern(None, None, None, graph)}


def has_type(service: Service, iris: MapIris, room: str, cls: str) -> bool:
    return (f"<{iris.room(room)}>", TYPE, f"<{VM}{cls}>") in inferred(service, iris)


def test_a_confirmed_toilet_makes_its_room_a_bathroom_in_the_inferred_graph(service: Service, live: LiveReasoning) -> None:
    iris = new_map(service)
    see(service, "home", "toilet", 3, start_seq=1)
    live.settled().result()
    assert has_type(service, iris, "bath", "Bathroom")
    assert has_type(service, iris, "bath", "ContainsConfirmedToilet")
    assert not has_type(service, iris, "bed", "Bathroom")
    statements = inferred(service, iris)
    score = f"<{iris.room('bath')}/score/Bathroom>"
    assert (score, TYPE, f"<{VM}CategoryScore>") in statements
    assert (score, f"<{VM}room>", f"<{iris.room('bath')}>") in statements
    assert (f"<{iris.room('bath')}>", f"<{VM}inferredCategory>", f"<{VM}Bathroom>") in statements
    assert (f"<{iris.object(1)}>", TYPE, f"<{VM}ConfirmedObject>") in statements
    # The contract: no `x owl:sameAs x`, no literal subjects, no blank nodes.
    assert all(s.startswith("<") and not o.startswith("_:") for s, _, o in statements)
    assert not any(p.endswith("#sameAs>") for _, p, _ in statements)


def test_one_detection_does_not_confirm_a_toilet(service: Service, live: LiveReasoning) -> None:
    iris = new_map(service)
    see(service, "home", "toilet", 1, start_seq=1)
    live.settled().result()
    assert not has_type(service, iris, "bath", "ContainsConfirmedToilet")
    assert not has_type(service, iris, "bath", "Bathroom")


def test_removing_the_only_toilet_of_a_bathroom_withdraws_bathroom(service: Service, live: LiveReasoning) -> None:
    iris = new_map(service)
    see(service, "home", "toilet", 4, start_seq=1)
    live.settled().result()
    assert has_type(service, iris, "bath", "Bathroom")
    service.ingestion.delete_object("home", 1).result()
    live.settled().result()
    statements = inferred(service, iris)
    assert not has_type(service, iris, "bath", "Bathroom")
    assert not has_type(service, iris, "bath", "ContainsConfirmedToilet")
    assert not any(iris.object(1) in s for s, _, _ in statements)
    assert (f"<{iris.room('bath')}>", f"<{VM}inferredCategory>", f"<{VM}Bathroom>") not in statements


def test_the_incrementally_kept_graph_equals_a_full_rebuild(service: Service, live: LiveReasoning) -> None:
    iris = new_map(service)
    seq = see(service, "home", "toilet", 3, start_seq=1)
    seq = see(service, "home", "bed", 3, start_seq=seq)
    seq = see(service, "home", "book", 2, start_seq=seq)
    service.ingestion.delete_object("home", 3).result()
    see(service, "home", "sink", 2, start_seq=seq)
    live.settled().result()
    assert inferred(service, iris) == reason_map(service.kb, "home").output()


class CountingStore:
    """The writer's store, noting each bulk load (with its thread) and each update that writes an inferred graph."""

    def __init__(self, store: object) -> None:
        self.store = store
        self.loads: list[tuple[str, str]] = []
        self.updates: list[str] = []

    def __getattr__(self, name: str) -> object:
        return getattr(self.store, name)

    def bulk_load(self, data: str, **kwargs: object) -> None:
        self.loads.append((data, threading.current_thread().name))
        self.store.bulk_load(data, **kwargs)  # type: ignore[attr-defined]

    def update(self, sparql: str, **kwargs: object) -> None:
        self.updates.append(sparql)
        self.store.update(sparql, **kwargs)  # type: ignore[attr-defined]


def six_hundred_detections(service: Service) -> None:
    messages = [
        detections_message(seq, *(detection(label, x, y, size[2] / 2, size=size) for label, (x, y, size) in
                                  (("toilet", PLACES["toilet"]), ("sink", PLACES["sink"]), ("bed", PLACES["bed"]))),
                           frame="map", pose=(3.0, 1.5, 0.0))
        for seq in range(1, 201)
    ]
    parsed, rejected = parse_body(ndjson(*messages))
    service.ingestion.ingest("home", parsed, rejected=rejected).result()


def inferred_lines_of(update: str, iris: MapIris) -> int:
    """How many statements of the inferred graph's block an update inserts."""
    marker = f"GRAPH <{iris.inferred}> {{\n"
    if marker not in update:
        return 0
    block = update.split(marker, 1)[1].split("\n}", 1)[0]
    return len(block.splitlines())


def ingest_six_hundred(service: Service, live: LiveReasoning, monkeypatch: pytest.MonkeyPatch, pace_seconds: float) -> tuple[MapIris, CountingStore]:
    """A new map, its store counted, and 600 detections ingested and reasoned over with that pacing limit."""
    monkeypatch.setattr(live_module, "PACE_SECONDS", pace_seconds)
    iris = new_map(service)
    counting = service.kb.writer._transactions.store = CountingStore(service.kb.store)  # type: ignore[assignment]
    six_hundred_detections(service)
    live.settled().result()
    return iris, counting


def assert_a_full_rebuild_before_and_after_a_removal(service: Service, live: LiveReasoning, iris: MapIris) -> None:
    assert inferred(service, iris) == reason_map(service.kb, "home").output()
    service.ingestion.delete_object("home", 1).result()
    live.settled().result()
    assert inferred(service, iris) == reason_map(service.kb, "home").output()


def test_a_large_batch_whose_entailments_are_bulk_loaded_equals_a_full_rebuild(
    service: Service, live: LiveReasoning, monkeypatch: pytest.MonkeyPatch
) -> None:
    # 600 detections entail thousands of statements about the new detections. With no time to pace them in small
    # transactions, the reasoner bulk-loads them itself, beside the writer's queue, before the transaction that moves
    # the rooms' categories; then an object removal retracts some of them.
    iris, counting = ingest_six_hundred(service, live, monkeypatch, 0.0)
    inferred_loads = [name for data, name in counting.loads if f"<{iris.inferred}>" in data]
    assert inferred_loads, "the entailments of 600 detections are bulk-loaded"
    assert all(name.startswith("vimantic-reasoning") for name in inferred_loads), inferred_loads
    assert has_type(service, iris, "bath", "ContainsConfirmedToilet")
    assert_a_full_rebuild_before_and_after_a_removal(service, live, iris)


def test_a_large_batchs_entailments_are_committed_a_few_hundred_per_transaction(
    service: Service, live: LiveReasoning, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The same batch with time to pace them: no bulk load (it would stall every commit beside it), and no
    # transaction carries more than PACE_STATEMENTS of the job's new entailments (the last one adds the rest of the
    # job's changes, fewer than that many new ones).
    iris, counting = ingest_six_hundred(service, live, monkeypatch, 60.0)
    assert not [data for data, _ in counting.loads if f"<{iris.inferred}>" in data]
    sizes = [n for n in (inferred_lines_of(u, iris) for u in counting.updates) if n]
    assert sum(sizes) > 4 * live_module.PACE_STATEMENTS and len(sizes) >= 5, sizes
    assert max(sizes) <= 2 * live_module.PACE_STATEMENTS, sizes
    assert sizes.count(live_module.PACE_STATEMENTS) >= len(sizes) - 2, sizes
    assert_a_full_rebuild_before_and_after_a_removal(service, live, iris)


def test_raising_gamma_unconfirms_the_toilet(service: Service, live: LiveReasoning) -> None:
    iris = new_map(service)
    see(service, "home", "toilet", 3, start_seq=1)
    live.settled().result()
    assert has_type(service, iris, "bath", "ContainsConfirmedToilet")
    service.ingestion.put_settings("home", SettingsIn(gamma=5)).result()
    live.settled().result()
    assert not has_type(service, iris, "bath", "ContainsConfirmedToilet")
    assert inferred(service, iris) == reason_map(service.kb, "home").output()


def test_a_burst_of_batches_is_reasoned_in_fewer_jobs(service: Service, live: LiveReasoning) -> None:
    iris = new_map(service)
    live.settled().result()
    before = len(live.job_seconds)
    # Submit without waiting, so that batches queue up behind each other in the writer.
    futures = []
    for seq in range(1, 41):
        parsed, rejected = parse_body(ndjson(detections_message(seq, detection("book", 6.2, 0.5, 0.02, size=(0.18, 0.25, 0.03)), frame="map", pose=(5.7, 0.5, 0.0))))
        futures.append(service.ingestion.ingest("home", parsed, rejected=rejected))
    for future in futures:
        future.result()
    # Queued batches are coalesced: their objects' values follow in a flush job 0.5 s after the last answer, which
    # the rebuild below would read. Its reasoning is what `settled` must wait for.
    eventually(lambda: not service.ingestion.write_back.pending, timeout=30)
    live.settled().result()
    assert len(live.job_seconds) - before < 40
    assert inferred(service, iris) == reason_map(service.kb, "home").output()


def test_a_raw_write_to_the_map_graph_is_followed_after_invalidation(service: Service, live: LiveReasoning) -> None:
    iris = new_map(service)
    see(service, "home", "toilet", 3, start_seq=1)
    live.settled().result()
    thing = "urn:x:thing"

    def raw(changes: ChangeSet) -> None:
        changes.insert(iris.graph, [nt.triple(nt.iri(thing), nt.iri(VM + "locatedIn"), nt.iri(iris.room("bed")))])
        service.ingestion.invalidate("home")

    service.kb.writer.submit(raw).result()
    live.settled().result()
    assert (f"<{iris.room('bed')}>", f"<{VM}contains>", f"<{thing}>") in inferred(service, iris)


def test_deleting_a_map_forgets_it_and_a_new_map_of_that_name_starts_afresh(service: Service, live: LiveReasoning) -> None:
    iris = new_map(service)
    see(service, "home", "toilet", 3, start_seq=1)
    live.settled().result()
    service.ingestion.delete_map("home").result()
    live.settled().result()
    assert inferred(service, iris) == set()
    new_map(service)
    see(service, "home", "bed", 2, start_seq=1)
    live.settled().result()
    assert has_type(service, iris, "bed", "Bedroom")
    assert not has_type(service, iris, "bath", "Bathroom")


def test_a_reload_writes_only_what_the_stored_inferred_graph_lacks_or_has_too_many(service: Service, live: LiveReasoning) -> None:
    iris = new_map(service)
    see(service, "home", "toilet", 3, start_seq=1)
    live.settled().result()
    commits = service.kb.writer.commits
    assert live.refresh("home").result()[1] == len(inferred(service, iris))
    assert service.kb.writer.commits == commits  # the stored graph was right: nothing to write
    # A stale statement, one missing, and a client's blank node (which SPARQL cannot delete by name): a reload
    # puts the graph right.
    kept = next(iter(inferred(service, iris)))

    def damage(changes: ChangeSet) -> None:
        changes.delete(iris.inferred, [f"{kept[0]} {kept[1]} {kept[2]} ."])
        changes.insert(iris.inferred, [nt.triple(nt.iri("urn:x:stale"), TYPE, nt.iri(VM + "Bathroom"))])

    service.kb.writer.submit(damage).result()
    live.refresh("home").result()
    assert inferred(service, iris) == reason_map(service.kb, "home").output()
    service.kb.store.update(f"INSERT DATA {{ GRAPH <{iris.inferred}> {{ _:b <{VM}room> <{iris.room('bath')}> }} }}")
    live.refresh("home").result()
    assert inferred(service, iris) == reason_map(service.kb, "home").output()


def test_pending_counts_the_reasoning_not_yet_committed(service: Service, live: LiveReasoning) -> None:
    new_map(service)
    live.settled().result()
    assert live.pending == 0
    gate = threading.Event()
    live._worker.submit(gate.wait)  # hold the reasoner's thread: the next change's job waits behind it
    see(service, "home", "toilet", 1, start_seq=1)
    assert live.pending >= 1
    gate.set()
    live.settled().result()
    assert live.pending == 0


def test_the_reasoners_thread_runs_below_ingestion(live: LiveReasoning) -> None:
    # Linux nice is per thread; its bulk loads' threads inherit it, so under load the robots' writes come first.
    import os

    from reasoning.mirror_process import NICENESS

    niceness = live._worker.submit(lambda: os.getpriority(os.PRIO_PROCESS, threading.get_native_id())).result()
    assert niceness == NICENESS
    assert os.getpriority(os.PRIO_PROCESS, threading.get_native_id()) < NICENESS
