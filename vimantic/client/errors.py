"""What the client raises: one small hierarchy, each error saying what happened and what to do."""

from __future__ import annotations


class ClientError(Exception):
    """Base of the client's errors."""


class MessageRejected(ClientError):
    """The service refused one message (an error frame, or a rejected line of an HTTP batch); nothing of it was stored.

    Attributes:
        seq: the message's seq when it could be read, else None.
        error: the service's explanation.
    """

    def __init__(self, error: str, seq: int | None = None) -> None:
        super().__init__(error if seq is None else f"message {seq}: {error}")
        self.error = error
        self.seq = seq


class MessageTooLarge(MessageRejected):
    """A message is larger than the service's frame limit; it was not sent."""


class Refused(ClientError):
    """The service refused the connection for good (unknown map, bad token, invalid robot name, policy): no retry.

    Attributes:
        code: the websocket close code (4404 no such map, 1008 policy, 1009 too big) or HTTP status (401, 403, 404).
    """

    def __init__(self, message: str, code: int) -> None:
        super().__init__(message)
        self.code = code


class ConnectionLost(ClientError):
    """The service could not be reached again within the client's `give_up_after`; unacknowledged messages stay unsent."""
