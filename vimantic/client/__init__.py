"""The robot side's connection to vimantic: the native websocket (`RobotClient`) and the HTTP path (`HttpIngest`).

A robot streams v1 messages (`ingest.messages`, DESIGN.md "Ingest message"); each is acknowledged once it is in
the store, and whatever was not acknowledged is resent after a reconnect, so it is stored exactly once.
`Replay` streams a recorded NDJSON file through `RobotClient`s (`vimantic replay`).
"""

from vimantic.client.backoff import Backoff
from vimantic.client.errors import ClientError, ConnectionLost, MessageRejected, MessageTooLarge, Refused
from vimantic.client.http import HttpIngest, IngestResult
from vimantic.client.protocol import Ack, ClientStats, Goal, robot_url
from vimantic.client.robot import RobotClient

__all__ = [
    "Ack",
    "Backoff",
    "ClientError",
    "ClientStats",
    "ConnectionLost",
    "Goal",
    "HttpIngest",
    "IngestResult",
    "MessageRejected",
    "MessageTooLarge",
    "Refused",
    "RobotClient",
    "robot_url",
]
