"""Helpers of the web page's tests: loading a simulated house, opening the page on a map, a tiny grid."""

from __future__ import annotations

import base64
from pathlib import Path
from typing import Any

import httpx

from tests.conftest import RunningServer
from vimantic.simulator import Simulation

ARTIFACTS = Path(__file__).resolve().parents[3] / "test-artifacts"
"""Screenshots land here (gitignored)."""
INGEST_CHUNK = 500


def load_simulation(client: httpx.Client, simulation: Simulation) -> str:
    """PUT the simulated layout and ingest its whole stream; returns the map id."""
    map_id = simulation.layout["map"]
    assert client.put(f"/maps/{map_id}", json=simulation.layout).status_code == 201
    messages = simulation.messages
    for start in range(0, len(messages), INGEST_CHUNK):
        answer = client.post(f"/maps/{map_id}/ingest", json=messages[start : start + INGEST_CHUNK])
        assert answer.status_code == 200, answer.text
    return map_id


def open_map(page: Any, server: RunningServer, map_id: str) -> None:
    """Open the page on a map and wait until it is live and has read and drawn all of the map once."""
    page.goto(f"{server.url}/#map={map_id}")
    page.wait_for_selector("#live-state[data-state=live]")
    page.wait_for_function("([m]) => document.body.dataset.loaded === m", arg=[map_id])


GRID_YAML = "image: tiny.pgm\nresolution: 0.5\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"


def tiny_grid() -> dict[str, object]:
    """A 3 × 2 map_server grid (`PUT /maps/{map}/grid` body): top row occupied, free, unknown; bottom row free."""
    pgm = b"P5\n3 2\n255\n" + bytes([0, 254, 205, 254, 254, 254])
    return {"yaml": GRID_YAML, "pgm_base64": base64.b64encode(pgm).decode()}
