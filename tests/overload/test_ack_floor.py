"""The benchmarks' floor (`bench/ack_floor.py`) stores what it claims, so that what it measures is the cost of
vimantic's statements: each frame, its detections with their links, each object's count and the robot's pose."""

from __future__ import annotations

import asyncio
import time
from pathlib import Path

import httpx
from pyoxigraph import NamedNode, Store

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


def test_the_entailed_floor_also_commits_each_frames_entailments_into_the_inferred_graph(tmp_path: Path) -> None:
    with ServerProcess(tmp_path / "store", program=("bench.ack_floor", "--mode", "entailed")) as floor:
        result = asyncio.run(swarm(floor.url, "m", robots=2, messages=20, rate_hz=50.0, prefix="r"))
        stats = httpx.get(floor.url + "/stats", timeout=10).json()
    assert result.errors == []
    # Its account of the committer counts every statement it handed the store (the replaced counts and times twice).
    assert stats["commits"] >= 1 and stats["commit_cpu_s"] > 0
    assert stats["statements"] >= (40 * 6 + 120 * 6 + 6 + 6) + 40 * (2 + 3 * 8)
    assert sum(len(seqs) for seqs in result.acknowledged.values()) == 40
    store = Store(str(tmp_path / "store"))
    inferred = NamedNode("https://w3id.org/vimantic/map/bench/inferred")
    asserted = NamedNode("https://w3id.org/vimantic/map/bench")
    # The same asserted statements as the store floor; 40 frames × (2 + 3 detections × 8) entailments beside them.
    assert len(list(store.quads_for_pattern(None, None, None, asserted))) == 40 * 6 + 120 * 6 + 6 + 6
    assert len(list(store.quads_for_pattern(None, None, None, inferred))) == 40 * (2 + 3 * 8)
    formed = store.query(f"SELECT (COUNT(*) AS ?n) WHERE {{ GRAPH {inferred} {{ ?o <{VM}isFormedBy> ?d }} GRAPH {asserted} {{ ?d <{VM}isPartOf> ?o }} }}")
    assert int(next(iter(formed))["n"].value) == 120  # each inverse link mirrors an asserted one


def test_the_aside_floor_writes_every_entailment_bulk_loaded_or_with_the_next_group(tmp_path: Path) -> None:
    program = ("bench.ack_floor", "--mode", "aside", "--bulk-threshold", "200")
    with ServerProcess(tmp_path / "store", program=program) as floor:
        result = asyncio.run(swarm(floor.url, "m", robots=2, messages=20, rate_hz=50.0, prefix="r"))
        deadline = time.monotonic() + 20
        while (stats := httpx.get(floor.url + "/stats", timeout=10).json())["entailments"] < 40 * 26 and time.monotonic() < deadline:
            time.sleep(0.05)  # its acknowledgements do not wait for the entailments
    assert result.errors == [] and sum(len(seqs) for seqs in result.acknowledged.values()) == 40
    assert stats["entailments"] == 40 * (2 + 3 * 8) and stats["bulk_loads"] >= 1
    assert 0 < stats["bulk_statements"] <= stats["entailments"]
    store = Store(str(tmp_path / "store"))
    inferred = NamedNode("https://w3id.org/vimantic/map/bench/inferred")
    assert len(set(store.quads_for_pattern(None, None, None, inferred))) == 40 * (2 + 3 * 8)


def test_the_ack_floor_answers_every_frame(tmp_path: Path) -> None:
    with ServerProcess(tmp_path / "store", program=("bench.ack_floor", "--mode", "ack")) as floor:
        result = asyncio.run(swarm(floor.url, "m", robots=3, messages=10, rate_hz=50.0, prefix="r"))
    assert result.errors == [] and sum(len(seqs) for seqs in result.acknowledged.values()) == 30
    assert not (tmp_path / "store").exists()
