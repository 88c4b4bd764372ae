"""`python -m tests.durability.crash_after_bulk_load serve ...`: `vimantic serve` that SIGKILLs itself right
after its Nth bulk load, before the transaction that commits the frames of those detections.

It puts a real SIGKILL exactly into the one window a random kill rarely hits: the writer (`kb.writer`) bulk-loads
a large batch of appended statements, then commits the rest in a transaction. Nothing else changes: the store,
the writer and the service are the real ones; only the writer's handle on the store is wrapped.

N is `VIMANTIC_TEST_SIGKILL_AFTER_BULK_LOAD` (default 1).
"""

from __future__ import annotations

import os
import signal
from typing import Any

from kb import writer

ENVIRONMENT = "VIMANTIC_TEST_SIGKILL_AFTER_BULK_LOAD"


class KillAfterBulkLoads:
    """A pyoxigraph store whose Nth `bulk_load` is followed by SIGKILL of this process."""

    def __init__(self, store: Any, count: int) -> None:
        self._store = store
        self._left = count

    def bulk_load(self, *args: Any, **kwargs: Any) -> None:
        self._store.bulk_load(*args, **kwargs)
        self._left -= 1
        if self._left == 0:
            os.kill(os.getpid(), signal.SIGKILL)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._store, name)


def main() -> None:
    count = int(os.environ.get(ENVIRONMENT, "1"))
    real_init = writer.Writer.__init__

    def init(self: writer.Writer, store: Any, **options: Any) -> None:
        real_init(self, KillAfterBulkLoads(store, count), **options)

    writer.Writer.__init__ = init  # type: ignore[method-assign]
    from vimantic.cli import main as cli

    cli()


if __name__ == "__main__":
    main()
