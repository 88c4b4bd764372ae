"""With a token, attaching a grid and dispatching a robot are writes: they need it; task reads do not."""

from __future__ import annotations

import base64

import pytest

from tests.conftest import RunningServer
from tests.helpers import TWO_ROOMS
from vimantic.config import Settings

TOKEN = "s3cret"
GRID = {"yaml": "image: m.pgm\nresolution: 0.5\norigin: [0, 0, 0]\n", "pgm_base64": base64.b64encode(b"P5 2 2 255\n\xfe\xfe\xfe\xfe").decode()}


@pytest.fixture
def server_settings() -> Settings:
    return Settings(token=TOKEN)


def test_grid_writes_and_dispatch_need_the_token(server: RunningServer) -> None:
    auth = {"Authorization": f"Bearer {TOKEN}"}
    with server.client() as c:
        assert c.put("/maps/anto", json=TWO_ROOMS, headers=auth).status_code == 201
        assert c.put("/maps/anto/grid", json=GRID).status_code == 401
        assert c.put("/maps/anto/grid", json=GRID, headers=auth).status_code == 200
        assert c.delete("/maps/anto/grid").status_code == 401
        body = {"room_category": "kitchen", "dispatch": True}
        assert c.post("/maps/anto/tasks/choose-robot", json=body).status_code == 401
        assert c.post("/maps/anto/tasks/choose-robot", json={**body, "dispatch": False}).status_code == 200
        assert c.post("/maps/anto/tasks/choose-robot", json=body, headers=auth).status_code == 409  # no robot to send
        assert c.get("/maps/anto/grid").status_code == 200
        assert c.delete("/maps/anto/grid", headers=auth).status_code == 200
