"""A record of the SPARQL a task ran, with its bindings, so that a planner can audit (or re-run) an answer.

Every task query reads the store through a `Trace`: it runs a packaged `.rq` file with bound values (never formatted
into the text) and keeps the file's name, its text, the bindings as N-Triples terms and how many rows came back.

>>> from kb import KnowledgeBase
>>> from pyoxigraph import NamedNode
>>> kb = KnowledgeBase.open(None)
>>> trace = Trace()
>>> trace.select(kb, "queries", "map_summary", {"graph": NamedNode("https://w3id.org/vimantic/map/none")})
[]
>>> entry = trace.entries[0]
>>> entry.name, entry.bindings, entry.rows
('queries/map_summary', {'graph': '<https://w3id.org/vimantic/map/none>'}, 0)
>>> kb.close()
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from pyoxigraph import Literal, NamedNode

from kb.queryfiles import load_query
from kb.store import KnowledgeBase


@dataclass(frozen=True)
class QueryRun:
    name: str
    """`<package>/<file>` of the `.rq` file."""
    query: str
    bindings: dict[str, str]
    """Each bound variable and its value as an N-Triples term."""
    rows: int


@dataclass
class Trace:
    """The queries one task ran, in order."""

    entries: list[QueryRun] = field(default_factory=list)

    def select(self, kb: KnowledgeBase, package: str, name: str, bindings: Mapping[str, NamedNode | Literal]) -> list[dict[str, Any]]:
        """Run `<package>/sparql/<name>.rq` with `bindings` and record it."""
        text = load_query(package, name)
        rows = kb.select(text, bindings)
        self.entries.append(QueryRun(f"{package}/{name}", text, {k: str(v) for k, v in bindings.items()}, len(rows)))
        return rows

    def ask(self, kb: KnowledgeBase, package: str, name: str, bindings: Mapping[str, NamedNode | Literal]) -> bool:
        text = load_query(package, name)
        answer = kb.ask(text, bindings)
        self.entries.append(QueryRun(f"{package}/{name}", text, {k: str(v) for k, v in bindings.items()}, int(answer)))
        return answer
