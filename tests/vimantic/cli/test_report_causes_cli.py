"""`vimantic report MAP GT.json` on the embedded store: the table of where the errors come from, and `--json`."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

import vimantic.cli.commands  # noqa: F401  (registers the commands)
from tests.queries.error_houses import TRUTH, furnish
from vimantic.cli import app
from vimantic.service import Service


def test_report_prints_a_table_of_causes_and_the_full_json(tmp_path: Path) -> None:
    store = tmp_path / "store"
    with Service.open(store) as service:
        furnish(service)
    truth = tmp_path / "gt.json"
    odd = [{**o, "id": "tv[/]0"} if o["id"] == "tv_0" else o for o in TRUTH["objects"]]  # rich markup in an id stays text
    truth.write_text(json.dumps({**TRUTH, "objects": odd}), encoding="utf-8")
    runner = CliRunner()
    result = runner.invoke(app, ["report", "errs", str(truth), "--data", str(store)], env={"COLUMNS": "250"})
    assert result.exit_code == 0, result.output
    out = result.output
    assert "where the errors come from (distance criterion)" in out
    assert "4 wrong by cause: confusion 1, duplicate 1, misplaced 1, phantom 1" in out
    assert "8 undetected by cause: never-seen 2, below-threshold 1, confusion 1, filtered 1, merged 1, misplaced 1, removed 1" in out
    assert "a phantom: seen by one robot only (r1), 3 times" in out and "#5 vase" in out
    assert "seen 4 times but filtered: low score (3), too far (1)" in out and "r1 3, r3 1" in out
    assert "fused into #2, a couch" in out and "tv[/]0 (tv)" in out and "never seen" in out
    result = runner.invoke(app, ["report", "errs", str(truth), "--data", str(store), "--json"], env={"COLUMNS": "250"})
    answer = json.loads(result.output)
    assert result.exit_code == 0 and answer["distance"]["wrong"] == 4
    assert answer["errors"]["causes"]["false_negatives"]["never-seen"] == 2 and len(answer["errors"]["false_negatives"]) == 8
