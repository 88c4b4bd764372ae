"""What each room of a map is: the categories the layout asserts, and those reasoning inferred or scored.

A room's category distribution, in order of authority:
1. asserted by the layout (`?room a vm:Kitchen` in the map graph): that category with probability 1;
2. else reasoning's crisp result (`?room a vm:Bathroom` or `?room vm:inferredCategory vm:Bathroom` in the map's
   inferred graph): those categories, sharing probability 1;
3. else reasoning's scores (`[] a vm:CategoryScore ; vm:room ?room ; vm:category ?c ; vm:probability ?p`);
4. else nothing: the room's category is unknown.
A room *is a* category C when its asserted or crisp inferred category, or else its best-scored one, is C or a
subclass of C (a master room is a bedroom).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pyoxigraph import NamedNode

from kb.iris import MapIris
from kb.ontology import load_ancestors
from kb.store import KnowledgeBase
from queries.explain import Trace


@dataclass
class RoomCategories:
    """The categories known for one room, by source."""

    room: str
    asserted: set[str] = field(default_factory=set)
    inferred: set[str] = field(default_factory=set)
    scores: dict[str, float] = field(default_factory=dict)

    @property
    def source(self) -> str | None:
        """Where the room's distribution comes from: 'asserted', 'inferred', 'score', or None."""
        if self.asserted:
            return "asserted"
        if self.inferred:
            return "inferred"
        return "score" if self.scores else None

    def distribution(self, ancestors: dict[str, frozenset[str]]) -> dict[str, float]:
        """P(category | this room) over its most specific known categories."""
        crisp = self.asserted or self.inferred
        if crisp:
            # Keep the most specific: a room asserted a master room is inferred a bedroom too.
            specific = {c for c in crisp if not any(o != c and c in ancestors.get(o, frozenset()) for o in crisp)}
            return {c: 1.0 / len(specific) for c in sorted(specific)}
        total = sum(self.scores.values())
        return {c: p / total for c, p in sorted(self.scores.items())} if total > 0 else {}

    def best(self, ancestors: dict[str, frozenset[str]]) -> tuple[str, float] | None:
        """The most probable category and its probability."""
        distribution = self.distribution(ancestors)
        if not distribution:
            return None
        category = max(distribution, key=lambda c: (distribution[c], c))
        return category, distribution[category]

    def is_a(self, category: str, ancestors: dict[str, frozenset[str]]) -> bool:
        """Whether the room is of `category` (or a subclass of it)."""
        crisp = self.asserted or self.inferred
        candidates = crisp if crisp else ({best[0]} if (best := self.best(ancestors)) else set())
        return any(category in ancestors.get(c, frozenset({c})) for c in candidates)


def read_room_categories(kb: KnowledgeBase, iris: MapIris, trace: Trace) -> dict[str, RoomCategories]:
    """Every room of the map (by id) with its known categories."""
    rows = trace.select(kb, "queries", "room_categories", {"graph": NamedNode(iris.graph), "inferred": NamedNode(iris.inferred)})
    rooms: dict[str, RoomCategories] = {}
    for row in rows:
        room = rooms.setdefault(str(row["label"]), RoomCategories(str(row["label"])))
        category, source = row["category"], row["source"]
        if category is None:
            continue
        if source == "asserted":
            room.asserted.add(str(category))
        elif source == "inferred":
            room.inferred.add(str(category))
        else:
            room.scores[str(category)] = max(room.scores.get(str(category), 0.0), float(row["probability"]))
    return rooms


def class_ancestors(kb: KnowledgeBase) -> dict[str, frozenset[str]]:
    """For each class of the T-box, itself and its superclasses."""
    return load_ancestors(kb)
