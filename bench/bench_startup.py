"""Start-up: from launching `vimantic serve` to its first `/healthz` answer, the time robots wait after a restart.

Three ways, alternated in the same run, each on the same on-disk store:
- first start: a new store (the T-box is loaded into it and closed with owlrl);
- restart: the store again, with the T-box closure kept beside it by the previous start (`reasoning.tbox_cache`);
- restart without that file (deleted before each start): what every restart cost before the closure was kept.
The peer of the restart is the restart without the file.
"""

from __future__ import annotations

import shutil
import statistics
import tempfile
import time
from pathlib import Path

from bench.common import Result
from bench.server_process import ServerProcess
from kb.store import cache_dir_of

TOPIC = "startup"


def _start(data: Path) -> float:
    started = time.perf_counter()
    with ServerProcess(data):
        return time.perf_counter() - started


def run(quick: bool) -> list[Result]:
    rounds = 1 if quick else 3
    first, restart, uncached = [], [], []
    with tempfile.TemporaryDirectory(prefix="vimantic-startup-") as tmp:
        for round_ in range(rounds):
            data = Path(tmp) / f"store{round_}"
            first.append(_start(data))
            restart.append(_start(data))
            shutil.rmtree(cache_dir_of(data))
            uncached.append(_start(data))
    restart_s, uncached_s = statistics.median(restart), statistics.median(uncached)
    return [
        Result(TOPIC, f"`vimantic serve` to /healthz, first start on a new store (median of {rounds})", statistics.median(first), "s",
               higher_is_better=False),
        Result(TOPIC, f"restart on the same store, T-box closure kept (median of {rounds})", restart_s, "s",
               peer="restart without the kept closure", peer_value=uncached_s, higher_is_better=False,
               note=f"runs: {', '.join(f'{s:.2f}' for s in restart)} vs {', '.join(f'{s:.2f}' for s in uncached)} s"),
    ]
