"""Object writes coalesced under load (`ingest.object_writes`, `ingest.write_back`): counts always equal to the
links, the same map once the map is quiet, and a map stored while objects lagged rebuilt when it is next loaded.

Load is made the way the service sees it: many single-message batches of several robots queued at once behind a
job that holds the writer. The reference is the same messages ingested one at a time (never coalesced).
"""

from __future__ import annotations

import logging
import random
import threading
from concurrent.futures import Future
from pathlib import Path

import pytest
from pyoxigraph import NamedNode

from ingest import LayoutIn
from ingest.events import ChangeEvent
from ingest.messages import MESSAGE_ADAPTER
from ingest.pipeline import BatchReport
from kb import KnowledgeBase
from kb import vocabulary as v
from kb.iris import MapIris
from tests.durability.store_checks import link_count_problems, read_map
from tests.helpers import map_statements
from vimantic.service import Service

MAP = "load"
IRIS = MapIris.of(MAP)
LAYOUT = {"rooms": [{"id": "living", "polygon": [[0, 0], [8, 0], [8, 6], [0, 6]]}, {"id": "hall", "polygon": [[8, 0], [12, 0], [12, 6], [8, 6]]}]}
SCENE = [("chair", 1.2, 0.3, 0.45, 0.5), ("bottle", 1.0, -0.6, 0.8, 0.08), ("cup", 1.5, 0.9, 0.8, 0.09), ("tv", 1.8, -0.2, 1.0, 0.6)]
WAIT = 60.0


def _messages(frames: int, robots: int = 3, seed: int = 5) -> list[str]:
    """Robots side by side looking at the same things, so that every object is touched by every frame."""
    rng = random.Random(seed)
    texts = []
    for k in range(frames):
        for r in range(robots):
            x, y = 2.0 + 0.05 * r, 2.0
            detections = [
                {"category": c, "score": 0.9, "position": {"x": dx - 0.05 * r + rng.gauss(0, 0.01), "y": dy + rng.gauss(0, 0.01), "z": z},
                 "yaw": 0.0, "size": {"x": s, "y": s, "z": s}}
                for c, dx, dy, z, s in SCENE
            ]
            message = {"type": "detections", "robot": f"r{r}", "seq": k + 1, "stamp": 1_700_000_000.0 + k / 10,
                       "robot_pose": {"x": x, "y": y, "z": 0.0, "yaw": 0.0}, "detections": detections}
            texts.append(MESSAGE_ADAPTER.dump_json(MESSAGE_ADAPTER.validate_python(message)).decode())
    return texts


def _sequential(path: Path, texts: list[str]) -> set[str]:
    with Service.open(path) as service:
        service.ingestion.put_map(MAP, LayoutIn(**LAYOUT)).result(WAIT)
        for text in texts:
            service.ingestion.ingest(MAP, [(0, MESSAGE_ADAPTER.validate_json(text))]).result(WAIT)
        return map_statements(service.kb, MAP)


def _at_once(service: Service, texts: list[str]) -> list[Future[BatchReport]]:
    """Queue every message as its own batch behind a job that holds the writer, then let the writer go."""
    gate: Future[None] = Future()
    service.kb.writer.submit(lambda changes: gate.result(WAIT))
    futures = [service.ingestion.ingest(MAP, [(0, MESSAGE_ADAPTER.validate_json(text))]) for text in texts]
    gate.set_result(None)
    return futures


class Coalesced:
    """Listens to the change feed for object writes that changed the count and kept the rest (a coalesced write)."""

    def __init__(self) -> None:
        self.last: dict[str, tuple[str, str]] = {}
        self.seen = 0

    def __call__(self, event: ChangeEvent) -> None:
        if event.changes is None:
            return
        for subject, lines in event.changes.replacements.get(IRIS.graph, {}).items():
            if "/object/" not in subject or not lines:
                continue
            count = next(line for line in lines if v.N_DETECTIONS in line)
            rest = "\n".join(sorted(line for line in lines if v.N_DETECTIONS not in line))
            before = self.last.get(subject)
            if before is not None and before[0] != count and before[1] == rest:
                self.seen += 1
            self.last[subject] = (count, rest)


def _behind(kb: KnowledgeBase) -> bool:
    return kb.ask(
        "ASK { GRAPH ?g { ?c <https://w3id.org/vimantic/ontology#objectsBehind> true } }", {"g": NamedNode(IRIS.graph)}
    )


class CaughtUp:
    """Listens for the commit that writes the lagging objects whole: the counters lose `vm:objectsBehind`."""

    def __init__(self) -> None:
        self.behind = False
        self.event = threading.Event()

    def __call__(self, event: ChangeEvent) -> None:
        counters = None if event.changes is None else event.changes.replacements.get(IRIS.graph, {}).get(IRIS.counters)
        if counters is None:
            return
        if any(v.OBJECTS_BEHIND in line for line in counters):
            self.behind = True
        elif self.behind:
            self.event.set()


def test_under_load_objects_are_coalesced_then_written_whole_once_the_map_is_quiet(tmp_path: Path) -> None:
    texts = _messages(40)
    expected = _sequential(tmp_path / "reference", texts)
    with Service.open(tmp_path / "store") as service:
        service.ingestion.put_map(MAP, LayoutIn(**LAYOUT)).result(WAIT)
        coalesced, caught_up = Coalesced(), CaughtUp()
        service.ingestion.changes.subscribe(coalesced)
        service.ingestion.changes.subscribe(caught_up)
        reports = [f.result(WAIT) for f in _at_once(service, texts)]
        assert all(r.accepted == 1 for r in reports)
        assert coalesced.seen > 0, "no object write was coalesced"
        assert service.ingestion.write_back.pending, "objects lag, and no flush is due"
        assert not link_count_problems(read_map(service.kb.store, MAP))  # counts are current at every commit
        assert caught_up.event.wait(WAIT), "the objects that lagged were never written whole"
        assert not service.ingestion.write_back.pending
        assert not _behind(service.kb)
        assert map_statements(service.kb, MAP) == expected


def test_a_client_that_waits_for_each_answer_reads_back_current_objects_after_a_burst(tmp_path: Path) -> None:
    texts = _messages(30)
    expected = _sequential(tmp_path / "reference", texts)
    with Service.open(tmp_path / "store") as service:
        service.ingestion.put_map(MAP, LayoutIn(**LAYOUT)).result(WAIT)
        for future in _at_once(service, texts[:-1]):
            future.result(WAIT)
        # The next batch is the only one under way: it is not coalesced, and writes whole whatever lags.
        service.ingestion.ingest(MAP, [(0, MESSAGE_ADAPTER.validate_json(texts[-1]))]).result(WAIT)
        assert not _behind(service.kb)
        assert map_statements(service.kb, MAP) == expected


def test_closing_the_store_writes_whole_the_objects_that_lag(tmp_path: Path) -> None:
    texts = _messages(30)
    expected = _sequential(tmp_path / "reference", texts)
    with Service.open(tmp_path / "store") as service:
        service.ingestion.put_map(MAP, LayoutIn(**LAYOUT)).result(WAIT)
        lagged = CaughtUp()
        service.ingestion.changes.subscribe(lagged)
        for future in _at_once(service, texts):
            future.result(WAIT)
        assert lagged.behind
    kb = KnowledgeBase.open(tmp_path / "store")
    try:
        assert not _behind(kb)
        assert map_statements(kb, MAP) == expected
    finally:
        kb.close()


def test_a_store_saved_while_objects_lagged_keeps_counts_equal_to_links_and_is_rebuilt_on_load(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    texts = _messages(40)
    expected = _sequential(tmp_path / "reference", texts)
    crashed = tmp_path / "crashed"
    with Service.open(tmp_path / "store") as service:
        service.ingestion.put_map(MAP, LayoutIn(**LAYOUT)).result(WAIT)

        def save_once_behind(event: ChangeEvent) -> None:
            # Called right after a commit, before the next can start: a backup is the store a crash would leave.
            counters = (event.changes.replacements.get(IRIS.graph, {}).get(IRIS.counters) if event.changes else None) or []
            if not crashed.exists() and any(v.OBJECTS_BEHIND in line for line in counters):
                service.kb.store.backup(str(crashed))

        service.ingestion.changes.subscribe(save_once_behind)
        for future in _at_once(service, texts):
            future.result(WAIT)
    assert crashed.exists(), "no commit left objects behind"

    kb = KnowledgeBase.open(crashed)
    try:
        assert _behind(kb)
        contents = read_map(kb.store, MAP)
        assert contents.frames and len(contents.frames) < len(texts)
        assert not link_count_problems(contents)  # every count equals its links, although values lag
    finally:
        kb.close()

    with caplog.at_level(logging.WARNING, logger="ingest.map_state"), Service.open(crashed) as service:
        reports = [service.ingestion.ingest(MAP, [(0, MESSAGE_ADAPTER.validate_json(text))]).result(WAIT) for text in texts]
        assert sum(r.duplicates for r in reports) == len(contents.frames)  # the robots' resends
        assert not _behind(service.kb)
        assert map_statements(service.kb, MAP) == expected
    assert "rebuilt" in caplog.text
