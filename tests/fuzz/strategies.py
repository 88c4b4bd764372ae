"""Hypothesis strategies: arbitrary JSON, and v1 ingest messages that are valid or almost so."""

from __future__ import annotations

import math
from typing import Any

from hypothesis import strategies as st

FINITE = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)
NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])
ANY_FLOAT = st.floats()  # NaN, ±inf, subnormals, ±0.0, huge

JSON_SCALARS = st.none() | st.booleans() | st.integers() | ANY_FLOAT | st.text(max_size=20)
JSON = st.recursive(
    JSON_SCALARS,
    lambda children: st.lists(children, max_size=5) | st.dictionaries(st.text(max_size=10), children, max_size=5),
    max_leaves=30,
)
"""Any JSON-shaped Python value (with NaN and infinities, which `json.dumps` writes as NaN/Infinity)."""

# What a wrong-but-plausible field value looks like: another type, a boundary number, a non-finite one.
WRONG = (
    NON_FINITE
    | st.sampled_from([-1.0, -1e-9, 0.0, 1.0 + 1e-9, 100.0 + 1e-9, 2.0**62 + 1, 2**63, -(2**63), 1e308, True, False, None, "", "1.0", [], {}])
    | JSON_SCALARS
)


def _position() -> st.SearchStrategy[dict[str, Any]]:
    return st.fixed_dictionaries({"x": FINITE, "y": FINITE}, optional={"z": FINITE})


def _detection() -> st.SearchStrategy[dict[str, Any]]:
    extent = st.floats(min_value=0.0, max_value=100.0)
    probability = st.floats(min_value=0.0, max_value=1.0)
    return st.fixed_dictionaries(
        {
            "category": st.sampled_from(["bottle", "cup", "chair", "dining table", "unicorn", " bottle "]) | st.text(min_size=1, max_size=10),
            "score": probability,
            "position": _position(),
            "size": st.fixed_dictionaries({"x": extent, "y": extent, "z": extent}),
        },
        optional={
            "yaw": FINITE,
            "scores": st.dictionaries(st.sampled_from(["bottle", "cup", "chair"]), probability, max_size=3),
        },
    )


def _pose() -> st.SearchStrategy[dict[str, Any]]:
    return st.fixed_dictionaries({"x": FINITE, "y": FINITE}, optional={"z": FINITE, "yaw": FINITE})


ROBOTS = st.sampled_from(["r1", "giraff-1", "/tb3/base", "robot%2F1"]) | st.text(min_size=1, max_size=12)
SEQ = st.integers(min_value=0, max_value=2**62)
STAMP = st.floats(min_value=0.0, max_value=4e9)

DETECTIONS_MESSAGE = st.fixed_dictionaries(
    {"type": st.just("detections"), "robot": ROBOTS, "seq": SEQ, "stamp": STAMP, "detections": st.lists(_detection(), max_size=4)},
    optional={
        "frame": st.sampled_from(["robot", "map"]),
        "robot_pose": _pose(),
        "camera": st.fixed_dictionaries({}, optional={"yaw": FINITE, "z": FINITE, "hfov": st.floats(0.01, 6.3), "max_range": st.floats(0.1, 10)}),
    },
)
LOCALIZATION_MESSAGE = st.fixed_dictionaries(
    {"type": st.just("localization"), "robot": ROBOTS, "seq": SEQ, "stamp": STAMP, "pose": _pose()}
)
VALID_SHAPED = DETECTIONS_MESSAGE | LOCALIZATION_MESSAGE
"""Messages with the v1 shape; most are valid (robot names and categories may still be refused)."""


def leaf_paths(value: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """The paths to every scalar in a JSON value."""
    if isinstance(value, dict):
        return [p for key, child in value.items() for p in leaf_paths(child, (*prefix, key))]
    if isinstance(value, list):
        return [p for index, child in enumerate(value) for p in leaf_paths(child, (*prefix, index))]
    return [prefix]


def replaced(value: Any, path: tuple[Any, ...], new: Any) -> Any:
    """A copy of `value` with the scalar at `path` replaced by `new`."""
    if not path:
        return new
    head, rest = path[0], path[1:]
    if isinstance(value, dict):
        return {**value, head: replaced(value[head], rest, new)}
    copy = list(value)
    copy[head] = replaced(value[head], rest, new)
    return copy


@st.composite
def mutated_messages(draw: st.DrawFn) -> Any:
    """A v1-shaped message with one to three fields replaced by wrong values, removed, or added."""
    message: Any = draw(VALID_SHAPED)
    for _ in range(draw(st.integers(1, 3))):
        paths = leaf_paths(message)
        action = draw(st.sampled_from(["replace", "replace", "drop", "add"]))
        path = draw(st.sampled_from(paths))
        if action == "replace" or not path:
            message = replaced(message, path, draw(WRONG))
        elif action == "drop":
            parent = _at(message, path[:-1])
            if isinstance(parent, dict):
                message = replaced(message, path[:-1], {k: v for k, v in parent.items() if k != path[-1]})
        else:
            parent = _at(message, path[:-1])
            if isinstance(parent, dict):
                message = replaced(message, path[:-1], {**parent, draw(st.text(max_size=8)): draw(JSON)})
    return message


def _at(value: Any, path: tuple[Any, ...]) -> Any:
    for key in path:
        value = value[key]
    return value


def numeric_paths(message: dict[str, Any]) -> list[tuple[Any, ...]]:
    """Paths to the float fields of a message (where NaN or an infinity could be smuggled in)."""
    return [p for p in leaf_paths(message) if isinstance(_at(message, p), float) and not isinstance(_at(message, p), bool)]
