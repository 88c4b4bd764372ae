"""The benchmarks' floor (`bench/ack_floor.py`) stores what it claims, so that what it measures is the cost of
vimantic's statements: each frame, its detections with their links, each object's count and the robot's pose."""

from __future__ import annotations

import asyncio
from pathlib import Path

from pyoxigraph import Store

from bench.overload import swarm
from bench.server_process import ServerProcess

VM = "https://w3id.org/vimantic/ontology#"


def test_the_store_floor_commits_each_frame_before_its_ack_and_keeps_counts_exact(tmp_path: Path) -> None:
    with ServerProcess(tmp_path / "store", program=("bench.ack_floor", "--mode", "store")) as floor:
        result = asyncio.run(swarm(floor.url, "m", robots=2, messages=20, rate_hz=50.0, prefix="r"))
    assert result.errors == []
    assert {robot: len(seqs) for robot, seqs in result.acknowledged.items()} == {"r-0": 20, "r-1": 20}
    store = Store(str(tmp_path / "store"))
    # 40 frames of 3 detections: 6 statements each, 3 objects per robot with a count, 3 pose statements per robot.
    assert len(store) == 40 * 6 + 120 * 6 + 6 + 6
    counts = [int(row["n"].value) for row in store.query(f"SELECT ?n WHERE {{ GRAPH ?g {{ ?o <{VM}nDetections> ?n }} }}")]
    assert counts == [20] * 6
    linked = store.query(f"SELECT (COUNT(*) AS ?n) WHERE {{ GRAPH ?g {{ ?d <{VM}isPartOf> ?o }} }}")
    assert int(next(iter(linked))["n"].value) == 120


def test_the_ack_floor_answers_every_frame(tmp_path: Path) -> None:
    with ServerProcess(tmp_path / "store", program=("bench.ack_floor", "--mode", "ack")) as floor:
        result = asyncio.run(swarm(floor.url, "m", robots=3, messages=10, rate_hz=50.0, prefix="r"))
    assert result.errors == [] and sum(len(seqs) for seqs in result.acknowledged.values()) == 30
    assert not (tmp_path / "store").exists()
