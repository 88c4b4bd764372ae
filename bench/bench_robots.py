"""Many robots at once over the native websocket: N robots at 10 Hz, 5 detections per frame, for a fixed time.

The service is a real `vimantic serve --data DIR` (uvicorn over an on-disk store in a temp dir) in its own
process; the robots are `vimantic.client.RobotClient`s, each its own websocket, spread over worker processes
(asyncio inside each) talking to it over loopback. Each robot sends its frames on a fixed 10 Hz schedule (phases
spread over the period) without waiting for acks, so a slow service shows as latency, not as a lower offered rate.

Measured: the sustained ingest rate (detections acknowledged per second of the run), ack latency (submit to ack,
in the robot's process) p50/p99, and, by SPARQL over HTTP afterwards, lost detections (sent, not in the store) and
duplicated ones (fused into objects more than once: the objects' vm:nDetections summed against the detections
linked to them). Target from issue 3: 50 robots, p99 ≤ 50 ms, none lost, none duplicated.

The 2-core machine runs the service and the robots' processes at once, so the robots' own CPU use is part of
the latency measured; `late` in the notes counts frames the robot itself sent over 20 ms behind schedule.

Four floors are measured beside vimantic at 50 robots, with the same robots (`bench/ack_floor.py`): a server on the
same stack that only parses each frame and acknowledges it; one that also commits the statements vimantic writes
for a frame (about 54, in groups, one thread, the same SPARQL update form) before acknowledging; one that commits
in the same update the entailments vimantic's reasoner writes for the frame too (42 more for 5 detections); and one
that bulk-loads those entailments beside the commits, as vimantic's reasoner does with its large jobs. None fuses,
validates nor reasons: the last two are the least that all of vimantic's statements cost in an on-disk Oxigraph
store on this machine, where the store commits one transaction at a time. Each floor reports its committing
thread's CPU per statement and how much of the run it was busy.
"""

from __future__ import annotations

import asyncio
import math
import multiprocessing
import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx
import numpy as np

from bench.common import Result
from bench.server_process import VIMANTIC, ServerProcess

TOPIC = "robots"
RATE_HZ = 10.0
DETECTIONS_PER_FRAME = 5
TARGET_P99_MS = 50.0
LATE_S = 0.020

LAYOUT = {
    "rooms": [
        {"id": "living1", "polygon": [[0, 0], [12, 0], [12, 8], [0, 8]]},
        {"id": "kitchen1", "polygon": [[12, 0], [20, 0], [20, 8], [12, 8]]},
    ],
    "doors": [{"rooms": ["living1", "kitchen1"], "at": [12, 4]}],
}
# Five things around each robot, 1-1.8 m away (inside the 2 m range): (category, dx, dy, z, size x/y/z).
SCENE = [
    ("chair", 1.2, 0.3, 0.45, (0.5, 0.5, 0.9)),
    ("bottle", 1.0, -0.6, 0.8, (0.08, 0.08, 0.25)),
    ("cup", 1.5, 0.9, 0.8, (0.09, 0.09, 0.1)),
    ("tv", 1.8, -0.2, 1.0, (1.0, 0.1, 0.6)),
    ("potted plant", 1.1, 1.2, 0.3, (0.4, 0.4, 0.6)),
]

COUNTS = """PREFIX vm: <https://w3id.org/vimantic/ontology#>
SELECT (COUNT(DISTINCT ?d) AS ?detections) (COUNT(DISTINCT ?f) AS ?frames) WHERE {
  GRAPH <https://w3id.org/vimantic/map/bench> { { ?d a vm:Detection } UNION { ?f a vm:Frame } }
}"""
FUSED = """PREFIX vm: <https://w3id.org/vimantic/ontology#>
SELECT (COUNT(?d) AS ?linked) (SUM(COALESCE(?n, 0)) AS ?counted) WHERE {
  GRAPH <https://w3id.org/vimantic/map/bench> { { ?d vm:isPartOf ?o } UNION { ?o vm:nDetections ?n } }
}"""


# --------------------------------------------------------------------------- the robots' processes
@dataclass
class RobotReport:
    sent: int = 0
    acked: int = 0
    duplicates: int = 0
    errors: int = 0
    reconnects: int = 0
    late: int = 0
    latencies: list[float] = field(default_factory=list)


def _frame(robot: str, index: int, seq: int, x: float, y: float, rng: np.random.Generator) -> dict[str, Any]:
    detections = []
    for category, dx, dy, z, (sx, sy, sz) in SCENE:
        jx, jy = rng.normal(0.0, 0.01, 2)
        detections.append(
            {
                "category": category,
                "score": 0.9,
                "position": {"x": dx + float(jx), "y": dy + float(jy), "z": z},
                "yaw": 0.0,
                "size": {"x": sx, "y": sy, "z": sz},
            }
        )
    return {
        "type": "detections",
        "robot": robot,
        "seq": seq,
        "stamp": 1_700_000_000.0 + seq / RATE_HZ,
        "frame": "robot",
        "robot_pose": {"x": x, "y": y, "z": 0.0, "yaw": 0.0},
        "detections": detections,
    }


async def _robot(url: str, index: int, count: int, frames: int, start: float, report: RobotReport) -> None:
    from vimantic.client import RobotClient

    robot = f"robot-{index}"
    # Robots on a grid 2.5 m apart, so each sees its own five things.
    x, y = 0.5 + (index % 6) * 2.5, 0.5 + (index // 6 % 3) * 2.5
    rng = np.random.default_rng(index)
    period = 1.0 / RATE_HZ
    phase = period * index / max(count, 1)
    pending: list[asyncio.Future[Any]] = []
    async with RobotClient(url, "bench", robot, window=64) as client:
        loop = asyncio.get_running_loop()
        for k in range(frames):
            due = start + phase + k * period
            delay = due - time.time()
            if delay > 0:
                await asyncio.sleep(delay)
            elif -delay > LATE_S:
                report.late += 1
            message = _frame(robot, index, k + 1, x, y, rng)
            sent_at = loop.time()
            future = await client.submit(message)
            report.sent += 1
            future.add_done_callback(lambda f, t=sent_at: _answered(f, t, loop.time(), report))
            pending.append(future)
        await asyncio.gather(*pending, return_exceptions=True)
        report.reconnects += client.stats.reconnects


def _answered(future: asyncio.Future[Any], sent_at: float, now: float, report: RobotReport) -> None:
    if future.cancelled() or future.exception() is not None:
        report.errors += 1
        return
    report.acked += 1
    report.duplicates += future.result().duplicate
    report.latencies.append(now - sent_at)


def _robots(url: str, indexes: list[int], count: int, frames: int, ready: Any, go: Any, start: Any, results: Any) -> None:
    """Worker process: some of the robots, each its own websocket, in one event loop."""

    async def main() -> RobotReport:
        report = RobotReport()
        ready.put(len(indexes))
        await asyncio.to_thread(go.wait)
        await asyncio.gather(*(_robot(url, i, count, frames, start.value, report) for i in indexes))
        return report

    report = asyncio.run(main())
    results.put(report)


# --------------------------------------------------------------------------- one run
@dataclass
class RunReport:
    robots: int
    seconds: float
    sent: int
    acked: int
    errors: int
    duplicate_acks: int
    reconnects: int
    late: int
    latencies: np.ndarray
    load: float
    """The machine's 1-minute load average at the end of the run (other work shares the cores)."""
    stored_detections: int = 0
    stored_frames: int = 0
    linked: int = 0
    counted: int = 0
    """What the store holds afterwards (vimantic's runs only: a floor is not asked)."""
    floor_stats: dict[str, float] = field(default_factory=dict)
    """A floor's own account of its committing thread (`GET /stats` of `bench.ack_floor`)."""

    @property
    def lost(self) -> int:
        return self.sent * DETECTIONS_PER_FRAME - self.stored_detections

    @property
    def duplicated(self) -> int:
        return self.counted - self.linked


def measure(robots: int, seconds: float, workers: int | None = None, floor: str | None = None) -> RunReport:
    """Run `robots` robots for `seconds` against a fresh service and check the store afterwards (or, with `floor`,
    against `bench.ack_floor` in that mode, unchecked)."""
    context = multiprocessing.get_context("spawn")
    workers = workers or min(robots, 4)
    frames = int(seconds * RATE_HZ)
    with tempfile.TemporaryDirectory(prefix="vimantic-bench-robots-") as tmp:
        program = VIMANTIC if floor is None else ("bench.ack_floor", "--mode", floor)
        with ServerProcess(Path(tmp) / "store", program=program) as server:
            url = server.url
            if floor is None:
                with httpx.Client(base_url=url, timeout=60) as http:
                    http.put("/maps/bench", json=LAYOUT).raise_for_status()
            ready, results = context.Queue(), context.Queue()
            go, start = context.Event(), context.Value("d", 0.0)
            shares = [list(range(robots))[w::workers] for w in range(workers)]
            processes = [
                context.Process(target=_robots, args=(url, share, robots, frames, ready, go, start, results), daemon=True)
                for share in shares
            ]
            for process in processes:
                process.start()
            for _ in processes:
                ready.get(timeout=120)
            start.value = time.time() + 1.0  # every robot connected: begin together, a second from now
            go.set()
            reports = [results.get(timeout=seconds + 300) for _ in processes]
            elapsed = time.time() - start.value
            for process in processes:
                process.join(30)
            stored: dict[str, Any] = {}
            if floor is not None:
                stored["floor_stats"] = httpx.get(url + "/stats", timeout=60).json()
            else:
                with httpx.Client(base_url=url, timeout=60) as http:
                    counts, fused = _select(http, COUNTS), _select(http, FUSED)
                stored = {"stored_detections": int(counts["detections"]), "stored_frames": int(counts["frames"]),
                          "linked": int(fused["linked"]), "counted": int(fused["counted"])}
    latencies = np.array([t for r in reports for t in r.latencies]) * 1e3
    return RunReport(
        robots=robots,
        seconds=elapsed,
        sent=sum(r.sent for r in reports),
        acked=sum(r.acked for r in reports),
        errors=sum(r.errors for r in reports),
        duplicate_acks=sum(r.duplicates for r in reports),
        reconnects=sum(r.reconnects for r in reports),
        late=sum(r.late for r in reports),
        latencies=latencies,
        load=os.getloadavg()[0],
        **stored,
    )


def _select(http: httpx.Client, query: str) -> dict[str, str]:
    response = http.post("/sparql", content=query.encode(), headers={"Content-Type": "application/sparql-query"})
    response.raise_for_status()
    (row,) = response.json()["results"]["bindings"]
    return {name: value["value"] for name, value in row.items()}


# --------------------------------------------------------------------------- the table
def run(quick: bool) -> list[Result]:
    seconds = 4.0 if quick else 20.0
    reports = [measure(n, seconds) for n in (1, 10, 50)]
    single = reports[0]
    results: list[Result] = []
    for r in reports:
        offered = r.robots * RATE_HZ * DETECTIONS_PER_FRAME
        p50, p99 = (float(np.percentile(r.latencies, q)) if len(r.latencies) else math.nan for q in (50, 99))
        label = f"{r.robots} robot{'s' if r.robots > 1 else ''}"
        common = f"{r.seconds:.0f} s at 10 Hz × 5 detections; {r.late} frames sent late by the robots; {r.reconnects} reconnects"
        results.append(
            Result(TOPIC, f"{label}: sustained ingest", r.acked * DETECTIONS_PER_FRAME / r.seconds, "detections/s",
                   target=f"{offered:,.0f} offered", note=f"{r.acked}/{r.sent} frames acked, {r.errors} errors; load average {r.load:.1f}")
        )
        peer = None if r is single else "1 robot"
        results.append(
            Result(TOPIC, f"{label}: p50 ack latency", p50, "ms", peer=peer, peer_value=None if peer is None else float(np.percentile(single.latencies, 50)),
                   higher_is_better=False, note=common)
        )
        results.append(
            Result(TOPIC, f"{label}: p99 ack latency", p99, "ms", peer=peer, peer_value=None if peer is None else float(np.percentile(single.latencies, 99)),
                   higher_is_better=False, target=f"≤ {TARGET_P99_MS:.0f} ms" if r.robots == 50 else None,
                   note=f"max {r.latencies.max():.0f} ms" if len(r.latencies) else None)
        )
        results.append(
            Result(TOPIC, f"{label}: lost + duplicated detections", float(r.lost + r.duplicated), "detections", target="0",
                   note=f"{r.lost} lost, {r.duplicated} duplicated; stored {r.stored_detections} detections in {r.stored_frames} frames of "
                        f"{r.sent} sent; {r.duplicate_acks} duplicate acks")
        )
    many = reports[-1]
    floors = (
        ("ack", "parsing and acknowledging only"),
        ("store", "parsing, committing vimantic's statements, acknowledging"),
        ("entailed", "parsing, committing vimantic's statements and their entailments, acknowledging"),
        ("aside", "the same, the entailments bulk-loaded beside the commits as vimantic's reasoner does"),
    )
    for floor, what in floors:
        f = measure(many.robots, seconds, floor=floor)
        p50, p99 = (float(np.percentile(f.latencies, q)) for q in (50, 99))
        committed = ""
        if f.floor_stats.get("statements"):
            s = f.floor_stats
            committed = (f"; its committer: {s['statements'] / f.seconds:,.0f} statements/s, {s['commit_cpu_s'] * 1e6 / s['statements']:.0f} µs CPU each, "
                         f"busy {s['commit_wall_s'] / f.seconds:.2f} of the run")
        results.append(
            Result(TOPIC, f"{many.robots} robots: p99 ack latency against a floor", float(np.percentile(many.latencies, 99)), "ms",
                   peer=f"floor: {what}", peer_value=p99, higher_is_better=False,
                   note=f"the floor's p50 {p50:.1f} ms, max {f.latencies.max():.0f} ms, {f.acked}/{f.sent} acked in {f.seconds:.1f} s{committed} "
                        f"(bench/ack_floor.py --mode {floor})")
        )
    return results
