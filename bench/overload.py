"""The overload harness: many robots on websockets, a runaway SPARQL query, a liveness probe, all at once.

Used by `tests/overload` (is everything answered, acknowledged and stored?) and `bench/bench_overload.py`
(how long does an acknowledgement take, unloaded and loaded?), against a real `vimantic serve` process.

- `swarm`: N robots, each on its own `WS /maps/{map}/robots/{robot}`, sending detections at a fixed rate
  and timing each message from send to its `{"ack": seq}`.
- `RunawayQueries`: a thread that keeps POSTing a query whose evaluation never ends on its own (a cartesian
  product of every triple with itself, three times, counted), so that the service's deadline must stop it.
- `HealthProbe`: a thread that polls `/healthz` and keeps every answer's status and latency.
"""

from __future__ import annotations

import asyncio
import json
import threading
import time
from dataclasses import dataclass, field

import httpx
import websockets

RUNAWAY_QUERY = "SELECT (COUNT(*) AS ?n) WHERE { ?a ?b ?c . ?d ?e ?f . ?g ?h ?i }"
"""Counts the cube of the store's triples (the T-box alone holds thousands): runs until it is stopped."""


@dataclass
class SwarmResult:
    latencies: list[float] = field(default_factory=list)
    """Seconds from sending each message to receiving its acknowledgement, every robot's."""
    acknowledged: dict[str, set[int]] = field(default_factory=dict)
    errors: list[str] = field(default_factory=list)
    """Error frames and lost connections."""


def _message(robot: str, seq: int, stamp: float) -> str:
    detections = [
        {"category": "bottle", "score": 0.9, "position": {"x": 1.0 + 0.01 * (seq % 7), "y": 0.1 * (i - 1), "z": 0.7}, "yaw": 0.0,
         "size": {"x": 0.08, "y": 0.08, "z": 0.25}}
        for i in range(3)
    ]
    return json.dumps({"type": "detections", "robot": robot, "seq": seq, "stamp": stamp,
                       "robot_pose": {"x": 1.0, "y": 1.0, "z": 0.0, "yaw": 0.0}, "detections": detections})


async def _robot(url: str, robot: str, messages: int, period: float, headers: dict[str, str], result: SwarmResult, start: float) -> None:
    sent: dict[int, float] = {}
    acknowledged = result.acknowledged.setdefault(robot, set())
    try:
        async with websockets.connect(url, additional_headers=headers, open_timeout=30, max_size=None) as ws:
            hello = json.loads(await ws.recv())
            if hello.get("type") != "hello":
                result.errors.append(f"{robot}: expected hello, got {hello}")
                return

            async def send() -> None:
                for seq in range(messages):
                    delay = start + seq * period - time.perf_counter()
                    if delay > 0:
                        await asyncio.sleep(delay)  # a robot's camera rate, not a wait for an event
                    sent[seq] = time.perf_counter()
                    await ws.send(_message(robot, seq, 1_700_000_000.0 + seq * period))

            sender = asyncio.create_task(send())
            while len(acknowledged) < messages:
                answer = json.loads(await ws.recv())
                if "ack" in answer:
                    result.latencies.append(time.perf_counter() - sent[answer["ack"]])
                    acknowledged.add(answer["ack"])
                elif "error" in answer:
                    result.errors.append(f"{robot}: {answer['error']}")
                    acknowledged.add(answer.get("seq", -1))
            await sender
    except (OSError, websockets.ConnectionClosed, asyncio.TimeoutError) as error:
        result.errors.append(f"{robot}: connection lost: {error!r}")


async def swarm(base_url: str, map_id: str, *, robots: int, messages: int, rate_hz: float, token: str | None = None,
                prefix: str = "robot", in_phase: bool = True) -> SwarmResult:
    """Run `robots` robots at once, each sending `messages` messages at `rate_hz`; wait for every answer.

    `in_phase`: every robot sends at the same instants (a burst of `robots` frames each period: the worst case);
    otherwise their first frames are spread over one period, as independent cameras' would be."""
    result = SwarmResult()
    headers = {"Authorization": f"Bearer {token}"} if token else {}
    ws_base = base_url.replace("http://", "ws://")
    start = time.perf_counter() + 0.5  # every robot connected before the first frame
    period = 1.0 / rate_hz
    await asyncio.gather(
        *(_robot(f"{ws_base}/maps/{map_id}/robots/{prefix}-{i}", f"{prefix}-{i}", messages, period, headers, result,
                 start if in_phase else start + i * period / robots)
          for i in range(robots))
    )
    return result


class _Poller(threading.Thread):
    def __init__(self) -> None:
        super().__init__(daemon=True)
        self.stopping = threading.Event()

    def stop(self) -> None:
        self.stopping.set()
        self.join(60)

    def __enter__(self) -> _Poller:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


class RunawayQueries(_Poller):
    """Keeps one runaway query running at a time, each with deadline `timeout`; keeps each answer's status."""

    def __init__(self, base_url: str, timeout: float, query: str = RUNAWAY_QUERY) -> None:
        super().__init__()
        self.base_url, self.timeout, self.query = base_url, timeout, query
        self.answers: list[tuple[int, float]] = []
        """(status, seconds) of every query; a transport failure is status 0."""

    def run(self) -> None:
        with httpx.Client(base_url=self.base_url, timeout=self.timeout + 60) as http:
            while not self.stopping.is_set():
                started = time.perf_counter()
                try:
                    answer = http.post("/sparql", params={"timeout": self.timeout}, content=self.query,
                                       headers={"Content-Type": "application/sparql-query", "Accept": "application/sparql-results+json"})
                    status = answer.status_code
                except httpx.TransportError:
                    status = 0
                self.answers.append((status, time.perf_counter() - started))


class HealthProbe(_Poller):
    """Polls `/healthz` every `interval` seconds; keeps (status, seconds) of each answer (0: no answer)."""

    def __init__(self, base_url: str, interval: float = 0.05, timeout: float = 10.0) -> None:
        super().__init__()
        self.base_url, self.interval, self.timeout = base_url, interval, timeout
        self.answers: list[tuple[int, float]] = []

    def run(self) -> None:
        with httpx.Client(base_url=self.base_url, timeout=self.timeout) as http:
            while not self.stopping.wait(self.interval):
                started = time.perf_counter()
                try:
                    status = http.get("/healthz").status_code
                except httpx.TransportError:
                    status = 0
                self.answers.append((status, time.perf_counter() - started))


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))] if ordered else float("nan")
