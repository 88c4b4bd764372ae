"""`vimantic refuse MAP [--mode]` through the console script, on an embedded store and against a server."""

from __future__ import annotations

import json
from pathlib import Path

from tests.conftest import RunningServer
from tests.helpers import TWO_ROOMS, detection, detections_message, ndjson
from tests.vimantic.cli.test_cli import run


def recording(tmp_path: Path) -> tuple[Path, Path]:
    layout = tmp_path / "layout.json"
    layout.write_text(json.dumps(TWO_ROOMS))
    stream = tmp_path / "stream.ndjson"
    chair = detection("chair", x=1.5, y=1.0, size=(0.5, 0.5, 0.9))
    stream.write_bytes(ndjson(*(detections_message(i, chair) for i in range(1, 4)), detections_message(4, detection("cup", x=2.8))) + b"\n")
    return layout, stream


def test_refuse_on_the_embedded_store_switches_the_mode_and_reports(tmp_path: Path) -> None:
    layout, stream = recording(tmp_path)
    data = str(tmp_path / "store")
    assert run("ingest", "anto", str(stream), "--layout", str(layout), "--data", data).returncode == 0
    paper = run("refuse", "anto", "--mode", "paper", "--json", "--data", data)
    assert paper.returncode == 0, paper.stderr
    answer = json.loads(paper.stdout)
    assert answer["mode"] == "paper" and answer["filtered"] == {"too-far": 1} and answer["relinked"] == 1  # the cup, 2.8 m off
    again = run("refuse", "anto", "--data", data)
    assert again.returncode == 0 and "re-fused in paper mode" in again.stdout and "0 detections relinked" in again.stdout


def test_refuse_against_a_server_and_its_errors(server: RunningServer, tmp_path: Path) -> None:
    with server.client() as client:
        client.put("/maps/anto", json=TWO_ROOMS).raise_for_status()
    done = run("refuse", "anto", "--server", server.url)
    assert done.returncode == 0 and "re-fused in default mode" in done.stdout
    unknown = run("refuse", "nowhere", "--server", server.url)
    assert unknown.returncode == 2 and "404" in unknown.stderr
    bad = run("refuse", "anto", "--mode", "best", "--server", server.url)
    assert bad.returncode == 2 and "--mode" in bad.stderr
