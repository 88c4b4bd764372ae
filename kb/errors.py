"""The one error hierarchy of vimantic, mapped to HTTP status codes once, in `vimantic.api.errors`.

Every message says what was expected and what arrived, so that a robot integrator can fix the input
without reading the code.
"""

from __future__ import annotations


class VimanticError(Exception):
    """Base of every error vimantic raises on purpose."""


class InvalidInput(VimanticError, ValueError):
    """The input is malformed or out of range; nothing was changed."""


class PayloadTooLarge(InvalidInput):
    """A body or frame is larger than the configured limit; nothing was read further."""


class NotFound(VimanticError, LookupError):
    """A map, object, robot or room that does not exist."""


class Conflict(VimanticError):
    """The request contradicts the current state (for example a map that already exists)."""


class QuerySyntaxError(InvalidInput):
    """A SPARQL query or update the parser rejected; the message is the parser's."""


class QueryTimeout(VimanticError, TimeoutError):
    """A query ran past its deadline and was stopped."""


class Unauthorized(VimanticError, PermissionError):
    """A write without the configured bearer token."""


class StoreUnavailable(VimanticError, OSError):
    """The store cannot be opened or written (locked by another process, disk full, closed)."""


class QueryStopped(QueryTimeout):
    """A query stopped by a limit other than its deadline (its worker's memory, a worker that died)."""
