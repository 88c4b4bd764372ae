"""The ingest models and body parser under arbitrary input: a validated message or a refusal, nothing else.

Properties: any JSON value (or JSON text, or bytes) either validates to a v1 message or raises pydantic's
ValidationError, never another exception; every validated message holds only finite numbers within their
ranges; NaN and infinities in any numeric field are refused, whether sent as Python floats or as the JSON
tokens NaN/Infinity; the body parser splits any bytes into messages and refusals or refuses the body with
InvalidInput; refusals are described in one line.
"""

from __future__ import annotations

import json
import math
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st
from pydantic import ValidationError

from ingest import parse_body
from ingest.errors import describe
from ingest.messages import MESSAGE_ADAPTER, DetectionsMessage, LocalizationMessage
from kb.errors import InvalidInput
from tests.fuzz.strategies import JSON, NON_FINITE, VALID_SHAPED, mutated_messages, numeric_paths, replaced

pytestmark = pytest.mark.fuzz  # quick here, long under `make fuzz` (see tests.fuzz.profiles)


def _validate(value: Any, *, as_json: bool) -> DetectionsMessage | LocalizationMessage | None:
    """The message, or None when pydantic refused it (any other exception fails the test)."""
    try:
        if as_json:
            return MESSAGE_ADAPTER.validate_json(json.dumps(value, allow_nan=True))
        return MESSAGE_ADAPTER.validate_python(value)
    except ValidationError as error:
        assert describe(error)  # a refusal always has a one-line reason
        return None


def _floats(value: Any) -> list[float]:
    if isinstance(value, dict):
        return [f for child in value.values() for f in _floats(child)]
    if isinstance(value, list | tuple):
        return [f for child in value for f in _floats(child)]
    return [value] if isinstance(value, float) else []


def _assert_sane(message: DetectionsMessage | LocalizationMessage) -> None:
    assert all(math.isfinite(f) for f in _floats(message.model_dump()))
    assert 0 <= message.seq <= 2**62 and message.stamp >= 0 and message.robot
    if isinstance(message, DetectionsMessage):
        for det in message.detections:
            assert 0.0 <= det.score <= 1.0
            assert all(0.0 <= e <= 100.0 for e in (det.size.x, det.size.y, det.size.z))
            # pydantic strips Unicode white space; Python's str.strip also strips \x1c-\x1f, which pass as labels.
            assert det.category and det.category == det.category.strip(" \t\n\r\x0b\x0c")
            assert all(0.0 <= p <= 1.0 for p in (det.scores or {}).values())


@given(JSON)
def test_any_json_value_is_a_message_or_a_validation_error(value: Any) -> None:
    for as_json in (False, True):
        message = _validate(value, as_json=as_json)
        if message is not None:
            _assert_sane(message)


@given(mutated_messages())
def test_a_damaged_message_is_refused_or_still_sane(value: Any) -> None:
    for as_json in (False, True):
        message = _validate(value, as_json=as_json)
        if message is not None:
            _assert_sane(message)


@given(VALID_SHAPED, st.data())
def test_nan_and_infinities_never_pass_in_any_numeric_field(message: dict[str, Any], data: st.DataObject) -> None:
    paths = numeric_paths(message)
    if not paths:
        return
    path = data.draw(st.sampled_from(paths))
    bad = replaced(message, path, data.draw(NON_FINITE))
    assert _validate(bad, as_json=False) is None
    assert _validate(bad, as_json=True) is None  # the JSON tokens NaN, Infinity, -Infinity


@given(st.binary(max_size=300) | st.lists(JSON | mutated_messages(), max_size=4).map(lambda ms: "\n".join(json.dumps(m) for m in ms).encode()))
def test_any_body_is_split_into_messages_and_refusals_or_refused_whole(body: bytes) -> None:
    try:
        accepted, rejected = parse_body(body)
    except InvalidInput as error:
        assert str(error)
        return
    indexes = [i for i, _ in accepted] + [r.index for r in rejected]
    assert len(indexes) == len(set(indexes))
    for _, message in accepted:
        _assert_sane(message)
    assert all(r.error for r in rejected)


@given(st.lists(VALID_SHAPED | mutated_messages(), min_size=1, max_size=5))
def test_an_array_body_and_its_ndjson_give_the_same_messages(messages: list[Any]) -> None:
    array = json.dumps(messages).encode()
    lines = "\n".join(json.dumps(m) for m in messages).encode()
    try:
        from_array = parse_body(array)
    except InvalidInput:
        return
    if len(messages) == 1:
        return  # one line is one document, not NDJSON: covered above
    from_lines = parse_body(lines)
    assert [(i, m) for i, m in from_array[0]] == [(i, m) for i, m in from_lines[0]]
    assert [r.index for r in from_array[1]] == [r.index for r in from_lines[1]]
