"""Fixtures shared by the whole suite: on-disk stores in temp dirs, a real uvicorn server on a free port."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import httpx
import pytest
import uvicorn

from kb import KnowledgeBase
from vimantic.config import Settings
from vimantic.server import bound_socket, uvicorn_server
from vimantic.service import Service

# pytest-xdist workers export COLUMNS=80, which rich reads once when the CLI's consoles are made; the CLI tests
# give each invocation its own width instead.
os.environ.pop("COLUMNS", None)

UPSTREAM = Path(__file__).resolve().parents[2] / "shared" / "data" / "upstream-vimantic"


def upstream_file(name: str) -> Path:
    """A file of the original ViMantic (read in place, never copied); skips the test when it is absent."""
    path = UPSTREAM / name
    if not path.exists():
        pytest.skip(f"the upstream ViMantic data is not at {UPSTREAM} (../shared beside the checkout); {name} is needed")
    return path


@pytest.fixture
def kb(tmp_path: Path) -> Iterator[KnowledgeBase]:
    """A fresh on-disk store."""
    store = KnowledgeBase.open(tmp_path / "store")
    yield store
    store.close()


@pytest.fixture
def service(tmp_path: Path) -> Iterator[Service]:
    """A fresh service over an on-disk store."""
    with Service.open(tmp_path / "store") as opened:
        yield opened


@dataclass
class RunningServer:
    url: str
    service: Service
    settings: Settings

    def client(self, **options: object) -> httpx.Client:
        return httpx.Client(base_url=self.url, timeout=30.0, **options)  # type: ignore[arg-type]

    def settle(self) -> None:
        """Wait until the live reasoning has followed every change so far (its inferred graphs are written)."""
        if self.service.reasoning is not None:
            self.service.reasoning.settled().result(timeout=30)


def start_server(service: Service, settings: Settings) -> tuple[uvicorn.Server, threading.Thread, str]:
    """Serve the app in a thread on a free loopback port; returns the server, its thread and its URL."""
    sock = bound_socket("127.0.0.1", 0)
    port = sock.getsockname()[1]
    server = uvicorn_server(service, settings, log_level="warning")
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    deadline = time.monotonic() + 20
    while not server.started:
        if time.monotonic() > deadline or not thread.is_alive():
            raise RuntimeError("uvicorn did not start")
        time.sleep(0.01)
    return server, thread, f"http://127.0.0.1:{port}"


@pytest.fixture
def server_settings() -> Settings:
    """Settings for the `server` fixture; override in a test module to change them."""
    return Settings()


@pytest.fixture
def server(service: Service, server_settings: Settings) -> Iterator[RunningServer]:
    """A real uvicorn serving the app over a fresh on-disk store, on a free loopback port."""
    uv, thread, url = start_server(service, server_settings)
    yield RunningServer(url=url, service=service, settings=server_settings)
    uv.should_exit = True
    thread.join(10)


# ------------------------------------------------------------------------- a remote store (issue 5)
@dataclass
class OxigraphServer:
    """An `oxigraph serve` process on a free loopback port over an on-disk directory."""

    url: str
    process: subprocess.Popen  # type: ignore[type-arg]
    location: Path


def oxigraph_binary() -> str:
    """The `oxigraph` CLI of the test environment (pip package `oxigraph`); skips the test when absent."""
    found = shutil.which("oxigraph", path=str(Path(sys.executable).parent)) or shutil.which("oxigraph")
    if found is None:
        pytest.skip("the oxigraph server (pip package 'oxigraph', in the test extra) is not installed")
    return found


def start_oxigraph(location: Path, *extra: str) -> OxigraphServer:
    """Start an Oxigraph server and wait until it answers (it takes ~0.1 s)."""
    sock = bound_socket("127.0.0.1", 0)
    port = sock.getsockname()[1]
    sock.close()  # oxigraph binds it itself; the OS does not hand a just-freed port out again at once
    process = subprocess.Popen(
        [oxigraph_binary(), "serve", "--location", str(location), "--bind", f"127.0.0.1:{port}", *extra],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 20
    while True:
        try:
            httpx.get(f"{url}/query", params={"query": "ASK {}"}, timeout=1.0)
            return OxigraphServer(url, process, location)
        except httpx.TransportError:
            if time.monotonic() > deadline or process.poll() is not None:
                process.kill()
                raise RuntimeError("the oxigraph server did not start") from None
            time.sleep(0.01)


def stop_oxigraph(server: OxigraphServer) -> None:
    server.process.terminate()
    try:
        server.process.wait(10)
    except subprocess.TimeoutExpired:
        server.process.kill()
        server.process.wait(10)


@pytest.fixture
def oxigraph(tmp_path: Path) -> Iterator[OxigraphServer]:
    """A fresh Oxigraph server (on disk in tmp_path), stopped after the test."""
    server = start_oxigraph(tmp_path / "oxigraph")
    yield server
    stop_oxigraph(server)


@pytest.fixture
def remote_kb(oxigraph: OxigraphServer) -> Iterator[KnowledgeBase]:
    """A knowledge base whose store is a fresh Oxigraph server (the `--store URL` backend)."""
    store = KnowledgeBase.remote(oxigraph.url)
    yield store
    store.close()


@pytest.fixture(params=["embedded", "remote"])
def any_kb(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[KnowledgeBase]:
    """A fresh store of each backend in turn: on disk, and in an Oxigraph server."""
    if request.param == "embedded":
        store = KnowledgeBase.open(tmp_path / "store")
        yield store
        store.close()
        return
    server = start_oxigraph(tmp_path / "oxigraph")
    try:
        store = KnowledgeBase.remote(server.url)
        yield store
        store.close()
    finally:
        stop_oxigraph(server)
