"""One real server per test module, with a write token and the two seeded maps (see `tests.security.routes`).

Module-scoped because the security tests send hundreds of refused requests: each test compares the store before
and after its own requests, so they need no fresh store, only one that nothing refused has changed.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.conftest import RunningServer, start_server
from tests.security.routes import TOKEN, seed
from vimantic.config import Settings
from vimantic.service import Service

LIMITS = {"max_body_bytes": 64 * 1024, "ws_max_frame_bytes": 16 * 1024}


@pytest.fixture(scope="module")
def secured(tmp_path_factory: pytest.TempPathFactory) -> Iterator[RunningServer]:
    settings = Settings(token=TOKEN, **LIMITS)  # type: ignore[arg-type]
    with Service.open(tmp_path_factory.mktemp("security") / "store") as service:
        uv, thread, url = start_server(service, settings)
        running = RunningServer(url=url, service=service, settings=settings)
        seed(running)
        yield running
        uv.should_exit = True
        thread.join(10)
