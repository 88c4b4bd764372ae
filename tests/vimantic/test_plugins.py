"""Task plugins by entry point: vimantic's own, a tiny one from tests/ made visible as installed, a broken one."""

from __future__ import annotations

import logging
import os
import subprocess
import sys
from importlib.metadata import entry_points
from pathlib import Path

import httpx
import pytest

from tests.conftest import start_server
from tests.helpers import TWO_ROOMS, layout
from vimantic.config import Settings
from vimantic.plugins import BUILTIN, GROUP, Plugin, PluginError, discover
from vimantic.service import Service

REPO = Path(__file__).resolve().parents[2]
ENTRY_POINTS = """[vimantic.plugins]
count-rooms = tests.vimantic.plugin_sample.plugin:PLUGIN
broken = tests.vimantic.plugin_sample.plugin:NOT_THERE
"""


@pytest.fixture
def installed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A `*.dist-info` on sys.path declaring the sample plugin (and a broken one), as `pip install` would leave it."""
    site = tmp_path / "site"
    info = site / "vimantic_sample_plugin-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: vimantic-sample-plugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(ENTRY_POINTS)
    monkeypatch.syspath_prepend(str(site))
    return site


def test_vimantic_declares_its_own_tasks_as_entry_points() -> None:
    declared = {point.name: point.value for point in entry_points(group=GROUP)}
    assert {name: declared.get(name) for name in BUILTIN} == BUILTIN
    names = {plugin.name for plugin in discover()}
    assert set(BUILTIN) <= names


def test_a_plugin_from_tests_is_served_and_a_broken_one_left_out(installed: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    with caplog.at_level(logging.ERROR, logger="vimantic.plugins"):
        plugins = {p.name: p for p in discover()}
    assert "count-rooms" in plugins and "broken" not in plugins
    assert "entry point 'broken'" in caplog.text and "NOT_THERE" in caplog.text
    with Service.open(tmp_path / "store") as service:
        service.ingestion.put_map("anto", layout(TWO_ROOMS)).result()
    local = _cli(installed, "count-rooms", "anto", "--data", str(tmp_path / "store"))  # the embedded store, in-process app
    with Service.open(tmp_path / "store") as service:
        uv, thread, url = start_server(service, Settings())
        try:
            with httpx.Client(base_url=url) as client:
                assert client.get("/maps/anto/tasks/count-rooms").json() == {"map": "anto", "rooms": 2}
                listed = {p["name"]: p for p in client.get("/plugins").json()["plugins"]}
                assert listed["count-rooms"]["routes"] == ["GET /maps/{map_id}/tasks/count-rooms"]
                assert listed["count-rooms"]["commands"] == ["count-rooms"]
                assert listed["find-object"]["routes"] == ["POST /maps/{map_id}/tasks/find-object"]
                assert client.post("/maps/anto/tasks/find-object", json={"category": "bottle", "from": {"x": 1, "y": 1}}).status_code == 200
            remote = _cli(installed, "count-rooms", "anto", "--server", url)
        finally:
            uv.should_exit = True
            thread.join(10)
    for run in (local, remote):
        assert run.returncode == 0, run.stderr
        assert "anto has 2 rooms" in run.stdout


def _cli(site: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), str(REPO)]), "COLUMNS": "200"}
    return subprocess.run([sys.executable, "-m", "vimantic", *args], cwd=REPO, env=env, capture_output=True, text=True, timeout=120)


def test_a_plugin_that_owns_a_missing_query_fails_its_check() -> None:
    plugin = Plugin(name="bad", summary="", queries=("queries/no_such_query",))
    with pytest.raises(PluginError, match="no_such_query"):
        plugin.check()
    with pytest.raises(PluginError, match="module:attribute"):
        Plugin(name="bad", summary="", routers=("no-colon",)).check()
