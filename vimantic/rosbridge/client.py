"""Client mode: vimantic connects out to a robot's rosbridge (`ws://robot:9090`), as the original server did.

Each robot added with `POST /maps/{map}/robots` gets one task that connects, runs a client-role `Session`
(subscribe to the robot's detections and tf, advertise room scores, objects in rooms and goals, then publish
them), and when the connection fails or drops, reconnects after a delay that doubles from `Backoff.initial` up
to `Backoff.maximum` (with jitter), and starts again from `initial` after a connection that opened. It stops
only when the robot is removed (`DELETE /maps/{map}/robots/{name}`) or the service stops. Client-mode robots
are not kept across restarts of the service.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import random
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from urllib.parse import urlsplit

from websockets.asyncio.client import ClientConnection, connect
from websockets.exceptions import ConnectionClosed, WebSocketException

from kb.errors import Conflict, InvalidInput, NotFound
from kb.iris import validate_name
from vimantic.fleet import RobotLink
from vimantic.rosbridge.hub import RosbridgeHub
from vimantic.rosbridge.session import Session
from vimantic.service import Service

log = logging.getLogger(__name__)

MAX_URL = 2048
OPEN_TIMEOUT = 10.0


@dataclass(frozen=True)
class Backoff:
    """Delays between reconnection attempts: exponential, bounded, with ± `jitter` (a fraction) of noise.

    >>> from itertools import islice
    >>> [round(d, 2) for d in islice(Backoff(1.0, 2.0, 5.0, jitter=0.0).delays(), 5)]
    [1.0, 2.0, 4.0, 5.0, 5.0]
    """

    initial: float = 0.25
    factor: float = 2.0
    maximum: float = 30.0
    jitter: float = 0.1

    def delays(self, uniform: Callable[[], float] = random.random) -> Iterator[float]:
        delay = self.initial
        while True:
            yield delay * (1.0 + self.jitter * (2.0 * uniform() - 1.0))
            delay = min(delay * self.factor, self.maximum)


def check_url(url: str) -> str:
    """A robot's rosbridge URL, `ws://host:port` or `wss://...`.

    Raises:
        InvalidInput: another scheme, no host, or too long.
    """
    if len(url) > MAX_URL:
        raise InvalidInput(f"the rosbridge URL is longer than {MAX_URL} characters")
    try:
        parts = urlsplit(url)
        parts.port  # noqa: B018 - raises on a port that is not a number
    except ValueError as error:
        raise InvalidInput(f"not a URL: {url!r} ({error})") from error
    if parts.scheme not in ("ws", "wss") or not parts.hostname:
        raise InvalidInput(f"expected the robot's rosbridge URL as ws://host:port (or wss://); got {url!r}")
    return url


class RobotClient:
    """The outgoing connection to one robot, kept up until `stop`."""

    def __init__(self, service: Service, hub: RosbridgeHub, map_id: str, name: str, url: str, *, backoff: Backoff, max_frame_bytes: int) -> None:
        self.service, self.hub, self.map_id, self.name, self.url = service, hub, map_id, name, url
        self.backoff, self.max_frame_bytes = backoff, max_frame_bytes
        self.attempts = 0
        """Connection attempts so far."""
        self._stop = asyncio.Event()
        self._task: asyncio.Task[None] | None = None

    def start(self) -> None:
        self._task = asyncio.create_task(self._run(), name=f"rosbridge-client-{self.map_id}-{self.name}")

    async def stop(self) -> None:
        self._stop.set()
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task

    async def _run(self) -> None:
        delays = self.backoff.delays()
        while not self._stop.is_set():
            opened, reason = await self._connect_once()
            if self._stop.is_set():
                return
            if opened:
                delays = self.backoff.delays()
            else:
                link = self.service.fleet.get(self.map_id, self.name)
                if link is not None:
                    link.record_error(reason)
            delay = next(delays)
            log.info("robot %r of map %r: %s; reconnecting in %.2f s", self.name, self.map_id, reason, delay)
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self._stop.wait(), delay)

    async def _connect_once(self) -> tuple[bool, str]:
        """One connection, from opening to its end: (whether it opened, why it ended)."""
        self.attempts += 1
        try:
            ws = await connect(self.url, open_timeout=OPEN_TIMEOUT, max_size=self.max_frame_bytes, close_timeout=2)
        except (OSError, TimeoutError, WebSocketException) as error:
            return False, f"cannot connect to {self.url}: {error or type(error).__name__}"
        reason = f"the robot's rosbridge at {self.url} closed the connection"
        session = Session(
            self.service, self.hub, self.map_id, role="client", send=ws.send, robot=self.name, url=self.url, max_frame_bytes=self.max_frame_bytes
        )
        try:
            await session.open()
            await self._read(ws, session)
        except ConnectionClosed as error:
            reason = f"the connection to {self.url} was lost ({error})"
        finally:
            await session.close(None if self._stop.is_set() else reason)
            await ws.close()
        return True, reason

    @staticmethod
    async def _read(ws: ClientConnection, session: Session) -> None:
        async for frame in ws:
            if isinstance(frame, bytes):
                session.receive_binary()
            else:
                await session.receive(frame)


class RosbridgeClients:
    """Every client-mode robot of the service, by (map, name)."""

    def __init__(self, service: Service, hub: RosbridgeHub, *, backoff: Backoff | None = None, max_frame_bytes: int = 8 * 1024 * 1024) -> None:
        self._service, self._hub = service, hub
        self._backoff = backoff or Backoff()
        self._max_frame_bytes = max_frame_bytes
        self._clients: dict[tuple[str, str], RobotClient] = {}

    def get(self, map_id: str, name: str) -> RobotClient | None:
        return self._clients.get((map_id, name))

    async def add(self, map_id: str, name: str, url: str) -> tuple[RobotLink, bool]:
        """Connect to a robot's rosbridge (and keep reconnecting); (its link, whether it is new).

        The same robot and URL again changes nothing; another URL replaces the connection.

        Raises:
            InvalidInput: a bad robot name or URL. Conflict: the robot is connected over another transport.
        """
        validate_name("robot name", name)
        check_url(url)
        fleet = self._service.fleet
        key = (map_id, name)
        existing = self._clients.get(key)
        if existing is not None and existing.url == url:
            link = fleet.get(map_id, name)
            assert link is not None
            return link, False
        link = fleet.get(map_id, name)
        if existing is None and link is not None and link.connected and link.transport != "rosbridge-client":
            raise Conflict(f"robot {name!r} is connected to map {map_id!r} over {link.transport}; it cannot also be a client-mode robot")
        if existing is not None:
            await existing.stop()
        link = fleet.connect(map_id, name, "rosbridge-client", url=url)
        link.connected = False  # until the first connection opens
        client = RobotClient(self._service, self._hub, map_id, name, url, backoff=self._backoff, max_frame_bytes=self._max_frame_bytes)
        self._clients[key] = client
        client.start()
        return link, True

    async def remove(self, map_id: str, name: str) -> None:
        """Disconnect a client-mode robot and stop reconnecting to it.

        Raises:
            NotFound: no client-mode robot of that name on that map.
        """
        client = self._clients.pop((map_id, name), None)
        if client is None:
            raise NotFound(f"map {map_id!r} has no client-mode robot {name!r} (only robots added with POST /maps/{map_id}/robots)")
        await client.stop()
        self._service.fleet.forget(map_id, name)

    async def close(self) -> None:
        clients, self._clients = list(self._clients.values()), {}
        await asyncio.gather(*(client.stop() for client in clients), return_exceptions=True)
