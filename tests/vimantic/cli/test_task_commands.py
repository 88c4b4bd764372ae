"""The task commands on the embedded store (`--data`): find, path, grid, choose-robot, review, report."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from typer.testing import CliRunner

import vimantic.cli.commands  # noqa: F401  (registers the commands)
from tests.conftest import upstream_file
from tests.queries.houses import BATHS_AND_BEDS, House
from vimantic.cli import app
from vimantic.service import Service

runner = CliRunner()


@pytest.fixture
def store(tmp_path: Path) -> Path:
    path = tmp_path / "store"
    with Service.open(path) as service:
        house = House(service, "flat", BATHS_AND_BEDS)
        house.place("sink", 8.5, 1.5, 0.8, size=(0.5, 0.4, 0.2))
        house.place("bottle", 7.0, 10.5)
        house.robot("r1", 5.0, 11.0)
        house.robot("r2", 2.0, 1.0)
        House(service, "h20", {"rooms": [], "doors": []})
    return path


def run(*args: str) -> tuple[int, str]:
    result = runner.invoke(app, list(args), env={"COLUMNS": "200"})
    return result.exit_code, result.output


def test_find_prints_candidates_or_places_and_exits_by_outcome(store: Path) -> None:
    code, out = run("find", "flat", "bottle", "--robot", "r2", "--data", str(store))
    assert code == 0 and "bath_far" in out and "paths over rooms" in out
    code, out = run("find", "flat", "toothbrush", "--robot", "r2", "--data", str(store), "--json")
    answer = json.loads(out)
    assert code == 1 and answer["candidates"] == [] and answer["places"]
    code, out = run("find", "flat", "bottle", "--data", str(store))
    assert code == 2 and "exactly one of --robot" in out


def test_grid_and_path_commands_on_house20(store: Path) -> None:
    code, out = run("grid", "h20", str(upstream_file("ViMantic_House20.yaml")), "--robot-radius", "0.25", "--data", str(store))
    assert code == 0 and "800×800" in out and "8506 free cells" in out
    code, out = run("path", "h20", "--from=-4.475,0.075", "--to=-0.725,0.875", "--data", str(store))
    assert code == 0 and "over grid" in out
    code, out = run("path", "h20", "--from=-4.475,0.075", "--to=-0.725,0.875", "--robot-radius", "0.3", "--data", str(store))
    assert code == 1 and "unreachable" in out
    code, out = run("grid", "h20", str(upstream_file("ViMantic_House20.pgm")), "--data", str(store))
    assert code == 2


def test_choose_robot_and_review_commands(store: Path) -> None:
    code, out = run("choose-robot", "flat", "--room-category", "bathroom", "--category", "sink", "--near", "bedroom", "--data", str(store))
    assert code == 0 and "chosen: r2" in out and "bath_near" in out
    code, out = run("choose-robot", "flat", "--room-category", "kitchen", "--data", str(store))
    assert code == 1 and "chosen: none" in out
    code, out = run("choose-robot", "flat", "--room-category", "bathroom", "--dispatch", "--data", str(store))
    assert code == 1 and "goal not sent" in out  # no robot is connected to an embedded store
    code, out = run("review", "flat", "--max-score", "0.95", "--data", str(store))
    assert code == 0 and "sink" in out


def test_report_command_with_ground_truth_and_svg(store: Path, tmp_path: Path) -> None:
    truth = tmp_path / "gt.json"
    truth.write_text(json.dumps({"map": "flat", "objects": [
        {"id": "sink_0", "category": "sink", "position": {"x": 8.5, "y": 1.5, "z": 0.8}, "yaw": 0, "size": {"x": 0.5, "y": 0.4, "z": 0.2}},
        {"id": "bed_0", "category": "bed", "position": {"x": 2, "y": 2, "z": 0.3}, "yaw": 0, "size": {"x": 2, "y": 1.6, "z": 0.6}},
    ]}))
    plot = tmp_path / "plot.svg"
    code, out = run("report", "flat", str(truth), "--svg", str(plot), "--data", str(store), "--json")
    answer = json.loads(out)
    # map objects: sink, bottle (γ = 2); right: the sink; wrong: the bottle; undetected: the bed
    assert code == 0 and (answer["distance"]["right"], answer["distance"]["wrong"], answer["distance"]["undetected"]) == (1, 1, 1)
    assert answer["distance"]["precision"] == 0.5 and answer["distance"]["recall"] == 0.5
    assert ET.parse(plot).getroot().tag == "{http://www.w3.org/2000/svg}svg"
    code, out = run("report", "flat", "--against", "flat", "--data", str(store))
    assert code == 0 and "against map flat" in out
    code, out = run("report", "flat", "--data", str(store))
    assert code == 2 and "GT.json or --against" in out
