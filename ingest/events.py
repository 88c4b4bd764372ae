"""Change events: what a committed write changed in a map, for the parts that follow the map live.

Listeners (room reasoning, the web page's live feed, robots subscribed over rosbridge) are called right after
the commit, in the writer's committer thread (`kb.writer`: commits run there while the writer thread runs the
next jobs; every listener of a group runs before a job submitted without `overlap` starts), so they must only
note the change and hand real work to another thread or queue another write job; an exception in a listener is
logged and never reaches the writer.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

from kb.changes import ChangeSet

log = logging.getLogger(__name__)

ChangeKind = Literal["ingest", "object-removed", "layout", "settings", "map-created", "map-deleted", "rewritten"]
"""What a change was; "rewritten": the map's graph was written directly (a SPARQL update, the graph store, an import),
so the event names no objects and carries no changes: re-read everything of the map."""


@dataclass(frozen=True)
class ChangeEvent:
    map_id: str
    kind: ChangeKind
    objects: frozenset[int] = frozenset()
    """Numbers of the objects created, changed or removed."""
    robots: frozenset[str] = frozenset()
    """Names of the robots whose pose or last-seen time changed."""
    detections: int = 0
    changes: ChangeSet | None = field(default=None, compare=False, repr=False)
    """The statements the write job recorded (and the writer committed), for listeners that mirror a map."""


Listener = Callable[[ChangeEvent], None]


@dataclass
class ChangeFeed:
    """The listeners of one ingestion, called in order for each committed change."""

    listeners: list[Listener] = field(default_factory=list)

    def subscribe(self, listener: Listener) -> Callable[[], None]:
        """Add a listener; returns the function that removes it."""
        self.listeners.append(listener)
        return lambda: self.listeners.remove(listener) if listener in self.listeners else None

    def publish(self, event: ChangeEvent) -> None:
        for listener in list(self.listeners):
            try:
                listener(event)
            except Exception:  # noqa: BLE001 - a listener's bug must not break the writer
                log.exception("change listener %r failed on %s", listener, event)
