"""What the robot side sends and hears: the message types, acknowledgements, goals, and the websocket URL."""

from __future__ import annotations

import json
from collections.abc import Awaitable, Callable, Mapping
from dataclasses import dataclass
from typing import Any
from urllib.parse import quote, urlsplit, urlunsplit

from pydantic import BaseModel

Message = Mapping[str, Any] | BaseModel | str
"""A v1 message: a dict, a pydantic model of `ingest.messages`, or its JSON text."""


@dataclass(frozen=True)
class Ack:
    """The service stored a message (`duplicate`: it had stored it before, from an earlier send)."""

    seq: int
    duplicate: bool = False


@dataclass(frozen=True)
class Goal:
    """A navigation goal the service sent the robot (map frame: metres, radians)."""

    x: float
    y: float
    yaw: float
    frame: str = "map"


GoalHandler = Callable[[Goal], Awaitable[None] | None]


@dataclass
class ClientStats:
    """Counters of one client: `sent` counts messages once, `frames` every frame written (resends too)."""

    sent: int = 0
    frames: int = 0
    resent: int = 0
    acked: int = 0
    duplicates: int = 0
    errors: int = 0
    connects: int = 0

    @property
    def reconnects(self) -> int:
        return max(0, self.connects - 1)


def robot_url(server: str, map_id: str, robot: str) -> str:
    """The websocket URL of a robot on a map, from the service's HTTP (or ws) base URL.

    >>> robot_url("http://127.0.0.1:8000/", "anto", "giraff-1")
    'ws://127.0.0.1:8000/maps/anto/robots/giraff-1'
    """
    parts = urlsplit(server)
    scheme = {"http": "ws", "https": "wss", "ws": "ws", "wss": "wss"}.get(parts.scheme)
    if scheme is None:
        raise ValueError(f"expected an http://, https://, ws:// or wss:// URL of the service, got {server!r}")
    path = f"{parts.path.rstrip('/')}/maps/{quote(map_id, safe='')}/robots/{quote(robot, safe='')}"
    return urlunsplit((scheme, parts.netloc, path, "", ""))


def encode_message(message: Message) -> str:
    """A message's JSON text. Raises ValueError for values JSON cannot carry (NaN, infinities)."""
    if isinstance(message, str):
        return message
    if isinstance(message, BaseModel):
        return message.model_dump_json(exclude_none=True)
    try:
        return json.dumps(message, separators=(",", ":"), allow_nan=False)
    except ValueError as error:
        raise ValueError(f"the message cannot be sent as JSON: {error}") from error
