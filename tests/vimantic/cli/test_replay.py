"""`vimantic replay` end to end against a real server, and its pacing measured on a fake clock."""

from __future__ import annotations

import asyncio
import json
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
import typer
from pyoxigraph import NamedNode
from typer.testing import CliRunner

from kb.iris import MapIris
from tests.helpers import detection, detections_message, layout, localization
from tests.vimantic.live_server import LiveServer, after_ingests, store_counts
from vimantic.cli import app
from vimantic.cli import commands  # noqa: F401  (registers the commands)
from vimantic.cli.replay import parse_rate
from vimantic.client.replay import Replay, read_stream
from vimantic.service import Service
from vimantic.simulator import generate


@pytest.fixture
def live(service: Service) -> Iterator[LiveServer]:
    server = LiveServer(service).start()
    yield server
    server.stop()


@pytest.fixture
def recording(tmp_path: Path) -> tuple[Path, Path, list[dict[str, Any]]]:
    """A two-robot simulator stream (about 400 messages) and its layout, as `vimantic simulate` writes them."""
    simulation = generate(0, robots=2, duration=20.0)
    stream, layout_file = tmp_path / "stream.ndjson", tmp_path / "layout.json"
    stream.write_text("".join(json.dumps(m) + "\n" for m in simulation.messages))
    layout_file.write_text(json.dumps(simulation.layout))
    return stream, layout_file, simulation.messages


@dataclass
class Outcome:
    exit_code: int
    output: str
    """Everything printed, with rich's line wrapping undone."""


def invoke(*args: str) -> Outcome:
    result = CliRunner().invoke(app, ["replay", *args])
    return Outcome(result.exit_code, " ".join(result.output.split()))


def robot_frames(service: Service, map_id: str) -> dict[str, int]:
    rows = service.kb.select(
        "PREFIX vm: <https://w3id.org/vimantic/ontology#> PREFIX prov: <http://www.w3.org/ns/prov#> "
        "PREFIX rdfs: <http://www.w3.org/2000/01/rdf-schema#> "
        "SELECT ?graph ?name (COUNT(?f) AS ?n) WHERE { GRAPH ?graph { ?f a vm:Frame ; prov:wasAttributedTo ?r . ?r rdfs:label ?name } } "
        "GROUP BY ?graph ?name",
        {"graph": NamedNode(MapIris.of(map_id).graph)},
    )
    return {row["name"]: row["n"] for row in rows}


def test_replay_with_the_server_restarted_midway_stores_every_detection_once(
    live: LiveServer, recording: tuple[Path, Path, list[dict[str, Any]]]
) -> None:
    stream, layout_file, messages = recording
    restarted = after_ingests(live.service, 120, live.restart)
    result = invoke(str(stream), "--server", live.url, "--layout", str(layout_file), "--rate", "max")
    restarted.join(30)
    assert result.exit_code == 0, result.output
    detections = sum(len(m.get("detections", [])) for m in messages)
    assert f"{len(messages)} sent, {len(messages)} acknowledged" in result.output
    reconnects = re.search(r"; (\d+) reconnects \((\d+) resent\)", result.output)
    assert reconnects is not None and int(reconnects.group(1)) >= 1  # it lost its connections, and resumed
    counts = store_counts(live.service, "sim-0")
    assert counts["frames"] == len(messages) and counts["detections"] == detections
    assert counts["linked"] == counts["counted"]  # no detection fused twice
    again = invoke(str(stream), "--server", live.url, "--map", "sim-0", "--rate", "max")
    assert again.exit_code == 0 and f"({len(messages)} duplicates)" in again.output
    assert store_counts(live.service, "sim-0") == counts


def test_replay_filters_one_robots_messages(live: LiveServer, recording: tuple[Path, Path, list[dict[str, Any]]]) -> None:
    stream, layout_file, messages = recording
    result = invoke(str(stream), "--server", live.url, "--layout", str(layout_file), "--rate", "max", "--robot", "robot-2")
    assert result.exit_code == 0, result.output
    assert robot_frames(live.service, "sim-0") == {"robot-2": sum(1 for m in messages if m["robot"] == "robot-2")}
    nobody = invoke(str(stream), "--server", live.url, "--map", "sim-0", "--robot", "robot-9")
    assert nobody.exit_code == 2 and "no messages of robot 'robot-9'" in nobody.output


class FakeClock:
    """Time that passes only when the replay waits, and a record of when it asked to wake up."""

    def __init__(self) -> None:
        self.time = 500.0
        self.wakeups: list[float] = []

    def now(self) -> float:
        return self.time

    async def sleep_until(self, when: float) -> None:
        self.wakeups.append(round(when - 500.0, 9))
        self.time = max(self.time, when)


def test_replay_keeps_the_stamps_timing_scaled_by_the_rate(live: LiveServer, tmp_path: Path) -> None:
    live.service.ingestion.put_map("anto", layout()).result()
    stream = tmp_path / "stream.ndjson"
    stamps = [1000.0, 1000.5, 1001.0, 1004.0, 1004.0]
    messages = [localization(1, 1.0, 1.0, stamp=stamps[0])] + [
        detections_message(seq, detection(), stamp=stamp) for seq, stamp in enumerate(stamps[1:], start=2)
    ]
    stream.write_text("\n".join(json.dumps(m) for m in messages))
    lines, unreadable = read_stream(stream)
    assert unreadable == []

    def replay(rate: float | None) -> tuple[FakeClock, Any]:
        clock = FakeClock()
        totals = asyncio.run(Replay(live.url, "anto", rate=rate, clock=clock).run(lines))
        return clock, totals

    clock, totals = replay(2.0)
    assert clock.wakeups == [0.0, 0.25, 0.5, 2.0, 2.0]
    assert totals.seconds == 2.0 and totals.acked == 5 and totals.duplicates == 0 and totals.detections == 4
    clock, _ = replay(0.5)
    assert clock.wakeups == [0.0, 1.0, 2.0, 8.0, 8.0]
    clock, totals = replay(None)
    assert clock.wakeups == [] and totals.duplicates == 5


def test_refused_and_unreadable_lines_are_reported_with_exit_2(live: LiveServer, tmp_path: Path) -> None:
    live.service.ingestion.put_map("anto", layout()).result()
    stream = tmp_path / "stream.ndjson"
    stream.write_text(
        "\n".join(
            [
                json.dumps(localization(1, 1.0, 1.0)),
                "{not json",
                json.dumps(detections_message(2, detection(score=7.0))),
                json.dumps([1, 2]),
                json.dumps(detections_message(3, detection())),
            ]
        )
    )
    result = invoke(str(stream), "--server", live.url, "--map", "anto", "--rate", "max")
    assert result.exit_code == 2
    assert "3 sent, 2 acknowledged (0 duplicates), 1 refused" in result.output and "2 unreadable lines" in result.output
    assert "line 2:" in result.output and "line 3:" in result.output and "line 4:" in result.output
    assert store_counts(live.service, "anto")["frames"] == 2


def test_an_unknown_map_or_a_missing_map_option_exits_2(live: LiveServer, recording: tuple[Path, Path, list[dict[str, Any]]]) -> None:
    stream, _, _ = recording
    unknown = invoke(str(stream), "--server", live.url, "--map", "nowhere")
    assert unknown.exit_code == 2 and "there is no map 'nowhere'" in unknown.output
    missing = invoke(str(stream), "--server", live.url)
    assert missing.exit_code == 2 and "--map" in missing.output
    assert invoke(str(stream), "--server", live.url, "--map", "x", "--rate", "fast").exit_code == 2


def test_a_service_that_does_not_come_back_ends_the_replay_with_exit_1(
    live: LiveServer, recording: tuple[Path, Path, list[dict[str, Any]]]
) -> None:
    stream, layout_file, messages = recording
    stopped = after_ingests(live.service, 50, live.stop)
    result = invoke(str(stream), "--server", live.url, "--layout", str(layout_file), "--rate", "max", "--give-up-after", "0.5")
    stopped.join(30)
    assert result.exit_code == 1, result.output
    assert "giving up" in result.output
    summary = re.search(r"(\d+) sent, (\d+) acknowledged .* (\d+) unacknowledged", result.output)
    assert summary is not None, result.output
    sent, acknowledged, unacknowledged = map(int, summary.groups())
    # 50 batches were committed before the stop, but acks still in flight die with the server: at least one came.
    assert 1 <= acknowledged < len(messages) and unacknowledged == sent - acknowledged > 0


@pytest.mark.parametrize(("text", "rate"), [("max", None), ("MAX", None), ("1.0", 1.0), ("2.5", 2.5)])
def test_rates_are_max_or_a_positive_speed_up(text: str, rate: float | None) -> None:
    assert parse_rate(text) == rate


@pytest.mark.parametrize("text", ["0", "-1", "fast", "nan", "inf"])
def test_other_rates_are_usage_errors(text: str) -> None:
    with pytest.raises(typer.BadParameter, match="positive number or 'max'"):
        parse_rate(text)
