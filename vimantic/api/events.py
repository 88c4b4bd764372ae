"""The live feed of a map's changes for the web page: `WS /maps/{map}/events`.

Each committed change of the map reaches every connected client as one JSON text frame:

    {"type": "change", "kinds": ["ingest"], "objects": [ObjectOut, ...], "removed": [7],
     "robots": ["r1"], "detections": 12, "reload": false}

`objects` are the created or changed objects as they are now, shown or not (`ObjectOut.shown` says whether
the map shows it: existence above the threshold by default, γ detections in paper mode), `removed` the numbers
of objects that no longer exist, `robots` the names of robots whose pose changed. `kinds` are `ingest`,
`object-removed`, `layout`, `settings`, `map-created`, `map-deleted` and `rewritten` (the map's graph was
written directly: a SPARQL update, the graph store, an import). On `layout`, `map-created`, `map-deleted` and
`rewritten` the page reloads the map; on `settings` it re-reads the settings and the objects (which show
depends on the thresholds). A client that reads slower than changes arrive gets them merged into one frame;
past `MAX_PENDING_OBJECTS` changed objects, or after a `rewritten` change (which names no objects), the ids are
dropped and `reload` is true (fetch `GET /maps/{map}/objects` again). Nothing is kept for a client beyond that,
so a slow one costs bounded memory.
On opening the server sends `{"type": "hello", "map": ...}` (from then on no change is missed). An unknown map
gets `{"type": "error", "error": ...}` and the close code 4404, an invalid map id 1008, a client past
`MAX_CLIENTS` 1013. What the client sends is ignored.

A websocket rather than server-sent events because uvicorn closes websockets when it shuts down (code 1012),
while it waits for a streaming HTTP response to end by itself.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass, field
from typing import Any

from fastapi import APIRouter, FastAPI, WebSocket
from starlette.concurrency import run_in_threadpool
from starlette.websockets import WebSocketDisconnect

from ingest.events import ChangeEvent, ChangeFeed
from kb import maps as kb_maps
from kb.errors import InvalidInput
from kb.iris import MapIris, validate_map_id
from queries.object_details import find_object_view
from vimantic.api.models import ObjectOut
from vimantic.service import Service

log = logging.getLogger(__name__)
router = APIRouter(tags=["web"])

MAX_PENDING_OBJECTS = 500
"""Past this many changed objects not yet sent to a client, it is told to reload them all instead."""
MAX_CLIENTS = 256
"""Connected pages at most, over all maps; one more is refused with 1013 (try again later)."""
CLOSE_TRY_LATER = 1013
CLOSE_UNKNOWN_MAP = 4404
CLOSE_BAD_MAP_ID = 1008
"""Close codes as `WS /maps/{map}/robots/{robot}` uses them: 4404 no such map, 1008 an invalid map id."""


@dataclass
class Pending:
    """The changes of one map a client has not been sent yet, merged."""

    kinds: list[str] = field(default_factory=list)
    objects: set[int] = field(default_factory=set)
    robots: set[str] = field(default_factory=set)
    detections: int = 0
    reload: bool = False

    def add(self, event: ChangeEvent) -> None:
        if event.kind not in self.kinds:
            self.kinds.append(event.kind)
        self.robots |= event.robots
        self.detections += event.detections
        if event.kind == "rewritten":  # any object may have changed, and the event cannot say which
            self.objects.clear()
            self.reload = True
        if not self.reload:
            self.objects |= event.objects
            if len(self.objects) > MAX_PENDING_OBJECTS:
                self.objects.clear()
                self.reload = True


class Subscriber:
    """One connected client of one map: its pending changes and a flag that wakes its sender."""

    def __init__(self, map_id: str) -> None:
        self.map_id = map_id
        self._pending: Pending | None = None
        self._wake = asyncio.Event()
        self.closed = False

    def note(self, event: ChangeEvent) -> None:
        if self._pending is None:
            self._pending = Pending()
        self._pending.add(event)
        self._wake.set()

    def close(self) -> None:
        self.closed = True
        self._wake.set()

    async def next(self) -> Pending | None:
        """The changes since the last call (waiting for one), or None once the feed is closed."""
        await self._wake.wait()
        self._wake.clear()
        if self.closed:
            return None
        pending, self._pending = self._pending, None
        return pending


class LiveFeed:
    """Fans the ingestion's committed changes out to the connected clients, on the event loop.

    It listens to the change feed only while some client is connected; the listener runs in the writer
    thread and only hands the event to the loop (`call_soon_threadsafe`).
    """

    def __init__(self, changes: ChangeFeed, loop: asyncio.AbstractEventLoop) -> None:
        self._changes = changes
        self._loop = loop
        self._subscribers: dict[str, set[Subscriber]] = {}
        self._unsubscribe: Callable[[], None] | None = None

    @property
    def clients(self) -> int:
        return sum(len(s) for s in self._subscribers.values())

    def join(self, map_id: str) -> Subscriber:
        subscriber = Subscriber(map_id)
        self._subscribers.setdefault(map_id, set()).add(subscriber)
        if self._unsubscribe is None:
            self._unsubscribe = self._changes.subscribe(self._heard)
        return subscriber

    def leave(self, subscriber: Subscriber) -> None:
        subscribers = self._subscribers.get(subscriber.map_id)
        if subscribers is not None:
            subscribers.discard(subscriber)
            if not subscribers:
                del self._subscribers[subscriber.map_id]
        if not self._subscribers and self._unsubscribe is not None:
            self._unsubscribe()
            self._unsubscribe = None

    def close(self) -> None:
        for subscribers in list(self._subscribers.values()):
            for subscriber in list(subscribers):
                subscriber.close()
                self.leave(subscriber)

    def _heard(self, event: ChangeEvent) -> None:
        # The writer's committer thread: hand over and return at once.
        with contextlib.suppress(RuntimeError):  # the loop has closed: nobody is listening any more
            self._loop.call_soon_threadsafe(self._deliver, event)

    def _deliver(self, event: ChangeEvent) -> None:
        for subscriber in list(self._subscribers.get(event.map_id, ())):
            subscriber.note(event)


def live_feed(app: FastAPI) -> LiveFeed:
    """The app's feed, made on first use on the running loop (also when the app runs without its lifespan)."""
    feed: LiveFeed | None = getattr(app.state, "live_feed", None)
    if feed is None:
        feed = app.state.live_feed = LiveFeed(app.state.service.ingestion.changes, asyncio.get_running_loop())
    return feed


@contextlib.asynccontextmanager
async def lifespan(app: FastAPI) -> AsyncIterator[None]:
    feed = live_feed(app)
    try:
        yield
    finally:
        feed.close()
        app.state.live_feed = None


def change_message(service: Service, map_id: str, pending: Pending) -> dict[str, Any]:
    """The frame for a client: the changed objects as they are now (read from the store), the removed ids."""
    iris = MapIris.of(map_id)
    objects, removed = [], []
    for number in sorted(pending.objects):
        view = find_object_view(service.kb, service.objects, iris, number)
        if view is None:
            removed.append(number)
        else:
            objects.append(ObjectOut.of(view).model_dump())
    return {
        "type": "change",
        "map": map_id,
        "kinds": pending.kinds,
        "objects": objects,
        "removed": removed,
        "robots": sorted(pending.robots),
        "detections": pending.detections,
        "reload": pending.reload,
    }


@router.websocket("/maps/{map_id}/events")
async def map_events(websocket: WebSocket, map_id: str) -> None:
    """Push the map's changes to the client until it leaves (see the module docstring for the frames)."""
    service: Service = websocket.app.state.service
    feed = live_feed(websocket.app)
    await websocket.accept()
    if feed.clients >= MAX_CLIENTS:
        await websocket.send_json({"type": "error", "error": f"the service already feeds {MAX_CLIENTS} pages; try again later"})
        await websocket.close(CLOSE_TRY_LATER, "too many clients")
        return
    try:
        validate_map_id(map_id)
    except InvalidInput as error:
        await websocket.send_json({"type": "error", "error": str(error)})
        await websocket.close(CLOSE_BAD_MAP_ID, "invalid map id")
        return
    # Join before checking the map exists, so that no change committed in between is missed.
    subscriber = feed.join(map_id)
    receiver = asyncio.create_task(_until_disconnect(websocket))
    try:
        if not await run_in_threadpool(kb_maps.map_exists, service.kb, map_id):
            await websocket.send_json({"type": "error", "error": f"there is no map {map_id!r}"})
            await websocket.close(CLOSE_UNKNOWN_MAP, "no such map")
            return
        await websocket.send_json({"type": "hello", "map": map_id})
        while True:
            waiter = asyncio.create_task(subscriber.next())
            done, _ = await asyncio.wait({receiver, waiter}, return_when=asyncio.FIRST_COMPLETED)
            if waiter not in done:
                waiter.cancel()
                return  # the client left
            pending = waiter.result()
            if pending is None:  # the app is stopping
                await websocket.close(1001)
                return
            await websocket.send_json(await run_in_threadpool(change_message, service, map_id, pending))
    except WebSocketDisconnect:
        return
    finally:
        feed.leave(subscriber)
        receiver.cancel()


async def _until_disconnect(websocket: WebSocket) -> None:
    """Read and ignore what the client sends, until it disconnects."""
    with contextlib.suppress(WebSocketDisconnect, RuntimeError):  # RuntimeError: receiving after the close
        while True:
            message = await websocket.receive()
            if message["type"] == "websocket.disconnect":
                return
