"""`vimantic ask` and `vimantic find-for` on the embedded store (`--data`), with their exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

import vimantic.cli.commands  # noqa: F401  (registers the commands)
from tests.queries.function_houses import Flat
from vimantic.cli import app
from vimantic.service import Service

runner = CliRunner()


@pytest.fixture
def store(tmp_path: Path) -> Path:
    path = tmp_path / "store"
    with Service.open(path) as service:
        Flat(service)
    return path


def run(*args: str) -> tuple[int, str]:
    result = runner.invoke(app, list(args), env={"COLUMNS": "220"})
    return result.exit_code, result.output


def test_ask_prints_the_interpretation_the_plan_and_the_candidates(store: Path) -> None:
    code, out = run("ask", "flat", "bring me something to drink from", "--robot", "r2", "--no-semantic", "--data", str(store))
    assert code == 0, out
    assert "interpretation" in out and "drinking" in out and "target" in out
    assert "1. find:" in out and "2. go_to:" in out and "3. bring:" in out and "cup" in out and "bottle" in out
    assert "not asked for" in out


def test_ask_json_is_the_apis_answer(store: Path) -> None:
    code, out = run("ask", "flat", "dry my hair", "--robot", "r1", "--no-semantic", "--json", "--data", str(store))
    answer = json.loads(out)
    assert code == 1 and answer["candidates"] == [] and answer["places"]  # no hair drier in the flat: likely places
    assert answer["interpretation"][0]["label"] == "drying hair" and answer["plan"][1]["action"] == "go_to"
    code, out = run("ask", "flat", "heat the meal", "--robot", "r1", "--no-semantic", "--json", "--data", str(store))
    answer = json.loads(out)  # no microwave and no oven in the flat
    assert code == 1 and answer["candidates"] == [] and answer["plan"][1]["action"] in ("go_to", "report")


def test_ask_exit_codes_for_not_understood_and_bad_usage(store: Path) -> None:
    code, out = run("ask", "flat", "fetch the sofaa", "--robot", "r2", "--no-semantic", "--data", str(store))
    assert code == 2 and "not understood" in out and "couch" in out
    code, out = run("ask", "flat", "heat the meal", "--data", str(store))
    assert code == 2 and "exactly one of --robot" in out
    code, out = run("ask", "ghost", "heat the meal", "--robot", "r2", "--data", str(store))
    assert code == 2 and "no map 'ghost'" in out


def test_find_for_prints_candidates_with_their_chain(store: Path) -> None:
    code, out = run("find-for", "flat", "washing", "--robot", "r2", "--data", str(store))
    assert code == 0 and "bath_near" in out and "affords washing (OWL 2 RL cax-sco, cls-hv1)" in out
    code, out = run("find-for", "flat", "drying hair", "--robot", "r2", "--data", str(store))
    assert code == 1 and "likely places" in out
    code, out = run("find-for", "flat", "heeting food", "--robot", "r2", "--data", str(store))
    assert code == 2 and "did you mean: heating food" in out
