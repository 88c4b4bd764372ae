"""Under overload everything is still answered: 50 robots on websockets and a runaway SPARQL query at once.

A real `vimantic serve` process; the harness is `bench/overload.py` (whose benchmark measures the latencies this
test must not assert). Checks: every robot's every message is acknowledged and stored exactly once; `/healthz`
answers 200 to every poll throughout; the runaway query is stopped at its deadline (503) every time instead of
running on; afterwards an ordinary query is answered.
"""

from __future__ import annotations

import asyncio
from pathlib import Path

import httpx
import pytest

from bench.overload import HealthProbe, RunawayQueries, swarm
from kb import KnowledgeBase
from tests.durability.process import ServeProcess
from tests.durability.store_checks import exact_problems, read_map
from tests.helpers import TWO_ROOMS

pytestmark = pytest.mark.overload

MAP = "busy"
ROBOTS = 50
MESSAGES = 8
RATE_HZ = 5.0
QUERY_DEADLINE = 1.5


def test_fifty_robots_and_a_runaway_query_leave_ingestion_and_liveness_answering(tmp_path: Path) -> None:
    data = tmp_path / "store"
    with ServeProcess(data, tmp_path / "serve.log") as server:
        httpx.put(f"{server.url}/maps/{MAP}", json=TWO_ROOMS, timeout=30).raise_for_status()
        with HealthProbe(server.url) as health, RunawayQueries(server.url, QUERY_DEADLINE) as runaway:
            result = asyncio.run(swarm(server.url, MAP, robots=ROBOTS, messages=MESSAGES, rate_hz=RATE_HZ))
            runaway.stopping.set()
        assert not result.errors, result.errors[:5]
        assert all(len(seqs) == MESSAGES for seqs in result.acknowledged.values()) and len(result.acknowledged) == ROBOTS
        assert health.answers and all(status == 200 for status, _ in health.answers), [a for a in health.answers if a[0] != 200][:5]
        assert runaway.answers and all(status == 503 for status, _ in runaway.answers), runaway.answers[:5]
        ordinary = httpx.get(f"{server.url}/sparql", params={"query": "ASK { ?s ?p ?o }"}, headers={"Accept": "application/sparql-results+json"}, timeout=30)
        assert ordinary.status_code == 200 and ordinary.json()["boolean"] is True
    kb = KnowledgeBase.open(data)
    try:
        expected = {(f"robot-{r}", seq): 3 for r in range(ROBOTS) for seq in range(MESSAGES)}
        assert not exact_problems(read_map(kb.store, MAP), MAP, expected)
    finally:
        kb.close()
