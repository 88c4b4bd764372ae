"""Ingest throughput end to end (HTTP NDJSON into the on-disk store) against raw pyoxigraph, and finder latency.

- vimantic: a `vimantic serve` process; one client POSTs NDJSON batches and waits for each answer (which comes
  only once the batch is committed). Detections per second over the whole run.
- peer: the very statements that run left in the map graph, as prebuilt `Quad`s, `extend`ed into a fresh on-disk
  store in as many transactions as there were requests — the limit for transactional writes of those triples
  (building the quads is not timed). `bulk_extend` of the same quads is shown too.
- find-object: p50/p99 of `POST /tasks/find-object` on the resulting map (100k detections in the full run), once
  live reasoning has caught up and the server has compacted the store after the import (`kb.compaction`); then
  again while one more robot streams into the map at 10 Hz (its detections merge into the objects the finder
  reads, so the rows it keeps go stale as a live map's do); and of the query alone in-process, with the rows it
  keeps (`queries.kept_objects`) and with every row read (`audit`: what it did before it kept them).
"""

from __future__ import annotations

import random
import statistics
import tempfile
import threading
import time
from pathlib import Path

import httpx
from pyoxigraph import NamedNode, Store

from bench.common import Result
from bench.server_process import ServerProcess
from bench.streams import LAYOUT, ndjson_batches, stream
from kb.iris import MapIris

BATCH = 500  # messages per request: 2,500 detections


def _percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def run(quick: bool) -> list[Result]:
    frames = 4_000 if quick else 20_000
    messages = stream(frames)
    detections = sum(len(m["detections"]) for m in messages)
    batches = ndjson_batches(messages, BATCH)
    results: list[Result] = []
    with tempfile.TemporaryDirectory(prefix="vimantic-bench-") as tmp:
        data = Path(tmp) / "store"
        with ServerProcess(data) as server, httpx.Client(base_url=server.url, timeout=120) as client:
            client.put("/maps/bench", json=LAYOUT).raise_for_status()
            started = time.perf_counter()
            for body in batches:
                client.post("/maps/bench/ingest", content=body, headers={"Content-Type": "application/x-ndjson"}).raise_for_status()
            ingest_seconds = time.perf_counter() - started
            # The finder is measured on the map as ingested, once live reasoning has caught up with the last batches
            # (after 100k detections it works for about 10 s more) and the server has compacted the store after
            # them; finder latency under ingest is the overload benchmark's.
            settle_seconds = server.wait_reasoned()
            latencies = _finder_latencies(client, 300 if quick else 1000)
            live_latencies, live_frames = _finder_latencies_while_streaming(client, 300 if quick else 1000)
        quads = _map_quads(data)
        raw_seconds = _extend_seconds(quads, len(batches), bulk=False)
        bulk_seconds = _extend_seconds(quads, len(batches), bulk=True)
        query_latencies = _query_latencies(data, 300 if quick else 1000)
        audit_latencies = _query_latencies(data, 300 if quick else 1000, audit=True)
    rate = detections / ingest_seconds
    results.append(
        Result("ingest", f"HTTP NDJSON → on-disk store ({detections:,} detections, {len(quads):,} statements)", rate, "det/s",
               peer="pyoxigraph extend, same statements", peer_value=detections / raw_seconds, target="≥ 5,000 det/s and ≥ 0.5×")
    )
    results.append(Result("ingest", "same, against bulk_extend", rate, "det/s", peer="pyoxigraph bulk_extend", peer_value=detections / bulk_seconds))
    results.append(
        Result("find-object", f"HTTP p50 ({detections:,}-detection map)", _percentile(latencies, 0.5) * 1000, "ms", higher_is_better=False,
               note=f"measured once live reasoning had caught up and the store was compacted, {settle_seconds:.0f} s after the last batch")
    )
    results.append(Result("find-object", "HTTP p99", _percentile(latencies, 0.99) * 1000, "ms", higher_is_better=False, target="≤ 10 ms"))
    live = f"{live_frames} frames of 5 detections committed during the {len(live_latencies)} questions"
    results.append(Result("find-object", "HTTP p50, one robot streaming at 10 Hz", _percentile(live_latencies, 0.5) * 1000, "ms", higher_is_better=False, note=live))
    results.append(Result("find-object", "HTTP p99, one robot streaming at 10 Hz", _percentile(live_latencies, 0.99) * 1000, "ms", higher_is_better=False))
    for name, q in (("p50", 0.5), ("p99", 0.99)):
        results.append(
            Result("find-object", f"query in-process {name}", _percentile(query_latencies, q) * 1000, "ms", higher_is_better=False,
                   peer="every row read (audit)", peer_value=_percentile(audit_latencies, q) * 1000)
        )
    return results


def _finder_latencies(client: httpx.Client, n: int) -> list[float]:
    rng = random.Random(1)
    times = []
    for i in range(n):
        body = {"category": rng.choice(["bottle", "cup", "chair", "furniture"]), "from": {"x": rng.uniform(0, 20), "y": rng.uniform(0, 16)}}
        started = time.perf_counter()
        client.post("/maps/bench/tasks/find-object", json=body).raise_for_status()
        times.append(time.perf_counter() - started)
    return times[min(20, n // 10):]  # the first calls warm caches


def _finder_latencies_while_streaming(client: httpx.Client, n: int) -> tuple[list[float], int]:
    """Finder latencies while another thread posts one robot's frames at 10 Hz (same objects: they merge)."""
    frames = stream(2_000, robot="bench-live")
    stop = threading.Event()
    posted = 0

    def robot() -> None:
        nonlocal posted
        with httpx.Client(base_url=str(client.base_url), timeout=60) as own:
            for message in frames:
                if stop.wait(0.1):
                    return
                own.post("/maps/bench/ingest", json=message).raise_for_status()
                posted += 1

    streaming = threading.Thread(target=robot, name="bench-live-robot")
    streaming.start()
    try:
        time.sleep(1.0)  # the stream under way
        latencies = _finder_latencies(client, n)
    finally:
        stop.set()
        streaming.join()
    return latencies, posted


def _query_latencies(data: Path, n: int, *, audit: bool = False) -> list[float]:
    from vimantic.service import Service
    from queries import find_object

    rng = random.Random(2)
    with Service.open(data) as service:
        times = []
        for _ in range(n):
            started = time.perf_counter()
            find_object(service.kb, service.objects, "bench", rng.choice(["bottle", "cup", "chair"]), start=(rng.uniform(0, 20), rng.uniform(0, 16)), audit=audit)
            times.append(time.perf_counter() - started)
    return times[20:]


def _map_quads(data: Path) -> list:  # type: ignore[type-arg]
    store = Store(str(data))
    quads = list(store.quads_for_pattern(None, None, None, NamedNode(MapIris.of("bench").graph)))
    del store
    return quads


def _extend_seconds(quads: list, transactions: int, *, bulk: bool) -> float:  # type: ignore[type-arg]
    with tempfile.TemporaryDirectory(prefix="vimantic-peer-") as tmp:
        store = Store(tmp)
        size = max(1, len(quads) // transactions)
        started = time.perf_counter()
        if bulk:
            store.bulk_extend(quads)
        else:
            for i in range(0, len(quads), size):
                store.extend(quads[i : i + size])
        store.flush()
        seconds = time.perf_counter() - started
        del store
    return seconds
