"""`vimantic serve --log-level`: the service's own loggers are set as uvicorn's are, once however often it is called."""

from __future__ import annotations

import logging
from collections.abc import Iterator

import pytest

from vimantic.cli.serve import SERVICE_LOGGERS, show_logs


@pytest.fixture
def restored_loggers() -> Iterator[None]:
    saved = {name: (logging.getLogger(name).level, list(logging.getLogger(name).handlers)) for name in SERVICE_LOGGERS}
    yield
    for name, (level, handlers) in saved.items():
        logger = logging.getLogger(name)
        logger.setLevel(level)
        logger.handlers[:] = handlers


@pytest.mark.usefixtures("restored_loggers")
def test_each_layer_logs_from_the_level_given_through_one_handler_however_often_it_is_set() -> None:
    show_logs("info")
    show_logs("warning")
    for name in SERVICE_LOGGERS:
        logger = logging.getLogger(name)
        assert logger.level == logging.WARNING
        assert [h.get_name() for h in logger.handlers].count("vimantic serve") == 1


@pytest.mark.usefixtures("restored_loggers")
def test_uvicorns_trace_level_means_debug_and_an_unknown_one_info() -> None:
    show_logs("trace")
    assert logging.getLogger("reasoning").level == logging.DEBUG
    show_logs("chatty")
    assert logging.getLogger("reasoning").level == logging.INFO
