"""The `vimantic` command line through its real console script, on an embedded store and against a server."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import httpx
import pytest

from kb import KnowledgeBase
from tests.conftest import RunningServer
from tests.helpers import TWO_ROOMS, detection, detections_message, localization, ndjson
from vimantic.server import bound_socket

VIMANTIC = str(Path(sys.executable).with_name("vimantic"))


def run(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "COLUMNS": "200", "NO_COLOR": "1"}
    return subprocess.run([VIMANTIC, *args], capture_output=True, text=True, timeout=timeout, env=env)


@pytest.fixture
def recording(tmp_path: Path) -> tuple[Path, Path]:
    layout = tmp_path / "layout.json"
    layout.write_text(json.dumps(TWO_ROOMS))
    stream = tmp_path / "stream.ndjson"
    stream.write_bytes(
        ndjson(
            localization(1, 1.0, 1.0),
            detections_message(2, detection(x=0.5)),
            detections_message(3, detection(x=0.5)),
            detections_message(4, detection("chair", x=1.5, y=1.0, size=(0.5, 0.5, 0.9))),
            detections_message(5, detection("chair", x=1.5, y=1.0, size=(0.5, 0.5, 0.9))),
        )
        + b"\n"
    )
    return layout, stream


def test_help_lists_every_command() -> None:
    result = run("--help")
    assert result.returncode == 0
    for command in ("serve", "demo", "simulate", "ingest", "find", "query"):
        assert command in result.stdout


def test_ingest_find_and_query_on_the_embedded_store(tmp_path: Path, recording: tuple[Path, Path]) -> None:
    layout, stream = recording
    data = str(tmp_path / "store")
    ingested = run("ingest", "anto", str(stream), "--layout", str(layout), "--data", data)
    assert ingested.returncode == 0, ingested.stderr
    assert "5 messages stored" in ingested.stdout and "4 detections (4 fused" in ingested.stdout

    found = run("find", "anto", "bottle", "--robot", "r1", "--data", data)
    assert found.returncode == 0, found.stderr
    assert "bottle" in found.stdout and "1.50" in found.stdout  # the bottle at (1.5, 1.0)

    as_json = json.loads(run("find", "anto", "furniture", "--from", "0,0", "--json", "--data", data).stdout)
    assert [c["category"] for c in as_json["candidates"]] == ["chair"]

    none = run("find", "anto", "cup", "--robot", "r1", "--data", data)
    assert none.returncode == 1

    counted = run("query", "anto", "PREFIX vm: <https://w3id.org/vimantic/ontology#> SELECT ?o ?n WHERE { ?o vm:nDetections ?n } ORDER BY ?o", "--data", data)
    assert counted.returncode == 0 and counted.stdout.count("object/") == 2
    asked = run("query", "anto", "ASK { ?s a <https://w3id.org/vimantic/ontology#Toilet> }", "--data", data)
    assert (asked.returncode, asked.stdout.strip()) == (1, "false")


def test_a_query_file_runs_too(tmp_path: Path, recording: tuple[Path, Path]) -> None:
    layout, stream = recording
    data = str(tmp_path / "store")
    run("ingest", "anto", str(stream), "--layout", str(layout), "--data", data)
    query = tmp_path / "q.rq"
    query.write_text("SELECT (COUNT(*) AS ?n) WHERE { ?d a <https://w3id.org/vimantic/ontology#Detection> }")
    result = run("query", "anto", "--file", str(query), "--json", "--data", data)
    assert json.loads(result.stdout)["results"]["bindings"][0]["n"]["value"] == "4"


def test_bad_input_exits_2_with_a_message(tmp_path: Path, recording: tuple[Path, Path]) -> None:
    layout, stream = recording
    data = str(tmp_path / "store")
    missing_map = run("ingest", "nowhere", str(stream), "--data", data)
    assert missing_map.returncode == 2 and "give its --layout" in missing_map.stderr
    broken = tmp_path / "broken.ndjson"
    broken.write_bytes(ndjson(localization(1, 0, 0)) + b"\n{not json\n" + ndjson(localization(2, 0, 0, stamp=float("nan"))) + b"\n")
    result = run("ingest", "anto", str(broken), "--layout", str(layout), "--data", data)
    assert result.returncode == 2
    assert "line 2:" in result.stderr and "line 3:" in result.stderr and "1 messages stored" in result.stdout
    assert run("find", "anto", "bottle", "--data", data).returncode == 2  # neither --robot nor --from
    assert run("find", "anto", "bottel", "--from", "0,0", "--data", data).returncode == 2
    assert run("find", "anto", "bottle", "--from", "zero", "--data", data).returncode == 2
    assert run("query", "anto", "SELEC nothing", "--data", data).returncode == 2
    chatty = run("serve", "--data", data, "--port", "0", "--log-level", "chatty")  # was a KeyError inside uvicorn
    assert chatty.returncode == 2 and "'chatty' is not one of" in chatty.stderr and "Traceback" not in chatty.stderr


def test_commands_run_against_a_server_too(server: RunningServer, recording: tuple[Path, Path]) -> None:
    layout, stream = recording
    assert run("ingest", "anto", str(stream), "--layout", str(layout), "--server", server.url).returncode == 0
    found = json.loads(run("find", "anto", "bottle", "--robot", "r1", "--json", "--server", server.url).stdout)
    assert len(found["candidates"]) == 1
    with server.client() as client:
        assert client.get("/maps/anto/objects").json()["count"] == 2
    queried = run("query", "anto", "SELECT ?r WHERE { ?r a <https://w3id.org/vimantic/ontology#Robot> }", "--json", "--server", server.url)
    assert len(json.loads(queried.stdout)["results"]["bindings"]) == 1
    unreachable = run("find", "anto", "bottle", "--robot", "r1", "--server", "http://127.0.0.1:9")
    assert unreachable.returncode == 2 and "cannot reach" in unreachable.stderr


@dataclass
class Served:
    url: str
    returncode: int | None = None
    logged: str = ""


@contextmanager
def serving(data: Path, log_level: str = "warning") -> Iterator[Served]:
    """`vimantic serve --data DATA` until `/healthz` says it serves the on-disk store; stopped with SIGTERM on leaving,
    after which its exit code and what it logged are known."""
    sock = bound_socket("127.0.0.1", 0)
    port = sock.getsockname()[1]
    sock.close()
    process = subprocess.Popen([VIMANTIC, "serve", "--data", str(data), "--port", str(port), "--log-level", log_level],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    served = Served(f"http://127.0.0.1:{port}")
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                if httpx.get(served.url + "/healthz", timeout=1).json()["store"] == "disk":
                    break
            except httpx.TransportError:
                if time.monotonic() > deadline or process.poll() is not None:
                    raise
                time.sleep(0.05)
        yield served
    finally:
        process.terminate()
        _, served.logged = process.communicate(timeout=30)
        served.returncode = process.returncode


def test_serve_runs_the_api_over_an_on_disk_store_that_keeps_the_map(tmp_path: Path) -> None:
    data = tmp_path / "store"
    with serving(data) as served:
        assert httpx.put(served.url + "/maps/anto", json=TWO_ROOMS).status_code == 201
        assert httpx.post(served.url + "/maps/anto/ingest", json=[detections_message(1, detection()), detections_message(2, detection())]).json()["accepted"] == 2
    assert served.returncode == 0
    reopened = KnowledgeBase.open(data)
    assert reopened.select("SELECT (COUNT(*) AS ?n) WHERE { ?o <https://w3id.org/vimantic/ontology#nDetections> 2 }")[0]["n"] == 1
    reopened.close()


def _serve_until_up_then_stop(data: Path) -> str:
    """Run `vimantic serve --log-level info` until `/healthz` answers, stop it with SIGTERM; returns what it logged."""
    with serving(data, "info") as served:
        pass
    assert served.returncode == 0, served.logged
    return served.logged


def test_serve_logs_its_start_up_and_a_restart_reads_the_kept_t_box_closure(tmp_path: Path) -> None:
    first = _serve_until_up_then_stop(tmp_path / "store")
    assert "reasoning.tbox: closing the T-box with owlrl" in first
    assert "kb.store: loading the vimantic T-box" in first
    assert list((tmp_path / "store.cache").glob("tbox-closure-*.json"))
    second = _serve_until_up_then_stop(tmp_path / "store")
    assert "reasoning.tbox: read the T-box closure from" in second
    assert "closing the T-box with owlrl" not in second and "loading the vimantic T-box" not in second


def test_serve_refuses_a_store_in_use(tmp_path: Path) -> None:
    store = KnowledgeBase.open(tmp_path / "store")
    try:
        result = run("serve", "--data", str(tmp_path / "store"), "--port", "0")
    finally:
        store.close()
    assert result.returncode == 2 and "in use by another process" in result.stderr
