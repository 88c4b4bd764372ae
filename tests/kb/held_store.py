"""A real pyoxigraph store wrapped so that a test can hold a commit inside it, or make one fail (the writer's tests)."""

from __future__ import annotations

import threading
from typing import Any

from pyoxigraph import Store

WAIT = 10.0
"""Seconds a test waits for a held commit to be entered or released."""


class HeldStore:
    """A store whose next `update` waits for `release` (and fails when `fail` is set), counting bulk loads."""

    def __init__(self) -> None:
        self.store = Store()
        self.holding = threading.Event()
        self.entered = threading.Event()
        self.released = threading.Event()
        self.fail = False
        self.bulk_loads = 0

    def hold(self) -> None:
        self.holding.set()
        self.entered.clear()
        self.released.clear()

    def update(self, text: str) -> None:
        if self.holding.is_set():
            self.holding.clear()
            self.entered.set()
            assert self.released.wait(WAIT)
            if self.fail:
                self.fail = False
                raise OSError("disk full")
        self.store.update(text)

    def bulk_load(self, *args: Any, **kwargs: Any) -> None:
        self.bulk_loads += 1
        self.store.bulk_load(*args, **kwargs)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.store, name)
