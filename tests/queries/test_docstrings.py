"""The examples in the task queries' docstrings run and say what they show."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = [
    "queries.boxes",
    "queries.evidence",
    "queries.explain",
    "queries.navigation.occupancy",
    "queries.navigation.rooms",
    "vimantic.plugins",
]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name: str) -> None:
    result = doctest.testmod(importlib.import_module(name))
    assert result.attempted > 0 and result.failed == 0
