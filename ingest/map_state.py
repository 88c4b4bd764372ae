"""The in-memory state of one map that ingestion needs, loaded from the store and kept in step with it.

Only the writer thread touches a MapState (every use is inside a write job), so it needs no locks; when a
commit fails the state is dropped and reloaded from the store, which stays the source of truth.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field, replace

from pyoxigraph import NamedNode

from ingest.fusion import FusionContext
from ingest.managers import ObjectManager, make_manager
from ingest.object_writes import ObjectWrites
from kb import maps
from kb import ntriples as nt
from kb.errors import NotFound
from kb.iris import MapIris
from kb.ontology import load_vocabulary
from kb.recovery import remove_orphan_detections
from ingest.rooms import RoomLocator
from kb.records import PAPER, LayoutRecord, MapSettings, RobotRecord
from kb.store import KnowledgeBase
from kb import vocabulary as v

log = logging.getLogger(__name__)


@dataclass
class MapState:
    iris: MapIris
    settings: MapSettings
    layout: LayoutRecord
    manager: ObjectManager
    seen: dict[str, set[int]]
    """Committed sequence numbers by robot: a message whose (robot, seq) is here is a duplicate."""
    robots: dict[str, RobotRecord]
    counter_written: int
    """The object counter as last committed."""
    next_arrival: int = 1
    """The `vm:arrival` of the next detections frame."""
    arrival_written: int = 1
    """The arrival counter as last committed."""
    context: FusionContext | None = None
    pending_links: dict[int, list[tuple[str, int, int]]] = field(default_factory=dict)
    """Detections (robot, seq, index) linked to each object by batches not yet committed when `pending_commit` was
    read: a merge must relink them too, and the store cannot show them yet (see `ingest.pipeline`)."""
    pending_commit: int = -1
    """The writer's group (`Writer.segment`) when `pending_links` was last emptied."""
    writes: ObjectWrites = field(default_factory=ObjectWrites.empty)
    """What ingestion last wrote of each object, to coalesce object writes under load (see `ingest.object_writes`)."""
    recovered: bool = False
    """Whether loading the map repaired what an interrupted write left (orphan detections, objects behind)."""

    @classmethod
    def load(cls, kb: KnowledgeBase, map_id: str, context: FusionContext | None = None) -> MapState:
        """Read a map's state from the store, after removing what an interrupted write left.

        Raises:
            NotFound: there is no such map.
        """
        kb.writer.barrier()  # in a write job that may run while earlier ones commit: read what they wrote
        if context is None:
            context = FusionContext.load(kb, load_vocabulary(kb, v.OBJECT))
        iris = MapIris.of(map_id)
        if not maps.map_exists(kb, map_id):
            raise NotFound(f"there is no map {map_id!r}; create it with PUT /maps/{map_id}")
        orphans = remove_orphan_detections(kb, iris)
        settings = maps.read_settings(kb, iris)
        layout = maps.read_layout(kb, iris)
        next_object = maps.read_next_object(kb, iris)
        next_arrival = maps.read_next_arrival(kb, iris)
        manager = make_manager(settings, maps.read_objects(kb, iris), next_object, layout, context, read_last_looks(kb, iris))
        state = cls(
            iris=iris,
            settings=settings,
            layout=layout,
            manager=manager,
            seen=maps.read_seen_seqs(kb, iris),
            robots={r.name: r for r in maps.read_robots(kb, iris)},
            counter_written=next_object,
            next_arrival=next_arrival,
            arrival_written=next_arrival,
            context=context,
            writes=ObjectWrites.empty(marked=objects_behind(kb, iris)),
            recovered=orphans > 0,
        )
        if state.writes.marked:
            state.catch_up(kb)
        return state

    def catch_up(self, kb: KnowledgeBase) -> None:
        """Rebuild the objects of a map stored while object writes were coalesced (`vm:objectsBehind`): the service
        stopped before it wrote them whole. Their counts are right; their values are rebuilt from the detections."""
        from ingest.refuse import refuse_map  # refuse works on a MapState

        report = kb.writer.run(lambda changes: refuse_map(kb, self, changes))
        self.writes = ObjectWrites.empty()
        self.recovered = True
        log.warning(
            "map %s: its objects were behind their detections (the service stopped while coalescing object writes); "
            "rebuilt %d objects from %d detections, %d relinked", self.iris.map_id, report.objects, report.detections, report.relinked,
        )

    def is_duplicate(self, robot: str, seq: int) -> bool:
        return seq in self.seen.get(robot, ())

    def change(self, settings: MapSettings, layout: LayoutRecord | None = None) -> None:
        """Use new settings (and a new layout): the objects whose stored form changes are in `manager.touched`.

        With the same mode, the manager re-applies its thresholds (a new γ or existence threshold changes which
        objects show) and relocates the objects in the new rooms. With another mode, a manager of that mode takes
        over the objects as they are (re-fuse the map to rebuild them by the new mode's rules) and every object is
        rewritten.
        """
        old = self.manager
        if layout is not None:
            self.layout = layout
        self.settings = settings
        if settings.mode == old.settings.mode:
            old.apply_settings(settings)
            if layout is not None:
                old.relocate(RoomLocator(layout), layout)
            return
        records = list(old.objects.values())
        if settings.mode == PAPER:
            records = [replace(r, existence=None, categories=None, state=None) for r in records]
        assert self.context is not None
        manager = make_manager(settings, records, old.next_number, self.layout, self.context, getattr(old, "last_looks", None))
        manager.touched.update(r.number for r in records)
        manager.apply_settings(settings)
        manager.locate_touched()
        self.manager = manager


def objects_behind(kb: KnowledgeBase, iris: MapIris) -> bool:
    """Whether the map's counters say that some stored objects lag their detections (see `ingest.object_writes`)."""
    rows = kb.select_named("ingest", "objects_behind", {"graph": NamedNode(iris.graph)})
    return any(row["behind"] is True for row in rows)


def read_last_looks(kb: KnowledgeBase, iris: MapIris) -> dict[str, float]:
    """The stamp of each robot's last detections frame received by the map."""
    looks: dict[str, float] = {}
    for row in kb.select_named("ingest", "robot_last_looks", {"graph": NamedNode(iris.graph)}):
        name = iris.robot_name(str(row["robot"]))
        if name is not None and row["last"] is not None:
            looks[name] = nt.stamp_from_datetime(str(row["last"]))
    return looks
