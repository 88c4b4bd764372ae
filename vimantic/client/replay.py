"""Replaying a recorded NDJSON stream through `RobotClient`s, one websocket per robot, keeping the stamps' timing.

At `rate` r a message is sent (stamp − first stamp) / r seconds after the start; `rate` None sends as fast as
the acknowledgements allow (each robot's window full). `robot` keeps only that robot's messages (a filter:
renaming would merge two robots' seq numbers, and the service would take one robot's messages for the other's
resends). A dropped connection is resumed by the clients: what was not acknowledged is resent, and what had
already been stored is acknowledged as a duplicate, so every message is stored exactly once.

>>> lines, unreadable = read_stream(Path("out/stream.ndjson"))          # doctest: +SKIP
>>> totals = asyncio.run(Replay("http://127.0.0.1:8000", "sim-0", rate=None).run(lines))  # doctest: +SKIP
>>> totals.acked == len(lines)                                          # doctest: +SKIP
True
"""

from __future__ import annotations

import asyncio
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

from vimantic.client.backoff import Backoff
from vimantic.client.errors import ClientError, MessageRejected
from vimantic.client.protocol import Ack
from vimantic.client.robot import RobotClient


class Clock(Protocol):
    """Where the replay reads time and waits (a fake one in tests)."""

    def now(self) -> float: ...

    async def sleep_until(self, when: float) -> None: ...


class MonotonicClock:
    """The real clock: `time.monotonic` and `asyncio.sleep`."""

    def now(self) -> float:
        return time.monotonic()

    async def sleep_until(self, when: float) -> None:
        delay = when - time.monotonic()
        if delay > 0:
            await asyncio.sleep(delay)


@dataclass(frozen=True)
class StreamLine:
    """One message of a stream: its line number, robot, stamp (None when unreadable), detections and text."""

    number: int
    robot: str
    stamp: float | None
    detections: int
    text: str


def read_stream(path: Path) -> tuple[list[StreamLine], list[tuple[int, str]]]:
    """The messages of an NDJSON file, and the (line number, why) of lines that are not JSON objects with a robot.

    Only what replay needs is read here (robot, stamp); the service validates the rest.

    Raises:
        OSError: the file cannot be read.
    """
    lines: list[StreamLine] = []
    unreadable: list[tuple[int, str]] = []
    with path.open("r", encoding="utf-8", errors="replace") as stream:
        for number, raw in enumerate(stream, start=1):
            text = raw.strip()
            if not text:
                continue
            try:
                data = json.loads(text)
            except (ValueError, RecursionError) as error:
                unreadable.append((number, f"not JSON: {error}"))
                continue
            if not isinstance(data, dict) or not isinstance(data.get("robot"), str) or not data["robot"]:
                unreadable.append((number, "expected a v1 message: a JSON object with a 'robot' name"))
                continue
            stamp = data.get("stamp")
            stamp = float(stamp) if isinstance(stamp, int | float) and not isinstance(stamp, bool) else None
            detections = data.get("detections")
            lines.append(StreamLine(number, data["robot"], stamp, len(detections) if isinstance(detections, list) else 0, text))
    return lines, unreadable


@dataclass
class ReplayTotals:
    """What a replay did; `errors` holds (line number, the service's error) of refused messages."""

    messages: int = 0
    sent: int = 0
    acked: int = 0
    duplicates: int = 0
    detections: int = 0
    errors: list[tuple[int, str]] = field(default_factory=list)
    reconnects: int = 0
    resent: int = 0
    seconds: float = 0.0

    @property
    def answered(self) -> int:
        return self.acked + len(self.errors)

    @property
    def unacknowledged(self) -> int:
        return self.sent - self.answered

    @property
    def rate(self) -> float:
        """Messages acknowledged per second."""
        return self.acked / self.seconds if self.seconds > 0 else 0.0


class Replay:
    """Streams messages to a map, one `RobotClient` per robot, paced by their stamps.

    Args:
        server: the service's base URL; map_id: the map to feed; token: its bearer token if any.
        rate: the speed-up of the stamps' timing (1.0 real time, 2.0 twice as fast), None as fast as acks allow.
        robot: replay only this robot's messages.
        clock: where time is read and waited for (a fake in tests).
        on_answer: called after each acknowledgement or refusal (a progress bar).
    """

    def __init__(
        self,
        server: str,
        map_id: str,
        *,
        token: str | None = None,
        rate: float | None = 1.0,
        robot: str | None = None,
        clock: Clock | None = None,
        window: int = 32,
        backoff: Backoff = Backoff(),
        give_up_after: float | None = 60.0,
        on_answer: Callable[[ReplayTotals], None] | None = None,
    ) -> None:
        if rate is not None and rate <= 0:
            raise ValueError(f"rate must be positive (or None: as fast as possible), got {rate}")
        self.server, self.map_id, self.token = server, map_id, token
        self.rate, self.robot = rate, robot
        self.clock: Clock = clock or MonotonicClock()
        self.window, self.backoff, self.give_up_after = window, backoff, give_up_after
        self.on_answer = on_answer
        self.totals = ReplayTotals()
        """Updated while the replay runs, so a caller can report what was done when it fails."""
        self.clients: dict[str, RobotClient] = {}

    def select(self, lines: Sequence[StreamLine]) -> list[StreamLine]:
        """The lines this replay sends (all, or the one robot's)."""
        return [line for line in lines if self.robot is None or line.robot == self.robot]

    async def run(self, lines: Sequence[StreamLine]) -> ReplayTotals:
        """Send `select(lines)` in order and wait for every answer.

        Raises:
            Refused: the service refused a connection for good (unknown map, bad token).
            ConnectionLost: a robot's connection could not be re-established within `give_up_after`.
        """
        chosen = self.select(lines)
        totals = self.totals
        totals.messages = len(chosen)
        started = self.clock.now()
        first = next((line.stamp for line in chosen if line.stamp is not None), None)
        try:
            for line in chosen:
                if self.rate is not None and first is not None and line.stamp is not None:
                    await self.clock.sleep_until(started + (line.stamp - first) / self.rate)
                client = await self._client(line.robot)
                future = await client.submit(line.text)
                totals.sent += 1
                future.add_done_callback(lambda f, line=line: self._answered(line, f))
            for client in self.clients.values():
                await client.flush()
        finally:
            totals.seconds = max(self.clock.now() - started, 0.0)
            await self._close()
        return totals

    async def _client(self, robot: str) -> RobotClient:
        client = self.clients.get(robot)
        if client is None:
            client = RobotClient(
                self.server, self.map_id, robot, token=self.token, window=self.window, backoff=self.backoff, give_up_after=self.give_up_after
            )
            self.clients[robot] = client
            await client.connect()
        return client

    def _answered(self, line: StreamLine, future: asyncio.Future[Ack]) -> None:
        totals = self.totals
        if future.cancelled():
            return
        error = future.exception()
        if isinstance(error, MessageRejected):
            totals.errors.append((line.number, error.error))
        elif error is None:
            ack = future.result()
            totals.acked += 1
            totals.duplicates += ack.duplicate
            totals.detections += line.detections
        else:
            return  # the connection was lost for good: counted as unacknowledged
        if self.on_answer is not None:
            self.on_answer(totals)

    async def _close(self) -> None:
        for client in self.clients.values():
            try:
                await client.close(flush=False)
            except ClientError:
                pass
            self.totals.reconnects += client.stats.reconnects
            self.totals.resent += client.stats.resent
