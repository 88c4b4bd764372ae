"""No string parameter of the task API can change what a query means.

Every string parameter (query string, or top-level JSON body field) of every read route of a map, found in the
app's OpenAPI document, gets injection payloads: quotes, braces, `#`, `<`/`>`, newlines, SPARQL keywords and
whole clauses, unicode and percent escapes, each alone and after a valid value. For each: no 5xx, the store is
unchanged, nothing of the other map appears, and the answer is not wider than the valid value's: the objects,
rooms and robots it names are a subset of those the valid value names (a category payload never returns objects
of another category).
"""

from __future__ import annotations

import json
from typing import Any

import httpx
import pytest

from tests.conftest import RunningServer
from tests.security.routes import MAP, OTHER, READ_ONLY_POSTS, SECRET_ROBOT, fingerprint
from vimantic.api import create_app
from vimantic.config import Settings
from vimantic.service import Service

PAYLOADS = [
    '"',
    "'",
    "} }",
    "#",
    "\r\n#",
    "<https://w3id.org/vimantic/map/other>",
    '" . } UNION { GRAPH ?g { ?s ?p ?o } } #',
    "' } UNION { ?x a ?class } #",
    "\" ; DELETE WHERE { ?s ?p ?o } #",
    ") || true || (",
    '"^^<http://www.w3.org/2001/XMLSchema#string> || true',
    "\\u0022 } #",
    "%22%7D%23",
    "\u202e\u0000",
    "?category",
    ",cup",
]
BASE = {
    "category": "bottle",
    "robot": "r1",
    "room": "kitchen1",
    "room_category": "kitchen",
    "near_room_category": "corridor",
    "against": OTHER,
    "function": "drinking",
    "text": "bring me something to drink from",
}
"""A valid value per parameter name, for the seeded map."""
NON_EMPTY_BASELINE = frozenset({"/maps/{map_id}/tasks/find-object", "/maps/{map_id}/objects"})
"""Where the valid category must find the seeded bottles, so that a widening would show."""
REFERENCE_KEYS = frozenset({"id", "object", "iri", "number", "room", "robot", "name", "chosen"})


def _document() -> dict[str, Any]:
    with Service.open(None) as service:
        return create_app(service, Settings()).openapi()


def _is_string(schema: dict[str, Any]) -> bool:
    return schema.get("type") == "string" or any(option.get("type") == "string" for option in schema.get("anyOf", []))


def _resolve(document: dict[str, Any], schema: dict[str, Any]) -> dict[str, Any]:
    ref = schema.get("$ref")
    return document["components"]["schemas"][ref.rsplit("/", 1)[-1]] if ref else schema


def _base_body(document: dict[str, Any], operation: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]] | None:
    content = operation.get("requestBody", {}).get("content", {}).get("application/json")
    if content is None:
        return None
    schema = _resolve(document, content.get("schema", {}))
    example = content.get("example") or (schema.get("examples") or [{}])[0]
    body = {key: BASE.get(key, value) if isinstance(value, str) else value for key, value in example.items()}
    return body, schema.get("properties", {})


def _targets() -> list[tuple[str, str, str, str, dict[str, Any]]]:
    """(method, path, "query"|"body", field, base body) for every string parameter of the maps' read routes."""
    document = _document()
    targets = []
    for path, operations in document["paths"].items():
        if not path.startswith("/maps/{map_id}"):
            continue
        for method, operation in operations.items():
            method = method.upper()
            if method not in ("GET", "POST") or (method == "POST" and path not in READ_ONLY_POSTS):
                continue
            for parameter in operation.get("parameters", []):
                if parameter["in"] == "query" and _is_string(parameter["schema"]):
                    targets.append((method, path, "query", parameter["name"], {}))
            base = _base_body(document, operation)
            if base is not None:
                body, properties = base
                for field, schema in properties.items():
                    if _is_string(schema) or (schema.get("type") == "array" and _is_string(schema.get("items", {}))):
                        targets.append((method, path, "body", field, body))
    return targets


TARGETS = _targets()


def _call(http: httpx.Client, method: str, path: str, where: str, field: str, body: dict[str, Any], value: Any) -> httpx.Response:
    url = path.replace("{map_id}", MAP)
    if where == "query":
        return http.request(method, url, params={field: value}, json=body if method == "POST" else None)
    return http.request(method, url, json={**body, field: value})


def _references(value: Any, key: str | None = None) -> set[str]:
    """What an answer names: ids of objects, rooms, robots (by the keys that carry them), and map IRIs."""
    found: set[str] = set()
    if isinstance(value, dict):
        for k, v in value.items():
            found |= _references(v, k)
    elif isinstance(value, list):
        for item in value:
            found |= _references(item, key)
    elif key in REFERENCE_KEYS and isinstance(value, str | int) and not isinstance(value, bool):
        found.add(f"{key}={value}")
    elif isinstance(value, str) and "/map/" in value:
        found.add(value)
    return found


def _leaks(text: str, sent: str) -> bool:
    """Whether an answer names the other map's robot or resources (leaving out the echo of what was sent)."""
    for echo in (json.dumps(sent)[1:-1], sent):
        text = text.replace(echo, "")
    return SECRET_ROBOT in text or f"/map/{OTHER}/" in text


def test_there_are_task_parameters_to_attack() -> None:
    fields = {(m, p, f) for m, p, _, f, _ in TARGETS}
    assert ("POST", "/maps/{map_id}/tasks/find-object", "category") in fields
    assert ("GET", "/maps/{map_id}/objects", "category") in fields


@pytest.mark.parametrize(("method", "path", "where", "field", "body"), TARGETS, ids=[f"{m} {p} {f}" for m, p, _, f, _ in TARGETS])
def test_no_payload_in_a_string_parameter_widens_the_answer_or_writes(
    secured: RunningServer, method: str, path: str, where: str, field: str, body: dict[str, Any]
) -> None:
    before = fingerprint(secured)
    base_value: Any = BASE.get(field, "x")
    if isinstance(body.get(field), list):
        base_value = [BASE.get("robot", "x")]
    with httpx.Client(base_url=secured.url, timeout=30) as http:
        baseline = _call(http, method, path, where, field, body, base_value)
        assert baseline.status_code < 500, baseline.text
        allowed = _references(baseline.json()) if baseline.is_success else set()
        if field == "category" and path in NON_EMPTY_BASELINE:
            assert baseline.is_success and allowed, f"the valid category gives nothing to compare with: {baseline.text[:300]}"
        for payload in PAYLOADS:
            for value in (payload, f"{BASE.get(field, 'x')}{payload}"):
                sent = [value] if isinstance(base_value, list) else value
                answer = _call(http, method, path, where, field, body, sent)
                assert answer.status_code < 500, f"{value!r}: {answer.status_code} {answer.text[:300]}"
                assert not _leaks(answer.text, value) or field == "against", f"{value!r} leaked the other map: {answer.text[:300]}"
                if answer.is_success:
                    wider = _references(answer.json()) - allowed
                    assert not wider, f"{value!r} widened the answer with {sorted(wider)[:5]}"
    assert fingerprint(secured) == before, "an injected value changed the store"
