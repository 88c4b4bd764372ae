"""The object managers a map may use, behind one protocol, and the choice between them by the map's `mode`.

- "paper": `ingest.object_manager.PaperObjectManager`, the paper's rules exactly (for reproducing the paper);
- "default": `ingest.fusion.FusionObjectManager`, label distributions, association under position noise, existence
  from positive and negative evidence.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Protocol

from ingest.fusion import FusionContext, FusionObjectManager
from ingest.object_manager import PaperObjectManager
from ingest.observation import FrameView, Observation, Outcome
from ingest.rooms import RoomLocator
from kb.errors import InvalidInput
from kb.records import FUSION_MODES, PAPER, LayoutRecord, MapSettings, ObjectRecord


class ObjectManager(Protocol):
    """What the pipeline and the service ask of an object manager."""

    settings: MapSettings
    objects: dict[int, ObjectRecord]
    touched: set[int]
    next_number: int
    merged: dict[int, int]
    """Objects merged into others since the caller last cleared it (absorbed -> surviving number)."""
    aliases: dict[int, int]
    """Every merge since the manager was made."""

    def begin_frame(self, frame: FrameView) -> None: ...
    def fuse(self, obs: Observation) -> Outcome: ...
    def end_frame(self) -> None: ...
    def locate_touched(self) -> None: ...
    def remove(self, number: int) -> ObjectRecord: ...
    def relocate(self, rooms: RoomLocator, layout: LayoutRecord | None = None) -> None: ...
    def apply_settings(self, settings: MapSettings) -> None: ...


def make_manager(
    settings: MapSettings,
    objects: Iterable[ObjectRecord],
    next_number: int,
    layout: LayoutRecord,
    context: FusionContext,
    last_looks: dict[str, float] | None = None,
) -> ObjectManager:
    """The object manager of `settings.mode` over a map's objects.

    Raises:
        InvalidInput: an unknown mode.
    """
    rooms = RoomLocator(layout)
    if settings.mode == PAPER:
        return PaperObjectManager(settings, objects, next_number, rooms)
    if settings.mode not in FUSION_MODES:
        raise InvalidInput(f"unknown fusion mode {settings.mode!r}; expected one of {', '.join(FUSION_MODES)}")
    return FusionObjectManager(
        settings, objects, next_number, rooms, layout=layout, confusions=context.confusions,
        resolve=context.objects.resolve, last_looks=last_looks, params=context.params,
    )
