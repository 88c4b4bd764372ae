"""The service: one knowledge base with its ingestion, shared by the HTTP app and the CLI's embedded mode."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ingest import Ingestion
from kb import KnowledgeBase
from kb.maps import list_maps
from kb.ontology import Vocabulary
from vimantic.fleet import Fleet

if TYPE_CHECKING:
    from reasoning import LiveReasoning


class Service:
    """Opens a store (on disk, or in memory when `data_dir` is None) and its write side.

    >>> with Service.open(None) as service:
    ...     service.maps()
    []
    """

    def __init__(self, kb: KnowledgeBase) -> None:
        self.kb = kb
        self.ingestion = Ingestion(kb)
        self.fleet = Fleet()
        """Live robot connections (see `vimantic.fleet`)."""
        self.reasoning: LiveReasoning | None = None
        """Keeps every map's inferred graph (OWL 2 RL closure, room categories) in step with its changes, once the
        HTTP app runs (`vimantic.api.rooms.lifespan` attaches it); None for a service used without the app."""

    @classmethod
    def open(cls, data_dir: Path | None) -> Service:
        return cls(KnowledgeBase.open(data_dir))

    @property
    def objects(self) -> Vocabulary:
        """The object classes' labels, to resolve detector class names."""
        return self.ingestion.objects

    def maps(self) -> list[str]:
        return list_maps(self.kb)

    def close(self) -> None:
        if self.reasoning is not None:
            self.reasoning.close()
        self.kb.close()

    def __enter__(self) -> Service:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
