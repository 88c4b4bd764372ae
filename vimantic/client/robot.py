"""`RobotClient`: a robot's connection to `WS /maps/{map}/robots/{robot}` (asyncio, the `websockets` library).

It sends v1 messages, one per frame, and hands back each message's acknowledgement. Every message stays in
memory until the service acknowledges it; when the connection drops, the client reconnects with backoff and
resends them, in order. A message the service already stored is acknowledged as a duplicate, so each one ends
up in the store exactly once.

>>> async def main() -> None:                                            # doctest: +SKIP
...     async with RobotClient("http://127.0.0.1:8000", "anto", "giraff-1") as robot:
...         await robot.send_localization(1, 1607510400.0, x=1.2, y=-0.4, yaw=1.57)
...         ack = await robot.send_detections(2, 1607510400.2, [
...             {"category": "bottle", "score": 0.91, "position": {"x": 0.9, "y": 0.1, "z": 0.7},
...              "size": {"x": 0.08, "y": 0.08, "z": 0.25}}])
...         print(ack)
>>> asyncio.run(main())                                                  # doctest: +SKIP
Ack(seq=2, duplicate=False)
"""

from __future__ import annotations

import asyncio
import inspect
import json
import logging
import time
from collections import deque
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from websockets.asyncio.client import ClientConnection, connect
from websockets.exceptions import ConnectionClosed, InvalidHandshake, InvalidStatus

from vimantic.client.backoff import Backoff
from vimantic.client.errors import ClientError, ConnectionLost, MessageRejected, MessageTooLarge, Refused
from vimantic.client.protocol import Ack, ClientStats, Goal, GoalHandler, Message, encode_message, robot_url

log = logging.getLogger(__name__)

REFUSED_CLOSE_CODES = frozenset({1003, 1007, 1008, 1009, 1010})
"""Close codes after which resending the same thing would fail the same way (4400-4499 too: 4404 no such map)."""


@dataclass
class _Entry:
    text: str
    future: asyncio.Future[Ack]
    sent: bool = False


@dataclass
class _Limits:
    """What the service's hello frame announces (defaults until it arrives)."""

    max_in_flight: int = 64
    max_rate: float | None = None
    burst: int = 1
    max_frame_bytes: int | None = None


class _Pacer:
    """Keeps the client under the service's rate limit, a little below it so jitter never trips it."""

    MARGIN = 0.9

    def __init__(self) -> None:
        self.rate: float | None = None
        self.burst = 1.0
        self.tokens = 1.0
        self.stamp = time.monotonic()

    def configure(self, rate: float | None, burst: int) -> None:
        self.rate = None if rate is None else rate * self.MARGIN
        self.burst = self.tokens = max(1.0, burst * self.MARGIN / 2)
        self.stamp = time.monotonic()

    async def wait(self) -> None:
        if self.rate is None:
            return
        while True:
            now = time.monotonic()
            self.tokens = min(self.burst, self.tokens + (now - self.stamp) * self.rate)
            self.stamp = now
            if self.tokens >= 1.0:
                self.tokens -= 1.0
                return
            await asyncio.sleep((1.0 - self.tokens) / self.rate)


class RobotClient:
    """One robot's websocket to one map of a vimantic service.

    Args:
        server: the service's base URL (`http://host:8000`; `ws://` works too).
        map_id: the map to feed.
        robot: the robot's name; every message must carry it as `robot`.
        token: the bearer token, when the service has one.
        window: the most messages sent and not yet acknowledged (lowered to the service's `max_in_flight`);
            `submit` waits for room beyond that.
        on_goal: called with each `Goal` the service sends (a plain function or a coroutine function).
        backoff: delays between reconnection attempts.
        give_up_after: seconds of failing to reconnect after which pending messages fail with `ConnectionLost`
            (None: never give up).

    Use it as an async context manager (connects, and on a clean exit waits until everything is acknowledged),
    or call `connect()` and `close()`.
    """

    def __init__(
        self,
        server: str,
        map_id: str,
        robot: str,
        *,
        token: str | None = None,
        window: int = 32,
        on_goal: GoalHandler | None = None,
        backoff: Backoff = Backoff(),
        give_up_after: float | None = 60.0,
        open_timeout: float = 10.0,
    ) -> None:
        if window < 1:
            raise ValueError(f"window must be at least 1, got {window}")
        self.url = robot_url(server, map_id, robot)
        self.map_id, self.robot = map_id, robot
        self.stats = ClientStats()
        self._headers = {"Authorization": f"Bearer {token}"} if token else {}
        self._window = window
        self._on_goal = on_goal
        self._backoff = backoff
        self._give_up_after = give_up_after
        self._open_timeout = open_timeout
        self._limits = _Limits()
        self._pacer = _Pacer()
        self._unacked: deque[_Entry] = deque()
        self._ws: ClientConnection | None = None
        self._send_lock = asyncio.Lock()
        self._changed = asyncio.Condition()
        self._connected = False
        self._failure: ClientError | None = None
        self._closing = False
        self._runner: asyncio.Task[None] | None = None
        self._goal_tasks: set[asyncio.Task[None]] = set()

    # ------------------------------------------------------------------ lifecycle
    async def connect(self) -> None:
        """Connect (retrying with backoff up to `give_up_after`) and wait for the service's hello.

        Raises:
            Refused: the service refused for good (unknown map 4404, bad token 401, policy 1008).
            ConnectionLost: it could not be reached in time.
        """
        self._ensure_running()
        async with self._changed:
            await self._changed.wait_for(lambda: self._connected or self._failure is not None)
        if self._failure is not None:
            raise self._failure

    async def close(self, *, flush: bool = True) -> None:
        """Wait until every message is answered (unless `flush` is False), then close the connection."""
        try:
            if flush and self._failure is None:
                await self.flush()
        finally:
            self._closing = True
            ws = self._ws
            if ws is not None:
                await ws.close()
            if self._runner is not None:
                self._runner.cancel()
                await asyncio.gather(self._runner, return_exceptions=True)
            self._fail_pending(ConnectionLost("the client was closed before these messages were acknowledged"))

    async def __aenter__(self) -> RobotClient:
        await self.connect()
        return self

    async def __aexit__(self, kind: object, *rest: object) -> None:
        await self.close(flush=kind is None)

    @property
    def connected(self) -> bool:
        return self._connected

    @property
    def unacknowledged(self) -> int:
        """Messages sent (or queued to send) that the service has not answered yet."""
        return len(self._unacked)

    # ------------------------------------------------------------------ sending
    async def submit(self, message: Message) -> asyncio.Future[Ack]:
        """Queue a message and return at once with a future of its `Ack` (waits only while the window is full).

        The future fails with `MessageRejected` when the service refuses the message, with `ConnectionLost`
        or `Refused` when the connection is gone for good. Raises `MessageTooLarge` (nothing sent) for a message
        over the service's frame limit and ValueError for one JSON cannot carry.
        """
        text = encode_message(message)
        limit = self._limits.max_frame_bytes
        if limit is not None and len(text) * 4 > limit and len(text.encode()) > limit:
            raise MessageTooLarge(f"the message is {len(text.encode())} bytes, over the service's limit of {limit} bytes")
        async with self._changed:
            await self._changed.wait_for(lambda: self._failure is not None or len(self._unacked) < self._current_window())
        if self._failure is not None:
            raise self._failure
        self._ensure_running()
        await self._pacer.wait()
        entry = _Entry(text, asyncio.get_running_loop().create_future())
        async with self._send_lock:
            self._unacked.append(entry)
            self.stats.sent += 1
            if self._ws is not None:
                await self._write(self._ws, entry)
        return entry.future

    async def send(self, message: Message) -> Ack:
        """Send a message and return once the service has stored it.

        Raises:
            MessageRejected: the service refused it (the error says why); nothing of it was stored.
            ConnectionLost, Refused: the connection is gone for good.
        """
        return await (await self.submit(message))

    async def send_detections(
        self,
        seq: int,
        stamp: float,
        detections: Sequence[Mapping[str, Any]],
        *,
        robot_pose: Mapping[str, float] | None = None,
        frame: str = "robot",
        camera: Mapping[str, float] | None = None,
    ) -> Ack:
        """Send one camera frame's detections (v1 `detections` message) and wait for its acknowledgement."""
        message: dict[str, Any] = {"type": "detections", "robot": self.robot, "seq": seq, "stamp": stamp, "frame": frame,
                                   "detections": list(detections)}
        if robot_pose is not None:
            message["robot_pose"] = dict(robot_pose)
        if camera is not None:
            message["camera"] = dict(camera)
        return await self.send(message)

    async def send_localization(self, seq: int, stamp: float, *, x: float, y: float, yaw: float = 0.0, z: float = 0.0) -> Ack:
        """Send where the robot is (v1 `localization` message) and wait for its acknowledgement."""
        pose = {"x": x, "y": y, "z": z, "yaw": yaw}
        return await self.send({"type": "localization", "robot": self.robot, "seq": seq, "stamp": stamp, "pose": pose})

    async def flush(self) -> None:
        """Wait until every message sent so far is answered (acknowledged or refused).

        Raises:
            ConnectionLost, Refused: the connection is gone for good (the messages not answered by then failed).
        """
        async with self._changed:
            await self._changed.wait_for(lambda: not self._unacked or self._failure is not None)
        if self._failure is not None:
            raise self._failure

    # ------------------------------------------------------------------ the connection
    def _current_window(self) -> int:
        return max(1, min(self._window, self._limits.max_in_flight))

    async def _write(self, ws: ClientConnection, entry: _Entry) -> None:
        try:
            await ws.send(entry.text)
        except ConnectionClosed:
            return  # still unacknowledged: resent after the reconnect
        if entry.sent:
            self.stats.resent += 1
        entry.sent = True
        self.stats.frames += 1

    def _ensure_running(self) -> None:
        if self._runner is None:
            self._runner = asyncio.create_task(self._run(), name=f"vimantic-robot-{self.robot}")

    async def _run(self) -> None:
        delays = self._backoff.delays()
        failing_since: float | None = None
        while not self._closing:
            try:
                ws = await connect(self.url, additional_headers=self._headers, open_timeout=self._open_timeout)
            except InvalidStatus as error:
                status = error.response.status_code
                body = error.response.body.decode(errors="replace") if error.response.body else ""
                if status in (401, 403, 404):
                    await self._fail(Refused(f"{self.url} refused the connection: HTTP {status} {_error_of(body)}".rstrip(), status))
                    return
                failing_since = await self._retry(delays, failing_since, f"HTTP {status}")
            except (OSError, TimeoutError, InvalidHandshake) as error:
                failing_since = await self._retry(delays, failing_since, str(error) or type(error).__name__)
            else:
                try:
                    await self._serve(ws)
                except ConnectionClosed:
                    pass
                finally:
                    await self._set_connected(None)
                if self._closing:
                    return
                code, reason = ws.close_code, ws.close_reason or ""
                if code is not None and (code in REFUSED_CLOSE_CODES or 4400 <= code < 4500):
                    await self._fail(Refused(f"{self.url} closed the connection: {code} {reason}".rstrip(), code))
                    return
                log.info("robot %s: connection closed (%s %s); reconnecting", self.robot, code, reason)
                delays, failing_since = self._backoff.delays(), time.monotonic()
            if failing_since is None:
                return  # gave up

    async def _retry(self, delays: Iterator[float], failing_since: float | None, why: str) -> float | None:
        """Sleep before the next attempt; None once `give_up_after` has passed (pending messages then fail)."""
        now = time.monotonic()
        since = now if failing_since is None else failing_since
        if self._give_up_after is not None and now - since >= self._give_up_after:
            await self._fail(ConnectionLost(f"cannot reach {self.url} for {now - since:.0f} s (last: {why}); giving up"))
            return None
        await asyncio.sleep(next(delays))
        return since

    async def _serve(self, ws: ClientConnection) -> None:
        hello = json.loads(await ws.recv())
        if isinstance(hello, dict) and hello.get("type") == "hello":
            self._limits = _Limits(
                max_in_flight=int(hello.get("max_in_flight", 64)),
                max_rate=hello.get("max_rate"),
                burst=int(hello.get("burst", 1)),
                max_frame_bytes=hello.get("max_frame_bytes"),
            )
            self._pacer.configure(self._limits.max_rate, self._limits.burst)
        else:
            await self._answer(hello)
        async with self._send_lock:
            self.stats.connects += 1
            for entry in list(self._unacked):  # resend, in order, what the last connection left unanswered
                await self._write(ws, entry)
            self._ws = ws
        await self._set_connected(ws)
        async for raw in ws:
            try:
                frame = json.loads(raw)
            except ValueError:
                log.warning("robot %s: the service sent a frame that is not JSON: %.80r", self.robot, raw)
                continue
            if isinstance(frame, dict):
                await self._answer(frame)

    async def _answer(self, frame: dict[str, Any]) -> None:
        if frame.get("type") == "goal":
            self._goal(frame)
            return
        if "ack" not in frame and "error" not in frame:
            return  # a frame type this client does not know: newer services may send more
        if not self._unacked:
            log.warning("robot %s: an answer with nothing outstanding: %.80r", self.robot, frame)
            return
        entry = self._unacked.popleft()
        if "ack" in frame:
            duplicate = bool(frame.get("duplicate", False))
            self.stats.acked += 1
            self.stats.duplicates += duplicate
            if not entry.future.done():
                entry.future.set_result(Ack(int(frame["ack"]), duplicate))
        else:
            self.stats.errors += 1
            if not entry.future.done():
                entry.future.set_exception(MessageRejected(str(frame["error"]), frame.get("seq")))
        async with self._changed:
            self._changed.notify_all()

    def _goal(self, frame: dict[str, Any]) -> None:
        if self._on_goal is None:
            return
        pose = frame.get("pose") or {}
        try:
            goal = Goal(float(pose["x"]), float(pose["y"]), float(pose.get("yaw", 0.0)), str(frame.get("frame", "map")))
        except (KeyError, TypeError, ValueError):
            log.warning("robot %s: a goal frame without a readable pose: %.80r", self.robot, frame)
            return
        result = self._on_goal(goal)
        if inspect.isawaitable(result):
            task = asyncio.ensure_future(result)
            self._goal_tasks.add(task)
            task.add_done_callback(self._goal_tasks.discard)

    # ------------------------------------------------------------------ state
    async def _set_connected(self, ws: ClientConnection | None) -> None:
        if ws is None:
            async with self._send_lock:
                self._ws = None
        async with self._changed:
            self._connected = ws is not None
            self._changed.notify_all()

    async def _fail(self, error: ClientError) -> None:
        async with self._changed:
            self._failure = error
            self._fail_pending(error)
            self._changed.notify_all()

    def _fail_pending(self, error: ClientError) -> None:
        while self._unacked:
            entry = self._unacked.popleft()
            if not entry.future.done():
                entry.future.set_exception(error)
                entry.future.exception()  # retrieved: a caller that dropped the future gets no "never retrieved" log


def _error_of(body: str) -> str:
    """The `error` of a JSON error body, else the body itself (shortened)."""
    try:
        data = json.loads(body)
    except ValueError:
        return body[:200]
    return str(data.get("error", body))[:200] if isinstance(data, dict) else body[:200]
