"""Runaway and overload: websocket ingest latency with 50 robots and a runaway SPARQL query, and liveness.

Against one `vimantic serve` process over an on-disk store (harness: `bench/overload.py`), three phases:
- unloaded: one robot at 5 Hz;
- 50 robots at 5 Hz each (250 messages/s, 3 detections each);
- the same 50 robots while a runaway query (a cartesian cube, counted) is kept running, each stopped at a
  5 s deadline, and `/healthz` is polled every 50 ms.
The robots send in phase (all 50 frames at the same instant, every period: the worst case, and the target's rows);
the last two phases run again with the robots' phases spread over the period, as independent cameras' would be.
Then the first two phases run against the store's floor (`bench/ack_floor.py --mode store`: a server on the same
stack that only parses each frame and commits the statements vimantic writes for it), which tells how much of the
in-phase burst's latency any service writing these statements to Oxigraph pays on this machine.
A warm-up robot runs first (the first write to a map loads its state and its live reasoning, seconds that
belong to no phase). Latency is from sending a message to receiving its `{"ack": seq}` (the ack comes after the commit). The
target (issue 8): with the runaway query and 50 robots, ingest p99 ≤ 2× its unloaded value, i.e. a ratio
≥ 0.5 in the table; and `/healthz` answers throughout.
"""

from __future__ import annotations

import asyncio
import tempfile
from pathlib import Path

import httpx

from bench.common import Result
from bench.overload import HealthProbe, RunawayQueries, percentile, swarm
from bench.server_process import ServerProcess

TOPIC = "overload"
MAP = "overload"
LAYOUT = {"rooms": [{"id": "room1", "polygon": [[0, 0], [6, 0], [6, 4], [0, 4]]}], "doors": []}
RATE_HZ = 5.0
ROBOTS = 50
DEADLINE = 5.0


def run(quick: bool) -> list[Result]:
    messages = 20 if quick else 60
    with tempfile.TemporaryDirectory(prefix="vimantic-overload-") as tmp:
        with ServerProcess(Path(tmp) / "store", "--query-timeout", str(DEADLINE)) as server:
            httpx.put(f"{server.url}/maps/{MAP}", json=LAYOUT, timeout=30).raise_for_status()
            # Warm-up, not measured: the first write loads the map's state and its live reasoning.
            asyncio.run(swarm(server.url, MAP, robots=2, messages=10, rate_hz=RATE_HZ, prefix="warm"))
            unloaded = asyncio.run(swarm(server.url, MAP, robots=1, messages=messages * 2, rate_hz=RATE_HZ, prefix="alone"))
            crowd = asyncio.run(swarm(server.url, MAP, robots=ROBOTS, messages=messages, rate_hz=RATE_HZ, prefix="crowd"))
            with HealthProbe(server.url) as health, RunawayQueries(server.url, DEADLINE) as runaway:
                loaded = asyncio.run(swarm(server.url, MAP, robots=ROBOTS, messages=messages, rate_hz=RATE_HZ, prefix="loaded"))
                runaway.stopping.set()
            spread = asyncio.run(swarm(server.url, MAP, robots=ROBOTS, messages=messages, rate_hz=RATE_HZ, prefix="spread", in_phase=False))
            with RunawayQueries(server.url, DEADLINE) as runaway_spread:
                spread_loaded = asyncio.run(swarm(server.url, MAP, robots=ROBOTS, messages=messages, rate_hz=RATE_HZ, prefix="spread-loaded", in_phase=False))
                runaway_spread.stopping.set()
    with tempfile.TemporaryDirectory(prefix="vimantic-overload-floor-") as tmp:
        with ServerProcess(Path(tmp) / "store", program=("bench.ack_floor", "--mode", "store")) as floor:
            floor_unloaded = asyncio.run(swarm(floor.url, MAP, robots=1, messages=messages * 2, rate_hz=RATE_HZ, prefix="alone"))
            floor_crowd = asyncio.run(swarm(floor.url, MAP, robots=ROBOTS, messages=messages, rate_hz=RATE_HZ, prefix="crowd"))
    floor_base_p99 = percentile(floor_unloaded.latencies, 0.99) * 1000
    floor_crowd_p99 = percentile(floor_crowd.latencies, 0.99) * 1000
    base_p99 = percentile(unloaded.latencies, 0.99) * 1000
    crowd_p99 = percentile(crowd.latencies, 0.99) * 1000
    loaded_p99 = percentile(loaded.latencies, 0.99) * 1000
    health_ok = sum(1 for status, _ in health.answers if status == 200)
    health_times = [seconds for _, seconds in health.answers]
    stopped = [seconds for status, seconds in runaway.answers if status == 503]
    spread_p99 = percentile(spread.latencies, 0.99) * 1000
    spread_loaded_p99 = percentile(spread_loaded.latencies, 0.99) * 1000
    errors = len(unloaded.errors) + len(crowd.errors) + len(loaded.errors) + len(spread.errors) + len(spread_loaded.errors)
    shape = f"{messages} msgs/robot at {RATE_HZ:g} Hz, 3 detections each"
    return [
        Result(TOPIC, "ingest ack p50, 1 robot (unloaded)", percentile(unloaded.latencies, 0.5) * 1000, "ms", higher_is_better=False, note=shape),
        Result(TOPIC, "ingest ack p99, 1 robot (unloaded)", base_p99, "ms", higher_is_better=False),
        Result(TOPIC, f"ingest ack p99, {ROBOTS} robots", crowd_p99, "ms", peer="unloaded p99", peer_value=base_p99, higher_is_better=False),
        Result(
            TOPIC, f"ingest ack p99, {ROBOTS} robots + runaway query", loaded_p99, "ms", peer="unloaded p99", peer_value=base_p99,
            higher_is_better=False, target="ratio ≥ 0.5 (p99 ≤ 2× unloaded)", note=f"{errors} ws errors",
        ),
        Result(
            TOPIC, "same, against 50 robots without the query", loaded_p99, "ms", peer=f"{ROBOTS} robots p99", peer_value=crowd_p99,
            higher_is_better=False, note="what the runaway query alone costs ingestion",
        ),
        Result(TOPIC, f"ingest ack p99, {ROBOTS} robots, phases spread", spread_p99, "ms", peer="unloaded p99", peer_value=base_p99, higher_is_better=False),
        Result(
            TOPIC, f"ingest ack p99, {ROBOTS} robots, phases spread + runaway query", spread_loaded_p99, "ms", peer="unloaded p99",
            peer_value=base_p99, higher_is_better=False, note=f"without the query: {spread_p99:.1f} ms",
        ),
        Result(
            TOPIC, f"the store's floor: ingest ack p99, {ROBOTS} robots in phase", floor_crowd_p99, "ms", peer="the floor, 1 robot",
            peer_value=floor_base_p99, higher_is_better=False,
            note="bench/ack_floor.py --mode store: parse, commit vimantic's statements, ack; no query",
        ),
        Result(
            TOPIC, "/healthz p99 during the load", percentile(health_times, 0.99) * 1000, "ms", higher_is_better=False,
            note=f"{health_ok}/{len(health.answers)} answered 200; max {max(health_times, default=0) * 1000:.0f} ms",
        ),
        Result(
            TOPIC, "runaway query stopped after", percentile(stopped, 0.5), "s", higher_is_better=False, target=f"≈ {DEADLINE:g} s deadline",
            note=f"{len(stopped)}/{len(runaway.answers)} stopped with 503",
        ),
    ]
