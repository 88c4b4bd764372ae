"""One rosbridge connection with one robot of one map, on either side of the websocket.

As the server (`WS /rosbridge`), vimantic answers a robot's operations: it reads what the robot publishes on
`/ViMantic/Detections`, `/ViMantic/SemanticObjects`, `/tf` and `/tf_static`, publishes room scores, objects in
rooms and navigation goals on the topics the robot subscribes to, answers rosapi calls, and reports a bad frame
with a `status` error op, changing nothing. As the client (client mode, `POST /maps/{map}/robots`), it
subscribes to those topics on the robot's rosbridge and advertises its own, then the same reading and
publishing follow; problems are recorded on the robot's link (a rosbridge server takes no `status` ops).

Writes are queued in the order the frames came (the single writer keeps that order) without waiting for each
commit, up to `max_in_flight` not yet committed; then reading waits, so a robot that floods fills its own socket.
A refused write gets its status error when the writer refuses it. A `call_service` is answered once every write
before it is committed, so a client can use it as a barrier. What is sent goes through an outbox drained by one
task; past `outbox_limit` frames waiting for a slow robot, topic messages are dropped (counted in `dropped`),
never goals.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import logging
import time
from collections.abc import Awaitable, Callable
from typing import TYPE_CHECKING, Any, Literal

from ingest.pipeline import BatchRejected
from ingest.ros import RosMessageError, SequenceNumbers, TFMessage, detections_of, parse, uses_ros2_time
from ingest.rostf import TfLocalizer
from kb.errors import Conflict, InvalidInput, NotFound, VimanticError
from kb.iris import validate_name
from vimantic.fleet import RobotLink
from vimantic.rosbridge import protocol, rosapi
from vimantic.rosbridge.protocol import ProtocolError, field, op_id
from vimantic.rosbridge.semantic import header, pose_stamped
from vimantic.rosbridge.topics import (
    DETECTIONS,
    GOAL,
    INBOUND,
    KIND,
    OBJECTS_IN_ROOM,
    OUTBOUND,
    ROOM_SCORES,
    SEMANTIC_OBJECTS,
    TF,
    TF_STATIC,
    topic_name,
    type_name,
)
from vimantic.service import Service

if TYPE_CHECKING:
    from vimantic.rosbridge.hub import RosbridgeHub

log = logging.getLogger(__name__)

Role = Literal["server", "client"]
Send = Callable[[str], Awaitable[None]]

GOAL_TIMEOUT = 10.0
"""Seconds a goal may wait in the outbox for a slow connection before the dispatch fails."""


class Session:
    """One robot's rosbridge connection; use it as `async with session:` around the frames it receives."""

    def __init__(
        self,
        service: Service,
        hub: RosbridgeHub,
        map_id: str,
        *,
        role: Role,
        send: Send,
        robot: str | None = None,
        frame: str | None = None,
        url: str | None = None,
        max_frame_bytes: int = 8 * 1024 * 1024,
        outbox_limit: int = 256,
        max_in_flight: int = 32,
    ) -> None:
        self.service, self.hub, self.map_id, self.role = service, hub, map_id, role
        self.transport: Literal["rosbridge-server", "rosbridge-client"] = "rosbridge-server" if role == "server" else "rosbridge-client"
        self.url = url
        self.max_frame_bytes, self.outbox_limit = max_frame_bytes, outbox_limit
        self.localizer = TfLocalizer(frame=frame)
        self.seqs = SequenceNumbers(started=time.time())
        self.subscriptions: dict[str, set[str | None]] = {}
        """Server role: topic -> the ids of the robot's subscriptions to it."""
        self.advertised: dict[str, str] = {}
        """Server role: topic -> type the robot advertised."""
        self.level = "error"
        self.ros2 = False
        """Whether the robot writes ROS 2 stamps; headers sent to it then use ROS 2's spelling."""
        self.link: RobotLink | None = None
        self.dropped = 0
        self.closed = False
        self._broken = False
        """A send failed: the socket is gone (the reader will see it close)."""
        self._send = send
        self._robot = robot
        self._outbox: asyncio.Queue[tuple[str, asyncio.Future[None] | None]] = asyncio.Queue()
        self._waiting = 0
        self._sender: asyncio.Task[None] | None = None
        self._header_seq = itertools.count(1)
        self._writes: set[asyncio.Future[Any]] = set()
        self._slots = asyncio.Semaphore(max_in_flight)

    @property
    def robot(self) -> str | None:
        return self.localizer.robot

    # ---------------------------------------------------------------- lifecycle
    async def open(self) -> None:
        """Start sending, join the hub, and (client role) subscribe and advertise on the robot's rosbridge."""
        self._sender = asyncio.create_task(self._drain(), name=f"rosbridge-send-{self.map_id}")
        self.hub.attach(self)
        if self._robot is not None:
            self._name(self._robot)
        if self.role == "client":
            self._start_client()

    async def __aenter__(self) -> Session:
        await self.open()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.close()

    async def close(self, error: str | None = None) -> None:
        """Leave the hub and the fleet (unless a newer connection took the robot's link) and stop sending."""
        if self.closed:
            return
        self.closed = True
        self.hub.detach(self)
        link = self.link
        if link is not None and self.robot is not None and link.send_goal == self.send_goal:
            self.service.fleet.disconnect(self.map_id, self.robot, error)
        if self._sender is not None:
            self._sender.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._sender
        while not self._outbox.empty():
            _, done = self._outbox.get_nowait()
            if done is not None and not done.done():
                done.set_exception(Conflict(f"robot {self.robot!r} disconnected before the goal was sent"))

    def _name(self, robot: str) -> None:
        """Give the connection its robot (named by the URL, or learned from tf) and register it in the fleet."""
        try:
            validate_name("robot name", robot)
        except InvalidInput as error:
            self.localizer.robot = None
            raise InvalidInput(f"{error} (from the tf frames or ?robot=)") from error
        self.localizer.robot = robot
        self.link = self.service.fleet.connect(self.map_id, robot, self.transport, send_goal=self.send_goal, url=self.url)

    def _start_client(self) -> None:
        """Client role: subscribe to the robot's topics and advertise vimantic's, as the original server did."""
        for topic in (DETECTIONS, SEMANTIC_OBJECTS, TF, TF_STATIC):
            self._offer(protocol.subscribe(topic.name, topic.type, f"subscribe:{topic.name}:vimantic"), droppable=False)
        for topic in OUTBOUND.values():
            self._offer(protocol.advertise(topic.name, topic.type, f"advertise:{topic.name}:vimantic"), droppable=False)
        self.hub.send_current(self, ROOM_SCORES.name)
        self.hub.send_current(self, OBJECTS_IN_ROOM.name)

    # ---------------------------------------------------------------- receiving
    async def receive(self, text: str) -> None:
        """Carry out one frame; a bad one gets a status error (server role) and changes nothing."""
        op: dict[str, Any] | None = None
        try:
            op = protocol.decode(text, self.max_frame_bytes)
            handler = self._handlers().get(op["op"])
            if handler is None:
                raise ProtocolError(f"unknown op {op['op']!r}; vimantic carries out {', '.join(sorted(self._handlers()))}", op_id(op))
            await handler(op)
        except ProtocolError as error:
            self._fail(str(error), error.op_id)
        except VimanticError as error:
            text = str(error)
            if op is not None and not text.startswith(f"{op['op']}:"):
                text = f"{op['op']}: {text}"
            self._fail(text, None if op is None else op_id(op))
        except Exception:  # one robot's frame must not end the connection; the log has the trace
            log.exception("rosbridge frame of robot %r on map %r failed", self.robot, self.map_id)
            self._fail("internal error; see the service log", None if op is None else op_id(op))

    def receive_binary(self) -> None:
        self._fail("binary frames (CBOR, BSON) are not supported; send rosbridge operations as JSON text", None)

    def _handlers(self) -> dict[str, Callable[[dict[str, Any]], Awaitable[None]]]:
        if self.role == "client":
            return {"publish": self._publish, "status": self._robot_status, "service_response": self._ignore}
        return {
            "advertise": self._advertise,
            "unadvertise": self._unadvertise,
            "publish": self._publish,
            "subscribe": self._subscribe,
            "unsubscribe": self._unsubscribe,
            "call_service": self._call_service,
            "set_level": self._set_level,
        }

    async def _publish(self, op: dict[str, Any]) -> None:
        topic = topic_name(field(op, "topic", str))
        msg = field(op, "msg", dict)
        kind = KIND.get(topic)
        if kind is None:
            if topic in OUTBOUND:
                raise ProtocolError(f"publish: vimantic publishes {topic}; robots subscribe to it", op_id(op))
            self._status("warning", f"publish: vimantic does not read {topic}; it reads {', '.join(INBOUND)}", op_id(op))
            return
        received = time.time()
        self.ros2 = self.ros2 or uses_ros2_time(msg)
        if kind == "tf":
            tf = parse(TFMessage, msg)
            self.localizer.accept(tf)
            if self.link is None and self.robot is not None:
                self._name(self.robot)
            if self.link is None:
                return  # no robot named yet: the transforms are kept for when one is
            localization = self.localizer.localization(tf, seqs=self.seqs, received=received)
            if localization is None:
                self.link.record_message()  # kept in the tf tree; no pose to write this time
            else:
                await self._ingest(localization, op_id(op))
            return
        if self.robot is None or self.link is None:
            raise RosMessageError(f"publish: whose detections are these? connect with ?robot=NAME or publish {TF.name} first")
        message = detections_of(kind, msg, robot=self.robot, seqs=self.seqs, received=received, tf=self.localizer.tree)
        await self._ingest(message, op_id(op))

    async def _ingest(self, message: Any, op_ref: str | None) -> None:
        """Queue the write and go on reading; past `max_in_flight` writes not yet committed, wait for one."""
        await self._slots.acquire()
        write = asyncio.wrap_future(self.service.ingestion.ingest(self.map_id, [(0, message)]))
        self._writes.add(write)
        write.add_done_callback(lambda done: self._written(done, op_ref))

    def _written(self, write: asyncio.Future[Any], op_ref: str | None) -> None:
        self._writes.discard(write)
        self._slots.release()
        if write.cancelled():
            return
        error = write.exception()
        if error is None:
            if self.link is not None:
                self.link.record_message()
        elif isinstance(error, BatchRejected):
            self._fail(f"publish: {error.rejected[0].error}; nothing was stored", op_ref)
        elif isinstance(error, VimanticError):
            self._fail(f"publish: {error}", op_ref)
        else:
            log.error("writing a message of robot %r to map %r failed", self.robot, self.map_id, exc_info=error)
            self._fail("publish: internal error; see the service log", op_ref)

    async def settle(self) -> None:
        """Wait until every write queued so far is committed (or refused)."""
        if self._writes:
            await asyncio.wait(set(self._writes))

    async def _subscribe(self, op: dict[str, Any]) -> None:
        topic = topic_name(field(op, "topic", str))
        msg_type = field(op, "type", str, required=False)
        self._check_type("subscribe", topic, msg_type, op)
        self.subscriptions.setdefault(topic, set()).add(op_id(op))
        if topic in (ROOM_SCORES.name, OBJECTS_IN_ROOM.name):
            self.hub.send_current(self, topic)
        elif topic not in OUTBOUND:
            self._status("warning", f"subscribe: vimantic publishes {', '.join(OUTBOUND)}; nothing will arrive on {topic}", op_id(op))

    async def _unsubscribe(self, op: dict[str, Any]) -> None:
        topic = topic_name(field(op, "topic", str))
        ids = self.subscriptions.get(topic, set())
        if op_id(op) is not None and len(ids) > 1:
            ids.discard(op_id(op))
        else:
            self.subscriptions.pop(topic, None)

    async def _advertise(self, op: dict[str, Any]) -> None:
        topic = topic_name(field(op, "topic", str))
        msg_type = field(op, "type", str)
        if topic in OUTBOUND:
            raise ProtocolError(f"advertise: vimantic publishes {topic}; robots subscribe to it", op_id(op))
        self._check_type("advertise", topic, msg_type, op)
        self.advertised[topic] = type_name(msg_type)
        if topic not in INBOUND:
            self._status("warning", f"advertise: vimantic does not read {topic}; it reads {', '.join(INBOUND)}", op_id(op))

    async def _unadvertise(self, op: dict[str, Any]) -> None:
        self.advertised.pop(topic_name(field(op, "topic", str)), None)

    def _check_type(self, verb: str, topic: str, msg_type: str | None, op: dict[str, Any]) -> None:
        known = INBOUND.get(topic) or OUTBOUND.get(topic)
        if known is not None and msg_type and type_name(msg_type) != known.type:
            raise ProtocolError(f"{verb}: {topic} carries {known.type}; got type {msg_type!r}", op_id(op))

    async def _call_service(self, op: dict[str, Any]) -> None:
        service = field(op, "service", str)
        await self.settle()  # answered in order: what was published before the call is stored when it is answered
        args = op.get("args")
        args = args if isinstance(args, dict) else {}
        topics = {t.name: t.type for t in (*INBOUND.values(), *OUTBOUND.values())} | self.advertised
        try:
            values = rosapi.call(service, args, topics, time.time())
        except NotFound as error:
            self._fail(f"call_service: {error}", op_id(op))
            self._offer(protocol.service_response(service, str(error), False, op_id(op)))
            return
        self._offer(protocol.service_response(service, values, True, op_id(op)))

    async def _set_level(self, op: dict[str, Any]) -> None:
        level = field(op, "level", str)
        if level not in protocol.LEVELS:
            raise ProtocolError(f"set_level: expected one of {', '.join(protocol.LEVELS)}; got {level!r}", op_id(op))
        self.level = level

    async def _robot_status(self, op: dict[str, Any]) -> None:
        """Client role: the robot's rosbridge reports a problem with what vimantic sent."""
        level, message = op.get("level"), op.get("msg")
        if level in ("error", "warning") and self.link is not None:
            self.link.record_error(f"the robot's rosbridge says ({level}): {message}")
        log.info("rosbridge of robot %r on map %r: %s %s", self.robot, self.map_id, level, message)

    async def _ignore(self, op: dict[str, Any]) -> None:
        return None

    # ---------------------------------------------------------------- sending
    def wants(self, topic: str) -> bool:
        """Whether the robot is to get messages of `topic` (it subscribed; in the client role, always)."""
        if self.role == "client":
            return topic in OUTBOUND
        return topic in self.subscriptions

    def publish(self, topic: str, body: dict[str, Any], frame_id: str) -> None:
        """Queue a message for the robot, with a fresh header (dropped if the robot reads too slowly)."""
        head = header(time.time(), frame_id, next(self._header_seq), ros2=self.ros2)
        self._offer(protocol.publish(topic, {"header": head, **body}))

    async def send_goal(self, x: float, y: float, yaw: float) -> None:
        """Publish a navigation goal in the map frame on `/move_base_simple/goal` (the fleet's `GoalSender`).

        Raises:
            Conflict: the robot (server role) did not subscribe to the goal topic, or it disconnected.
        """
        if self.closed or self._broken:
            raise Conflict(f"robot {self.robot!r} has disconnected; the goal was not sent")
        if self.role == "server" and GOAL.name not in self.subscriptions:
            raise Conflict(f"robot {self.robot!r} is connected over rosbridge but has not subscribed to {GOAL.name} ({GOAL.type})")
        msg = pose_stamped(x, y, yaw, header(time.time(), "map", next(self._header_seq), ros2=self.ros2))
        done: asyncio.Future[None] = asyncio.get_running_loop().create_future()
        self._outbox.put_nowait((protocol.encode(protocol.publish(GOAL.name, msg)), done))
        try:
            await asyncio.wait_for(asyncio.shield(done), GOAL_TIMEOUT)
        except TimeoutError as error:
            raise Conflict(f"robot {self.robot!r} did not take the goal within {GOAL_TIMEOUT:g} s") from error

    def _fail(self, message: str, op_ref: str | None) -> None:
        if self.link is not None:
            self.link.record_error(message)
        if self.role == "server":
            self._status("error", message, op_ref)
        else:
            log.warning("rosbridge robot %r on map %r: %s", self.robot, self.map_id, message)

    def _status(self, level: str, message: str, op_ref: str | None) -> None:
        if protocol.shows(level, self.level):
            self._offer(protocol.status(level, message, op_ref))

    def _offer(self, op: dict[str, Any], *, droppable: bool = True) -> None:
        if self.closed or self._broken:
            return
        if droppable and self._waiting >= self.outbox_limit:
            self.dropped += 1
            return
        self._waiting += 1
        self._outbox.put_nowait((protocol.encode(op), None))

    async def _drain(self) -> None:
        """Send the outbox in order; a failed send ends the session's sending (the reader sees the close)."""
        while True:
            text, done = await self._outbox.get()
            if done is None:
                self._waiting -= 1
            try:
                await self._send(text)
            except Exception as error:  # noqa: BLE001 - whatever the transport raises once the socket is gone
                if done is not None and not done.done():
                    done.set_exception(Conflict(f"robot {self.robot!r} disconnected before the goal was sent"))
                log.info("rosbridge send to robot %r on map %r failed: %s", self.robot, self.map_id, error)
                self._broken = True
                return
            if done is not None and not done.done():
                done.set_result(None)
