"""`vimantic export` / `vimantic import` through the console script (embedded store and --server), and
`vimantic serve --store URL` keeping the maps in an Oxigraph server."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest

from ingest import Ingestion, parse_body
from kb import KnowledgeBase
from tests.conftest import OxigraphServer, RunningServer
from tests.helpers import TWO_ROOMS, detection, detections_message, layout, map_statements, ndjson
from vimantic.server import bound_socket

VIMANTIC = str(Path(sys.executable).with_name("vimantic"))


def run(*args: str) -> subprocess.CompletedProcess[bytes]:
    env = {**os.environ, "COLUMNS": "200", "NO_COLOR": "1"}
    return subprocess.run([VIMANTIC, *args], capture_output=True, timeout=120, env=env)


@pytest.fixture
def store_dir(tmp_path: Path) -> Path:
    path = tmp_path / "data"
    kb = KnowledgeBase.open(path)
    ingestion = Ingestion(kb)
    ingestion.put_map("anto", layout()).result(30)
    parsed, _ = parse_body(ndjson(*[detections_message(s, detection()) for s in (1, 2)]))
    ingestion.ingest("anto", parsed).result(30)
    kb.close()
    return path


def _statements(path: Path, map_id: str) -> set[str]:
    kb = KnowledgeBase.open(path)
    try:
        return map_statements(kb, map_id)
    finally:
        kb.close()


@pytest.mark.parametrize(("fmt", "suffix"), [("rdfxml", "owl"), ("nquads", "nq")])
def test_export_and_import_on_embedded_stores(store_dir: Path, tmp_path: Path, fmt: str, suffix: str) -> None:
    out = tmp_path / f"anto.{suffix}"
    exported = run("export", "anto", "--data", str(store_dir), "--format", fmt, "--out", str(out))
    assert exported.returncode == 0, exported.stderr
    imported = run("import", "anto", str(out), "--data", str(tmp_path / "fresh"))  # the format from the suffix
    assert imported.returncode == 0, imported.stderr
    assert b'"statements"' in imported.stdout
    assert _statements(tmp_path / "fresh", "anto") == _statements(store_dir, "anto")
    again = run("import", "anto", str(out), "--data", str(tmp_path / "fresh"))
    assert again.returncode == 2 and b"exists" in again.stderr


def test_export_to_stdout_and_import_against_a_server(server: RunningServer, tmp_path: Path) -> None:
    with server.client() as c:
        assert c.put("/maps/anto", json=TWO_ROOMS).status_code == 201
    exported = run("export", "anto", "--server", server.url)
    assert exported.returncode == 0 and exported.stdout.startswith(b"@prefix")
    path = tmp_path / "anto.ttl"
    path.write_bytes(exported.stdout)
    assert run("import", "copy", str(path), "--server", server.url).returncode == 0
    assert server.service.maps() == ["anto", "copy"]
    missing = run("export", "ghost", "--server", server.url)
    assert missing.returncode == 2 and b"404" in missing.stderr


def test_serve_with_store_keeps_the_maps_in_an_oxigraph_server(oxigraph: OxigraphServer) -> None:
    sock = bound_socket("127.0.0.1", 0)
    port = sock.getsockname()[1]
    sock.close()
    process = subprocess.Popen([VIMANTIC, "serve", "--store", oxigraph.url, "--port", str(port), "--log-level", "warning"], stdout=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                httpx.get(url + "/healthz", timeout=1)
                break
            except httpx.TransportError:
                if time.monotonic() > deadline or process.poll() is not None:
                    raise
                time.sleep(0.05)
        assert httpx.put(url + "/maps/anto", json=TWO_ROOMS).status_code == 201
        assert httpx.post(url + "/maps/anto/ingest", json=[detections_message(s, detection()) for s in (1, 2)]).json()["accepted"] == 2
        query = "SELECT ?n WHERE { ?o a <https://w3id.org/vimantic/ontology#Bottle> ; <https://w3id.org/vimantic/ontology#nDetections> ?n }"
        rows = httpx.get(url + "/sparql", params={"query": query}).json()["results"]["bindings"]
        assert [r["n"]["value"] for r in rows] == ["2"]
    finally:
        process.terminate()
        process.wait(30)
    # the map is in the Oxigraph server, not in any vimantic directory
    direct = httpx.get(oxigraph.url + "/query", params={"query": query, "union-default-graph": ""}, headers={"Accept": "application/sparql-results+json"})
    assert [r["n"]["value"] for r in direct.json()["results"]["bindings"]] == ["2"]
