"""The JSON operations of the rosbridge v2 protocol, in one module (rosbridge_suite's ROSBRIDGE_PROTOCOL.md).

Every frame is one JSON object with an `op`: `advertise`, `unadvertise`, `publish`, `subscribe`,
`unsubscribe`, `call_service`, `service_response`, `set_level`, `status`, and others vimantic does not speak
(`advertise_service`, `fragment`, `png`, `auth`, actions), which are refused with a `status` error.
A server reports problems with `{"op": "status", "level": "error", "msg": ..., "id": <the op's id>}`, sent at or
under the connection's level (`set_level`; "error" until a client asks for more), as rosbridge does.
"""

from __future__ import annotations

import json
from typing import Any

from kb.errors import InvalidInput, PayloadTooLarge

LEVELS = ("none", "error", "warning", "info")
"""Status levels of `set_level`, least verbose first."""

OPS = (
    "advertise",
    "unadvertise",
    "publish",
    "subscribe",
    "unsubscribe",
    "call_service",
    "service_response",
    "set_level",
    "status",
)


class ProtocolError(InvalidInput):
    """A frame that is not a rosbridge operation vimantic can carry out; `op_id` is its `id`, when readable."""

    def __init__(self, message: str, op_id: str | None = None) -> None:
        super().__init__(message)
        self.op_id = op_id


def _no_constants(name: str) -> Any:
    raise ValueError(f"{name} is not a number JSON allows (NaN and infinities are refused)")


def decode(text: str, max_bytes: int) -> dict[str, Any]:
    """One frame as an operation: a JSON object with a string `op`.

    Raises:
        PayloadTooLarge: the frame is over `max_bytes`.
        ProtocolError: not JSON, NaN or an infinity in it, not an object, or no `op`.

    >>> decode('{"op": "publish", "topic": "/tf", "msg": {}}', 1000)["topic"]
    '/tf'
    """
    size = len(text) if len(text) * 4 <= max_bytes else len(text.encode())
    if size > max_bytes:
        raise PayloadTooLarge(f"a frame of {size} bytes is over the limit of {max_bytes} bytes")
    try:
        data = json.loads(text, parse_constant=_no_constants)
    except (ValueError, RecursionError) as error:
        raise ProtocolError(f"the frame is not valid JSON: {error}") from error
    if not isinstance(data, dict):
        raise ProtocolError(f"expected a JSON object with an 'op'; got a JSON {type(data).__name__}")
    op_id = data.get("id") if isinstance(data.get("id"), str) else None
    if not isinstance(data.get("op"), str):
        raise ProtocolError(f"expected a string 'op' (one of {', '.join(OPS)}); got {data.get('op')!r}", op_id)
    return data


def field(op: dict[str, Any], name: str, kind: type, *, required: bool = True, default: Any = None) -> Any:
    """A field of an operation, checked for its JSON type.

    Raises:
        ProtocolError: a required field is missing, or a field has the wrong type.
    """
    if name not in op or op[name] is None:
        if required:
            raise ProtocolError(f"{op['op']}: the field {name!r} is required", op_id(op))
        return default
    value = op[name]
    if not isinstance(value, kind) or (kind in (int, float) and isinstance(value, bool)):
        raise ProtocolError(f"{op['op']}: expected {name!r} to be a {_json_type(kind)}; got {type(value).__name__}", op_id(op))
    return value


def op_id(op: dict[str, Any]) -> str | None:
    value = op.get("id")
    return value if isinstance(value, str) else None


def _json_type(kind: type) -> str:
    return {str: "string", dict: "JSON object", list: "JSON array", bool: "boolean", int: "integer"}.get(kind, kind.__name__)


def encode(op: dict[str, Any]) -> str:
    """An operation as frame text (compact JSON; NaN is never sent)."""
    return json.dumps(op, separators=(",", ":"), allow_nan=False)


def _with_id(op: dict[str, Any], op_id: str | None) -> dict[str, Any]:
    if op_id is not None:
        op["id"] = op_id
    return op


def publish(topic: str, msg: dict[str, Any]) -> dict[str, Any]:
    return {"op": "publish", "topic": topic, "msg": msg}


def subscribe(topic: str, msg_type: str, op_id: str | None = None) -> dict[str, Any]:
    return _with_id({"op": "subscribe", "topic": topic, "type": msg_type}, op_id)


def advertise(topic: str, msg_type: str, op_id: str | None = None) -> dict[str, Any]:
    return _with_id({"op": "advertise", "topic": topic, "type": msg_type}, op_id)


def status(level: str, message: str, op_id: str | None = None) -> dict[str, Any]:
    return _with_id({"op": "status", "level": level, "msg": message}, op_id)


def service_response(service: str, values: dict[str, Any] | str, result: bool, op_id: str | None = None) -> dict[str, Any]:
    """A service's answer; on failure `values` is the error text, as rosbridge sends it."""
    return _with_id({"op": "service_response", "service": service, "values": values, "result": result}, op_id)


def shows(level: str, threshold: str) -> bool:
    """Whether a status of `level` is sent on a connection set to `threshold`.

    >>> shows("warning", "error"), shows("error", "warning")
    (False, True)
    """
    return level in LEVELS and LEVELS.index(level) <= LEVELS.index(threshold) and level != "none"
