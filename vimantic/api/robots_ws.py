"""`WS /maps/{map}/robots/{robot}`: a robot streams v1 messages, one per text frame, each acknowledged once stored.

The protocol, server side (the client side is `vimantic.client`):

- Handshake: `Authorization: Bearer <token>` (or `?token=` for browsers) when the service has a token; a wrong
  or missing token is refused with HTTP 401 before the websocket opens. An unknown map closes with 4404, an
  invalid map id or robot name with 1008, each with a reason.
- On opening, the server sends `{"type": "hello", "map", "robot", "max_in_flight", "max_rate", "burst",
  "max_frame_bytes"}`: the limits below, so that a client can stay within them.
- Each text frame is one v1 message (`ingest.messages`) whose `robot` is the path's robot. It is answered, in the
  order the frames came, with `{"ack": seq}` once the message is committed (`{"ack": seq, "duplicate": true}`
  when that (robot, seq) was already stored: a resend after a reconnect), or `{"error": "...", "seq": seq}` when
  it was refused (`seq` only when it could be read). Nothing of a refused message is written.
- Goals: `{"type": "goal", "pose": {"x", "y", "yaw"}, "frame": "map"}` frames, sent by `Fleet.send_goal`.
- Limits, per connection (`Settings.ws_*`): at `max_in_flight` unacknowledged messages the server stops reading
  (TCP backpressure: a flooding robot fills its own socket, not the writer's queue); more than `max_rate`
  messages per second beyond a burst of `burst` closes with 1008; a frame over `max_frame_bytes` closes with 1009.
  Acknowledgements of what was already read are sent before such a close. A store failure closes with 1011.
"""

from __future__ import annotations

import asyncio
import json
import logging
import time
from concurrent.futures import Future
from dataclasses import dataclass
from typing import Any

from fastapi import APIRouter, WebSocket
from fastapi.responses import JSONResponse
from pydantic import ValidationError
from starlette.concurrency import run_in_threadpool
from starlette.websockets import WebSocketDisconnect

from ingest.errors import describe
from ingest.messages import MESSAGE_ADAPTER
from ingest.pipeline import BatchReport, BatchRejected
from kb.errors import Conflict, InvalidInput, NotFound, StoreUnavailable, Unauthorized, VimanticError
from kb.iris import validate_map_id, validate_name
from kb.maps import map_exists
from vimantic.api.auth import check_token
from vimantic.config import Settings
from vimantic.fleet import RobotLink
from vimantic.service import Service

log = logging.getLogger(__name__)

router = APIRouter(tags=["robots"])

NO_SUCH_MAP = 4404
"""Close code: the map does not exist (or was deleted while the robot was connected)."""
POLICY = 1008
TOO_BIG = 1009
INTERNAL = 1011
MAX_REASON_BYTES = 123
"""RFC 6455 §5.5: a control frame's payload is at most 125 bytes, two of which hold the close code."""


@dataclass(frozen=True)
class Close:
    code: int
    reason: str


class TokenBucket:
    """At most `rate` events per second on average, `burst` at once (checked, never waited for)."""

    def __init__(self, rate: float, burst: int) -> None:
        self.rate, self.burst = rate, float(burst)
        self.tokens = float(burst)
        self.stamp = time.monotonic()

    def take(self) -> bool:
        now = time.monotonic()
        self.tokens = min(self.burst, self.tokens + (now - self.stamp) * self.rate)
        self.stamp = now
        if self.tokens < 1.0:
            return False
        self.tokens -= 1.0
        return True


def _reason(text: str) -> str:
    """A close reason cut to what a close frame can carry."""
    data = text.encode()
    if len(data) <= MAX_REASON_BYTES:
        return text
    return data[: MAX_REASON_BYTES - 3].decode(errors="ignore") + "..."


def _token_of(websocket: WebSocket) -> str | None:
    """The Authorization header, or a `token` query parameter for browsers (which cannot set headers)."""
    header = websocket.headers.get("authorization")
    if header is None and "token" in websocket.query_params:
        header = f"Bearer {websocket.query_params['token']}"
    return header


@router.websocket("/maps/{map_id}/robots/{robot}")
async def robot_socket(websocket: WebSocket, map_id: str, robot: str) -> None:
    service: Service = websocket.app.state.service
    settings: Settings = websocket.app.state.settings
    try:
        check_token(settings.token, _token_of(websocket))
    except Unauthorized as error:
        await _refuse(websocket, str(error))
        return
    await websocket.accept()
    try:
        validate_map_id(map_id)
        validate_name("robot name", robot)
    except InvalidInput as error:
        await websocket.close(POLICY, _reason(str(error)))
        return
    if not await run_in_threadpool(map_exists, service.kb, map_id):
        await websocket.close(NO_SUCH_MAP, _reason(f"there is no map {map_id!r}; create it with PUT /maps/{map_id}"))
        return
    await RobotSession(websocket, service, settings, map_id, robot).run()


async def _refuse(websocket: WebSocket, message: str) -> None:
    """Refuse the handshake with 401 and a JSON body, or a bare 403 when the server cannot send a body."""
    if "websocket.http.response" in websocket.scope.get("extensions", {}):
        response = JSONResponse({"error": message}, status_code=401, headers={"WWW-Authenticate": "Bearer"})
        await websocket.send_denial_response(response)
    else:
        await websocket.close(POLICY, _reason(message))


@dataclass
class _Pending:
    """One frame's answer to come: a write to await, or an answer known at once (a refusal)."""

    seq: int | None
    write: Future[BatchReport] | None = None
    answer: dict[str, Any] | None = None


_STOP = _Pending(None)


class RobotSession:
    """One robot's connection: a reader that submits writes, and an acknowledger that answers them in order."""

    def __init__(self, websocket: WebSocket, service: Service, settings: Settings, map_id: str, robot: str) -> None:
        self.websocket, self.service, self.settings = websocket, service, settings
        self.map_id, self.robot = map_id, robot
        self.pending: asyncio.Queue[_Pending] = asyncio.Queue()
        self.slots = asyncio.Semaphore(settings.ws_max_in_flight)
        self.bucket = TokenBucket(settings.ws_max_rate, settings.ws_burst)
        self.send_lock = asyncio.Lock()
        self.closing: Close | None = None
        self.link: RobotLink | None = None

    async def run(self) -> None:
        self.link = self.service.fleet.connect(self.map_id, self.robot, "websocket", send_goal=self.send_goal)
        try:
            await self._send(
                {
                    "type": "hello",
                    "map": self.map_id,
                    "robot": self.robot,
                    "max_in_flight": self.settings.ws_max_in_flight,
                    "max_rate": self.settings.ws_max_rate,
                    "burst": self.settings.ws_burst,
                    "max_frame_bytes": self.settings.ws_max_frame_bytes,
                }
            )
            close = await self._serve()
            if close is not None:
                self._leave(close.reason)  # before the close frame: whoever hears of the close sees the link down
                await self.websocket.close(close.code, _reason(close.reason))
        except WebSocketDisconnect:
            pass
        finally:
            self._leave(None)

    def _leave(self, error: str | None) -> None:
        """Mark the robot disconnected, once, unless a newer connection of the same robot has replaced this one."""
        fleet = self.service.fleet
        link = fleet.get(self.map_id, self.robot)
        if link is not None and link.send_goal == self.send_goal:
            fleet.disconnect(self.map_id, self.robot, error)

    async def _serve(self) -> Close | None:
        """Read and answer until the client leaves (None) or the connection must close (why)."""
        reader = asyncio.create_task(self._read())
        acker = asyncio.create_task(self._acknowledge())
        try:
            done, _ = await asyncio.wait({reader, acker}, return_when=asyncio.FIRST_COMPLETED)
            if acker in done:
                reader.cancel()
                await asyncio.gather(reader, return_exceptions=True)
                acker.result()
                return self.closing
            close = reader.result()
            if close is None:
                return None
            self.pending.put_nowait(_STOP)  # answer what was read, then close
            await acker
            return self.closing or close
        finally:
            for task in (reader, acker):
                task.cancel()
            await asyncio.gather(reader, acker, return_exceptions=True)

    async def _read(self) -> Close | None:
        limit = self.settings.ws_max_frame_bytes
        while True:
            await self.slots.acquire()  # at max_in_flight, stop reading: the client's socket fills up
            event = await self.websocket.receive()
            if event["type"] == "websocket.disconnect":
                return None
            if not self.bucket.take():
                return Close(
                    POLICY, f"more than {self.settings.ws_max_rate:g} messages/s (burst {self.settings.ws_burst}); slow down"
                )
            text = event.get("text")
            if text is None:
                self._answer_now(None, "send each v1 message as a JSON text frame, not a binary frame")
                continue
            size = len(text) if len(text) * 4 <= limit else len(text.encode())
            if size > limit:
                return Close(TOO_BIG, f"a frame of {size} bytes is over the limit of {limit} bytes")
            self._accept(text)

    def _accept(self, text: str) -> None:
        try:
            message = MESSAGE_ADAPTER.validate_json(text)
        except ValidationError as error:
            self._answer_now(_seq_of(text), describe(error))
            return
        if message.robot != self.robot:
            self._answer_now(message.seq, f"this connection belongs to robot {self.robot!r}; the message names robot {message.robot!r}")
            return
        write = self.service.ingestion.ingest(self.map_id, [(0, message)])
        self.pending.put_nowait(_Pending(message.seq, write=write))

    def _answer_now(self, seq: int | None, error: str) -> None:
        answer: dict[str, Any] = {"error": error}
        if seq is not None:
            answer["seq"] = seq
        self.pending.put_nowait(_Pending(seq, answer=answer))

    async def _acknowledge(self) -> None:
        """Answer each frame in the order it was read; stop at _STOP or when the connection must close."""
        while True:
            item = await self.pending.get()
            if item is _STOP:
                return
            answer = item.answer if item.write is None else await self._outcome(item)
            assert answer is not None
            if self.link is not None:
                if "error" in answer:
                    self.link.record_error(answer["error"])
                else:
                    self.link.record_message()
            await self._send(answer)
            self.slots.release()
            if self.closing is not None:
                return

    async def _outcome(self, item: _Pending) -> dict[str, Any]:
        assert item.write is not None
        try:
            # A write already committed is answered at once: awaiting a finished future still costs event-loop
            # round trips (wrap_future, shield), and under load the writer resolves many at a time.
            report = item.write.result() if item.write.done() else await _committed(item.write)
        except BatchRejected as error:
            return {"error": f"{error.rejected[0].error}; the message was not stored", "seq": item.seq}
        except NotFound as error:
            self.closing = Close(NO_SUCH_MAP, str(error))
            return {"error": str(error), "seq": item.seq}
        except StoreUnavailable as error:
            self.closing = Close(INTERNAL, "the store is unavailable; reconnect and resend later")
            return {"error": str(error), "seq": item.seq}
        except VimanticError as error:
            return {"error": str(error), "seq": item.seq}
        except Exception:  # noqa: BLE001 - one robot's bad message must not end the service; the log has the trace
            log.exception("ingesting message %s of robot %r into map %r failed", item.seq, self.robot, self.map_id)
            return {"error": "internal error; see the service log", "seq": item.seq}
        if report.duplicates:
            return {"ack": item.seq, "duplicate": True}
        return {"ack": item.seq}

    async def send_goal(self, x: float, y: float, yaw: float) -> None:
        """Send a navigation goal in the map frame (the fleet's `GoalSender` for this connection)."""
        try:
            await self._send({"type": "goal", "pose": {"x": x, "y": y, "yaw": yaw}, "frame": "map"})
        except (WebSocketDisconnect, RuntimeError, OSError) as error:
            raise Conflict(f"robot {self.robot!r} disconnected before the goal could be sent") from error

    async def _send(self, frame: dict[str, Any]) -> None:
        async with self.send_lock:
            await self.websocket.send_text(json.dumps(frame, separators=(",", ":")))


async def _committed(write: Future[BatchReport]) -> BatchReport:
    """The write's report once committed. If this task is cancelled (the robot left), the write still goes on:
    cancelling the waiter must not cancel the job queued in the writer, whose future the service resolves."""
    waiter = asyncio.wrap_future(write)
    waiter.add_done_callback(lambda f: f.cancelled() or f.exception())  # retrieved, also when nobody waits any more
    return await asyncio.shield(waiter)


def _seq_of(text: str) -> int | None:
    """The `seq` of a message that failed validation, when it has a readable one."""
    try:
        data = json.loads(text)
    except (ValueError, RecursionError):
        return None
    seq = data.get("seq") if isinstance(data, dict) else None
    return seq if isinstance(seq, int) and not isinstance(seq, bool) else None
