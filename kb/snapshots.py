"""Read-only snapshots of an on-disk store, for query workers in other processes.

pyoxigraph has no way to cancel a running query, and RocksDB lets one process write a directory. Opening
the live directory read-only from another process while this one writes it is undefined behaviour
(pyoxigraph's `Store.read_only` documentation), and the secondary mode that would have allowed it was
removed in Oxigraph 0.5 (oxigraph/oxigraph#964). What is safe and cheap is a RocksDB checkpoint:
`Store.backup` hard-links the immutable SST files into a new directory (about 20 ms on a 1M-triple store
on this machine, whatever its size), which another process opens read-only and nobody writes.

A snapshot is taken when a query arrives and the writer committed since the last one, so a query sees every
write acknowledged before it started; queries that arrive while one is being taken share it. After a write,
RocksDB flushes its memtables first: on this machine a snapshot of a 1M-triple store takes 12-23 ms with
nothing to flush and 80-190 ms after a write (`bench/bench_sparql.py`). Old snapshots are deleted once no
worker holds them.
"""

from __future__ import annotations

import logging
import shutil
import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from pyoxigraph import Store

from kb.errors import StoreUnavailable

log = logging.getLogger(__name__)


@dataclass(eq=False)
class Snapshot:
    path: Path
    generation: int
    holders: int = 0


class Snapshots:
    """Checkpoints of `store` (whose directory is `store_path`) in a sibling directory `<name>.snapshots`.

    Args:
        store: the open read-write store.
        store_path: its directory (snapshots must be on the same file system for hard links).
        generation: a number that changes whenever a write was committed (the writer's commit count).
    """

    def __init__(self, store: Store, store_path: Path, generation: Callable[[], int]) -> None:
        self._store = store
        self._generation = generation
        self.root = store_path.parent / f"{store_path.name}.snapshots"
        shutil.rmtree(self.root, ignore_errors=True)  # left by a process that did not stop cleanly
        self.root.mkdir(parents=True)
        self._lock = threading.Lock()
        self._latest: Snapshot | None = None
        self._all: list[Snapshot] = []
        self._count = 0
        self.taken = 0

    def current(self) -> Snapshot:
        """A snapshot holding at least every write committed before this call, held for the caller.

        Release it with `release` once the worker that uses it has moved on (or died).
        """
        # Read before waiting for the lock: a snapshot another query started after this moment holds every
        # write this query must see, so queries arriving during a snapshot share it instead of taking another.
        wanted = self._generation()
        with self._lock:
            latest = self._latest
            if latest is None or latest.generation < wanted:
                generation = self._generation()
                self._count += 1
                path = self.root / str(self._count)
                try:
                    self._store.backup(str(path))
                except OSError as error:
                    raise StoreUnavailable(f"cannot take a snapshot of the store for queries: {error}") from error
                latest = self._latest = Snapshot(path, generation)
                self._all.append(latest)
                self.taken += 1
                self._sweep()
            latest.holders += 1
            return latest

    def release(self, snapshot: Snapshot) -> None:
        with self._lock:
            snapshot.holders -= 1
            self._sweep()

    def _sweep(self) -> None:
        for snapshot in [s for s in self._all if s is not self._latest and s.holders <= 0]:
            self._all.remove(snapshot)
            shutil.rmtree(snapshot.path, ignore_errors=True)

    def close(self) -> None:
        with self._lock:
            self._all.clear()
            self._latest = None
            shutil.rmtree(self.root, ignore_errors=True)
