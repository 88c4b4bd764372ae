"""Acknowledged writes survive SIGKILL: a real `vimantic serve` over an on-disk store, killed and restarted.

A client streams NDJSON batches over HTTP and resends, after each restart, the batch that was in flight when the
server died ((robot, seq) idempotence makes that safe). Batches alternate between small ones (one transaction in
`kb.writer`) and large ones (≥ 4,000 appended statements: bulk load first, then the transaction). After every
kill the store is opened directly and every acknowledged message must be in it; at the end the map must hold
every message exactly once and equal, statement for statement, the map of the same batches ingested without
any kill.

Sized for `make test` (a few seconds per kill); the seed fixes where the kills fall.
"""

from __future__ import annotations

import json
import random
import signal
import threading
from dataclasses import dataclass, field
from pathlib import Path

import httpx
import pytest

from bench.streams import LAYOUT, stream
from ingest import parse_body
from kb import KnowledgeBase
from kb.writer import Writer
from tests.durability.crash_after_bulk_load import ENVIRONMENT
from tests.durability.process import ServeProcess
from tests.durability.store_checks import exact_problems, exactly_once_problems, read_map
from tests.helpers import layout, map_statements
from vimantic.service import Service

pytestmark = pytest.mark.durability

MAP = "dur"
SEED = 8
KILLS = 3
FRAMES = 1_200
DETECTIONS_PER_FRAME = 5
STATEMENTS_PER_DETECTION = 6  # type, inFrame, label, score, box, isPartOf | filteredOut
SMALL = (8, 30)  # messages per small batch: a few hundred appended statements, one transaction
LARGE = (150, 220)  # ≥ 4,500 appended statements: through bulk_load, then the transaction
NDJSON = {"Content-Type": "application/x-ndjson"}
RECOVERY_LOG = "removed"  # kb.recovery logs "map …: removed N statements of detections whose frame was never committed"


def _bulk_threshold() -> int:
    return Writer.__init__.__kwdefaults__["bulk_threshold"]  # type: ignore[index,no-any-return]


@dataclass
class Batch:
    messages: list[dict]  # type: ignore[type-arg]
    acknowledged: bool = False
    answers: list[dict] = field(default_factory=list)  # type: ignore[type-arg]
    """Every answer the server gave to this batch (more than one when it was resent)."""
    resent: int = 0

    @property
    def body(self) -> bytes:
        return "\n".join(json.dumps(m) for m in self.messages).encode()

    @property
    def large(self) -> bool:
        return len(self.messages) * DETECTIONS_PER_FRAME * STATEMENTS_PER_DETECTION >= _bulk_threshold()


def _plan(rng: random.Random, frames: int, seed: int) -> list[Batch]:
    messages = stream(frames, per_frame=DETECTIONS_PER_FRAME, seed=seed)
    batches, start = [], 0
    while start < len(messages):
        low, high = LARGE if rng.random() < 0.4 else SMALL
        size = rng.randint(low, high)
        batches.append(Batch(messages[start : start + size]))
        start += size
    return batches


def _expected(batches: list[Batch], *, acknowledged_only: bool) -> dict[tuple[str, int], int]:
    return {
        (m["robot"], m["seq"]): len(m["detections"])
        for b in batches
        if b.acknowledged or not acknowledged_only
        for m in b.messages
    }


class Client:
    """Posts the batches in order; a batch is acknowledged when its answer arrived (after the commit)."""

    def __init__(self, batches: list[Batch]) -> None:
        self.batches = batches
        self.next = 0
        self.acknowledged = threading.Semaphore(0)
        self.in_flight: Batch | None = None
        self.failure: str | None = None
        """An answer other than 200 (the test fails with it rather than waiting for acknowledgements)."""

    def run(self, url: str) -> None:
        """Post from the first unacknowledged batch on, until the end or until the server dies."""
        # Generous: the first write after a restart waits for the map's live reasoning to load (seconds per
        # 10k detections, in the writer thread), more on a loaded machine.
        with httpx.Client(base_url=url, timeout=600) as http:
            while self.next < len(self.batches):
                batch = self.batches[self.next]
                if self.in_flight is batch:
                    batch.resent += 1  # it was in flight when the server was killed
                self.in_flight = batch
                try:
                    answer = http.post(f"/maps/{MAP}/ingest", content=batch.body, headers=NDJSON)
                except httpx.TransportError:
                    return  # killed with this batch in flight: it is resent after the restart
                if answer.status_code != 200:
                    self.failure = f"batch {self.next}: {answer.status_code} {answer.text[:500]}"
                    self.acknowledged.release()
                    return
                batch.answers.append(answer.json())
                batch.acknowledged = True
                self.in_flight = None
                self.next += 1
                self.acknowledged.release()


def _reference(batches: list[Batch]) -> set[str]:
    """The map the same batches make when nothing is killed (in memory, same writer paths)."""
    with Service.open(None) as service:
        service.ingestion.put_map(MAP, layout(LAYOUT)).result()
        for batch in batches:
            messages, rejected = parse_body(batch.body)
            service.ingestion.ingest(MAP, messages, rejected=rejected).result()
        return map_statements(service.kb, MAP)


def _check_acknowledged_are_stored(data: Path, batches: list[Batch]) -> int:
    """Open the killed server's store directly: it opens, and every acknowledged message is in it.

    Returns the number of orphan detections (a kill between bulk load and transaction leaves some, to be
    removed when the restarted server loads the map)."""
    kb = KnowledgeBase.open(data)
    try:
        contents = read_map(kb.store, MAP)
    finally:
        kb.close()
    problems = exactly_once_problems(contents, MAP, _expected(batches, acknowledged_only=True), orphans_allowed=True)
    assert not problems, problems
    return len(contents.orphans)


def run_kill_cycles(tmp_path: Path, *, seed: int, kills: int, frames: int) -> None:
    """Stream `frames` messages into a real server killed `kills` times at seeded points; check the store.

    Used here at `make test` size and by `tests/fuzz` at length."""
    rng = random.Random(seed)
    batches = _plan(rng, frames, seed)
    assert any(b.large for b in batches) and any(not b.large for b in batches)
    data, log = tmp_path / "store", tmp_path / "serve.log"
    client = Client(batches)
    orphans_after_kills = []
    for cycle in range(kills + 1):
        with ServeProcess(data, log) as server:
            if cycle == 0:
                httpx.put(f"{server.url}/maps/{MAP}", json=LAYOUT, timeout=30).raise_for_status()
            if cycle == kills:
                client.run(server.url)
                assert client.failure is None, f"{client.failure}; the service log:\n{log.read_text()[-4000:]}"
                continue
            worker = threading.Thread(target=client.run, args=(server.url,), daemon=True)
            worker.start()
            for _ in range(rng.randint(1, 3)):
                assert client.acknowledged.acquire(timeout=600), "the server stopped answering"
                assert client.failure is None, f"{client.failure}; the service log:\n{log.read_text()[-4000:]}"
            # The kill point is random by design: a seeded delay into the batches that follow.
            threading.Event().wait(rng.uniform(0.0, 0.2))
            assert server.kill() == -signal.SIGKILL
            worker.join(60)
        orphans_after_kills.append(_check_acknowledged_are_stored(data, batches))

    assert all(b.acknowledged for b in batches)
    for batch in batches:
        if batch.resent:
            # A batch is all or nothing: the resend finds it wholly committed or not at all.
            answer = batch.answers[-1]
            assert (answer["accepted"], answer["duplicates"]) in ((len(batch.messages), 0), (0, len(batch.messages))), answer
    assert sum(b.resent for b in batches) >= 1, "no kill hit a batch in flight; change the seed"

    kb = KnowledgeBase.open(data)
    try:
        contents = read_map(kb.store, MAP)
        problems = exact_problems(contents, MAP, _expected(batches, acknowledged_only=False))
        assert not problems, problems
        assert map_statements(kb, MAP) == _reference(batches)
    finally:
        kb.close()
    if any(orphans_after_kills):
        assert RECOVERY_LOG in log.read_text(), "orphans were left by a kill but no recovery was logged"


def test_acknowledged_detections_survive_sigkill_and_resends_store_them_once(tmp_path: Path) -> None:
    run_kill_cycles(tmp_path, seed=SEED, kills=KILLS, frames=FRAMES)


def test_a_kill_between_bulk_load_and_commit_leaves_orphans_that_recovery_removes(tmp_path: Path) -> None:
    messages = stream(220, per_frame=DETECTIONS_PER_FRAME, seed=SEED + 1)
    small, large = Batch(messages[:20]), Batch(messages[20:220])
    assert large.large and not small.large
    data, log = tmp_path / "store", tmp_path / "serve.log"

    crashing = ServeProcess(data, log, module="tests.durability.crash_after_bulk_load", env={ENVIRONMENT: "1"})
    with crashing as server, httpx.Client(base_url=server.url, timeout=60) as http:
        http.put(f"/maps/{MAP}", json=LAYOUT).raise_for_status()
        http.post(f"/maps/{MAP}/ingest", content=small.body, headers=NDJSON).raise_for_status()
        small.acknowledged = True
        with pytest.raises(httpx.TransportError):
            http.post(f"/maps/{MAP}/ingest", content=large.body, headers=NDJSON)
        assert server.wait() == -signal.SIGKILL

    kb = KnowledgeBase.open(data)
    try:
        contents = read_map(kb.store, MAP)
    finally:
        kb.close()
    assert len(contents.orphans) == sum(len(m["detections"]) for m in large.messages), "the bulk load did not reach the store"
    assert not (_expected([large], acknowledged_only=False).keys() & contents.frames)

    with ServeProcess(data, log) as server:
        answer = httpx.post(f"{server.url}/maps/{MAP}/ingest", content=large.body, headers=NDJSON, timeout=60)
        assert answer.status_code == 200, answer.text
        assert (answer.json()["accepted"], answer.json()["duplicates"]) == (len(large.messages), 0)
    assert RECOVERY_LOG in log.read_text()

    kb = KnowledgeBase.open(data)
    try:
        contents = read_map(kb.store, MAP)
        problems = exact_problems(contents, MAP, _expected([small, large], acknowledged_only=False))
        assert not problems, problems
        assert map_statements(kb, MAP) == _reference([small, large])
    finally:
        kb.close()
