"""Publishing each map's room scores and objects in rooms to its rosbridge sessions after every committed change.

The ingestion's change feed calls `_heard` in the writer's committer thread; it only hands the map id to the event loop
(`call_soon_threadsafe`). There, one refresh per map at a time reads the map's messages (in a worker thread),
compares them with what was last sent, and publishes the rooms that changed to the sessions that want them.
Changes that arrive during a refresh are merged into one more refresh. A session that subscribes gets the
current messages at once, as from a latched topic.

Room scores come from the room reasoning's triples in the inferred graph, which the live reasoning writes in a job
of its own after the change (without a change event of its own): a refresh first waits until the reasoning has
settled (`LiveReasoning.settled`). In case the reasoning writes at
other times, maps with room-score subscribers are also re-read every `poll_interval` seconds; only what changed
is sent.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from ingest.events import ChangeEvent
from kb.changes import ChangeSet
from kb.errors import NotFound, StoreUnavailable
from vimantic.rosbridge.semantic import Snapshot, read_snapshot
from vimantic.rosbridge.topics import OBJECTS_IN_ROOM, ROOM_SCORES
from vimantic.service import Service

if TYPE_CHECKING:
    from vimantic.rosbridge.session import Session

log = logging.getLogger(__name__)

EMPTY_ROOM: dict[str, Any] = {"semanticObjects": []}


def _nothing(changes: ChangeSet) -> None:
    return None


class RosbridgeHub:
    """The rosbridge sessions of every map, and what each map last published."""

    def __init__(self, service: Service, loop: asyncio.AbstractEventLoop, *, poll_interval: float = 2.0) -> None:
        self._service = service
        self._loop = loop
        self._poll_interval = poll_interval
        self._sessions: dict[str, set[Session]] = {}
        self._sent: dict[str, Snapshot] = {}
        self._dirty: set[str] = set()
        self._refreshing: dict[str, asyncio.Task[None]] = {}
        self._unsubscribe: Callable[[], None] | None = None
        self._poller: asyncio.Task[None] | None = None

    def start(self) -> None:
        self._unsubscribe = self._service.ingestion.changes.subscribe(self._heard)
        self._poller = self._loop.create_task(self._poll(), name="rosbridge-poll")

    async def close(self) -> None:
        if self._unsubscribe is not None:
            self._unsubscribe()
            self._unsubscribe = None
        tasks = [t for t in (self._poller, *self._refreshing.values()) if t is not None]
        for task in tasks:
            task.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)

    def sessions(self, map_id: str) -> list[Session]:
        return list(self._sessions.get(map_id, ()))

    def attach(self, session: Session) -> None:
        self._sessions.setdefault(session.map_id, set()).add(session)

    def detach(self, session: Session) -> None:
        sessions = self._sessions.get(session.map_id)
        if sessions is None:
            return
        sessions.discard(session)
        if not sessions:
            # Nobody listens: forget what was sent, so the next session reads the map afresh.
            del self._sessions[session.map_id]
            self._sent.pop(session.map_id, None)
            self._dirty.discard(session.map_id)

    def send_current(self, session: Session, topic: str) -> None:
        """Send a session the map's current messages of `topic` (read first if nothing was sent yet)."""
        sent = self._sent.get(session.map_id)
        if sent is None:
            self._mark(session.map_id)  # the refresh sends everything, as new, to whoever wants it
            return
        if topic == ROOM_SCORES.name:
            for room, body in sorted(sent.rooms.items()):
                session.publish(topic, body, frame_id=room)
        elif topic == OBJECTS_IN_ROOM.name:
            for room, body in sorted(sent.objects.items()):
                session.publish(topic, body, frame_id=room)

    # ---------------------------------------------------------------- changes
    def _heard(self, event: ChangeEvent) -> None:
        # The writer's committer thread: hand over and return at once.
        with contextlib.suppress(RuntimeError):  # the loop has closed: nobody is listening any more
            self._loop.call_soon_threadsafe(self._changed, event.map_id)

    def _changed(self, map_id: str) -> None:
        if self._listened(map_id):
            self._mark(map_id)
        else:
            self._sent.pop(map_id, None)  # a change nobody followed: what was sent is no longer the map's state

    def _listened(self, map_id: str) -> bool:
        """Whether a session of the map wants what a refresh publishes."""
        return any(s.wants(ROOM_SCORES.name) or s.wants(OBJECTS_IN_ROOM.name) for s in self._sessions.get(map_id, ()))

    def _mark(self, map_id: str) -> None:
        self._dirty.add(map_id)
        if map_id not in self._refreshing:
            self._refreshing[map_id] = self._loop.create_task(self._refresh(map_id), name=f"rosbridge-refresh-{map_id}")

    async def _refresh(self, map_id: str) -> None:
        try:
            while map_id in self._dirty and self._listened(map_id):
                self._dirty.discard(map_id)
                try:
                    # First behind the change's other listeners (they run in the writer's committer thread before its next
                    # job), so that the reasoning has scheduled its job; then until that job is committed.
                    await asyncio.wrap_future(self._service.kb.writer.submit(_nothing))
                    if self._service.reasoning is not None:
                        await asyncio.wrap_future(self._service.reasoning.settled())
                    snapshot = await asyncio.to_thread(read_snapshot, self._service, map_id)
                except NotFound:
                    snapshot = Snapshot()
                except StoreUnavailable:
                    return  # the store is closing
                except Exception:  # a failed read must not stop later refreshes; the log has it
                    log.exception("reading the rosbridge messages of map %r failed", map_id)
                    return
                if not self._listened(map_id):
                    return
                self._publish_changes(map_id, self._sent.get(map_id, Snapshot()), snapshot)
                self._sent[map_id] = snapshot
        finally:
            self._refreshing.pop(map_id, None)

    def _publish_changes(self, map_id: str, old: Snapshot, new: Snapshot) -> None:
        rooms = [(room, body) for room, body in sorted(new.rooms.items()) if old.rooms.get(room) != body]
        objects = []
        for room in sorted(set(new.objects) | set(old.objects)):
            body = new.objects.get(room, EMPTY_ROOM)
            if body != old.objects.get(room, EMPTY_ROOM):
                objects.append((room, body))  # an emptied room is sent once, empty
        for session in self.sessions(map_id):
            if session.wants(ROOM_SCORES.name):
                for room, body in rooms:
                    session.publish(ROOM_SCORES.name, body, frame_id=room)
            if session.wants(OBJECTS_IN_ROOM.name):
                for room, body in objects:
                    session.publish(OBJECTS_IN_ROOM.name, body, frame_id=room)

    async def _poll(self) -> None:
        while True:
            await asyncio.sleep(self._poll_interval)
            for map_id, sessions in list(self._sessions.items()):
                if any(s.wants(ROOM_SCORES.name) for s in sessions):
                    self._mark(map_id)
