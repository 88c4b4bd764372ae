"""What a map is compared with: reference objects (ground truth, or another map's objects) and reference rooms."""

from __future__ import annotations

from dataclasses import dataclass

from kb.records import Box


@dataclass(frozen=True)
class ReferenceObject:
    id: str
    class_iri: str
    category: str
    box: Box
    room: str | None = None


@dataclass(frozen=True)
class ReferenceRoom:
    id: str
    class_iri: str
    category: str
