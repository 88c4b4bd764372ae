"""The SIGKILL durability run at length (`make fuzz` only): more kills, a longer stream, other seeds."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.durability.test_sigkill import run_kill_cycles
from tests.fuzz.profiles import long_run

pytestmark = [pytest.mark.fuzz, pytest.mark.durability]


@long_run()
@pytest.mark.timeout(1800)
@pytest.mark.parametrize("seed", [21, 34])
def test_many_sigkills_over_a_long_stream_lose_and_duplicate_nothing(tmp_path: Path, seed: int) -> None:
    run_kill_cycles(tmp_path, seed=seed, kills=12, frames=8_000)
