"""IRIs of one map's resources, minted from validated identifiers.

Map ids appear in URL paths and graph IRIs, so they are restricted to a safe alphabet and rejected
otherwise. Robot names and room ids come from robots and layouts (ROS names may hold `/`), so they are
percent-encoded instead of rejected; the original string is kept as the resource's `rdfs:label`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache
from urllib.parse import quote, unquote

from kb.errors import InvalidInput
from kb.vocabulary import MAP_BASE

# \Z, not $: `$` also matches before a final newline, which would let "anto\n" through.
MAP_ID_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}\Z")
_NAME_FORBIDDEN = re.compile(r"[\x00-\x20\x7f]")


def validate_map_id(map_id: str) -> str:
    """Return `map_id` if it is a valid map id, else raise InvalidInput saying what is allowed.

    >>> validate_map_id("anto")
    'anto'
    """
    if not isinstance(map_id, str) or not MAP_ID_PATTERN.match(map_id):
        raise InvalidInput(
            f"map id must be 1-64 characters of letters, digits, '_', '.', '-', starting with a letter or digit; got {map_id!r}"
        )
    return map_id


def validate_name(kind: str, name: str, max_length: int = 128) -> str:
    """Return a robot name or room id if it is printable and not too long, else raise InvalidInput."""
    if not isinstance(name, str) or not name or len(name) > max_length or _NAME_FORBIDDEN.search(name):
        raise InvalidInput(f"{kind} must be 1-{max_length} printable characters without spaces; got {name!r}")
    return name


@lru_cache(maxsize=4096)
def encode(name: str) -> str:
    """Percent-encode a name so that it is one safe IRI path segment."""
    return quote(name, safe="-._~")


def decode(segment: str) -> str:
    """The name an `encode`d segment came from."""
    return unquote(segment)


def map_graph_iri(map_id: str) -> str:
    """The named graph holding a map's A-box."""
    return MAP_BASE + validate_map_id(map_id)


def map_id_of_graph(graph_iri: str) -> str | None:
    """The map id of a map graph IRI, or None for any other graph (inferred graphs included)."""
    if not graph_iri.startswith(MAP_BASE):
        return None
    rest = graph_iri[len(MAP_BASE) :]
    return rest if MAP_ID_PATTERN.match(rest) else None


@dataclass(frozen=True)
class MapIris:
    """Every IRI of one map, in one place.

    >>> iris = MapIris.of("anto")
    >>> iris.object(3)
    'https://w3id.org/vimantic/map/anto/object/3'
    >>> iris.robot("/giraff")
    'https://w3id.org/vimantic/map/anto/robot/%2Fgiraff'
    """

    map_id: str
    graph: str
    base: str

    @classmethod
    def of(cls, map_id: str) -> MapIris:
        graph = map_graph_iri(map_id)
        return cls(map_id=map_id, graph=graph, base=graph + "/")

    @property
    def inferred(self) -> str:
        return self.graph + "/inferred"

    @property
    def house(self) -> str:
        return self.graph

    @property
    def settings(self) -> str:
        return self.base + "settings"

    @property
    def counters(self) -> str:
        return self.base + "counters"

    def room(self, room_id: str) -> str:
        return self.base + "room/" + encode(room_id)

    def door(self, index: int) -> str:
        return f"{self.base}door/{index}"

    def robot(self, name: str) -> str:
        return self.base + "robot/" + encode(name)

    def object(self, number: int) -> str:
        return f"{self.base}object/{number}"

    def frame(self, robot: str, seq: int) -> str:
        return f"{self.base}frame/{encode(robot)}/{seq}"

    def detection(self, robot: str, seq: int, index: int) -> str:
        return f"{self.base}detection/{encode(robot)}/{seq}/{index}"

    def object_number(self, iri: str) -> int | None:
        """The number of an object IRI of this map, or None when it is not one."""
        prefix = self.base + "object/"
        if iri.startswith(prefix) and iri[len(prefix) :].isdigit():
            return int(iri[len(prefix) :])
        return None

    def detection_key(self, iri: str) -> tuple[str, int, int]:
        """(robot, seq, index) of a detection IRI of this map."""
        prefix = self.base + "detection/"
        if not iri.startswith(prefix):
            raise ValueError(f"not a detection IRI of map {self.map_id}: {iri}")
        robot, seq, index = iri[len(prefix) :].rsplit("/", 2)
        return decode(robot), int(seq), int(index)

    def room_id(self, iri: str) -> str | None:
        """The room id of a room IRI of this map, or None."""
        prefix = self.base + "room/"
        return decode(iri[len(prefix) :]) if iri.startswith(prefix) else None

    def robot_name(self, iri: str) -> str | None:
        """The robot name of a robot IRI of this map, or None."""
        prefix = self.base + "robot/"
        return decode(iri[len(prefix) :]) if iri.startswith(prefix) else None
