"""The web page in headless Chromium: how long drawing a large map, an object's detections and a live change take.

The service is a `vimantic serve` in its own process over an on-disk store; its map has N objects in a grid of
rooms (two detections each, so all shown at γ = 2) and one object fused from M detections. The page is driven by
Playwright over Debian's chromium (skipped, with a note, when it is absent). Measured, in the page:
- load: navigation until every object is drawn (the page's own requests included);
- redraw: `MapView.setObjects` of all N objects (what a `reload` frame of the live feed costs), and an
  incremental update of one object (what an ordinary change costs);
- details: clicking the object of M detections until its table is filled (one request, M rows);
- live: one detection ingested over HTTP until its object is redrawn on the page (median of several).
"""

from __future__ import annotations

import math
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import httpx

from bench.common import Result
from bench.server_process import ServerProcess

TOPIC = "web"
CHROMIUM = Path("/usr/bin/chromium")
# The same flags as the browser tests (tests/vimantic/web/conftest.py).
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync"]
CATEGORIES = ("bottle", "cup", "chair", "book", "bowl", "laptop", "potted plant", "vase")
MAP = "bench-web"


def _layout(side: float) -> dict[str, Any]:
    half = side / 2
    return {"rooms": [
        {"id": "west", "polygon": [[0, 0], [half, 0], [half, side], [0, side]]},
        {"id": "east", "polygon": [[half, 0], [side, 0], [side, side], [half, side]]},
    ], "doors": [{"rooms": ["west", "east"], "at": [half, half]}]}


def _detection(category: str, x: float, y: float) -> dict[str, Any]:
    return {"category": category, "score": 0.9, "position": {"x": x, "y": y, "z": 0.5}, "yaw": 0.3, "size": {"x": 0.3, "y": 0.2, "z": 0.3}}


def _fill(client: httpx.Client, objects: int, detections: int) -> float:
    """N objects on a 0.5 m grid, twice seen each, plus one object seen `detections` times; returns the map's side."""
    columns = math.ceil(math.sqrt(objects))
    side = columns * 0.5 + 1.0
    client.put(f"/maps/{MAP}", json=_layout(side)).raise_for_status()
    seq = 0
    messages = []
    for n in range(objects):
        x, y = 0.5 + (n % columns) * 0.5, 0.5 + (n // columns) * 0.5
        for _ in range(2):
            seq += 1
            messages.append({"type": "detections", "robot": "bench", "seq": seq, "stamp": 1000.0 + seq, "frame": "map",
                             "detections": [_detection(CATEGORIES[n % len(CATEGORIES)], x, y)]})
    for _ in range(detections):
        seq += 1
        messages.append({"type": "detections", "robot": "bench", "seq": seq, "stamp": 1000.0 + seq, "frame": "map",
                         "detections": [_detection("tv", side - 0.25, side - 0.25)]})
    for start in range(0, len(messages), 1000):
        client.post(f"/maps/{MAP}/ingest", json=messages[start : start + 1000]).raise_for_status()
    return side


def run(quick: bool) -> list[Result]:
    if not CHROMIUM.exists():
        return [Result(TOPIC, "page benchmarks", 0.0, "ms", note=f"skipped: no {CHROMIUM} (run .ci/install-browser)")]
    from playwright.sync_api import sync_playwright

    objects, detections, repeats = (100, 1000, 5) if quick else (500, 5000, 15)
    with tempfile.TemporaryDirectory() as data, ServerProcess(Path(data)) as server, httpx.Client(base_url=server.url, timeout=120) as client:
        side = _fill(client, objects, detections)
        everything = client.get(f"/maps/{MAP}/objects").json()["objects"]
        (tv,) = [o for o in everything if o["category"] == "tv"]
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=str(CHROMIUM), args=FLAGS, headless=True)
            page = browser.new_page(viewport={"width": 1400, "height": 900})
            started = time.perf_counter()
            page.goto(f"{server.url}/#map={MAP}")
            page.wait_for_function(f"document.querySelectorAll('#layer-objects g.object').length === {len(everything)}", timeout=60_000)
            load_ms = (time.perf_counter() - started) * 1000

            redraw_ms = statistics.median(page.evaluate(
                """([n]) => { const v = window.vimantic.view, all = [...v.objects.values()].map(o => o.data), out = [];
                   for (let i = 0; i < n; i++) { const t = performance.now(); v.setObjects(all); document.body.offsetHeight; out.push(performance.now() - t); }
                   return out; }""", [repeats]))
            upsert_ms = statistics.median(page.evaluate(
                """([n]) => { const v = window.vimantic.view, one = [...v.objects.values()][0].data, out = [];
                   for (let i = 0; i < n; i++) { const t = performance.now(); v.upsertObjects([one]); document.body.offsetHeight; out.push(performance.now() - t); }
                   return out; }""", [repeats]))

            started = time.perf_counter()
            page.locator(f"#layer-objects g.object[data-id='{tv['id']}'] rect").dispatch_event("click")
            shown = min(detections, 500)
            page.wait_for_function(f"document.querySelectorAll('#detections-table tbody tr').length === {shown}", timeout=60_000)
            details_ms = (time.perf_counter() - started) * 1000

            live = []
            for i in range(repeats):
                seq = 10_000_000 + i
                message = {"type": "detections", "robot": "bench", "seq": seq, "stamp": 5000.0 + i, "frame": "map",
                           "detections": [_detection("tv", side - 0.25, side - 0.25)]}
                expected = tv["detections"] + 1 + i
                started = time.perf_counter()
                client.post(f"/maps/{MAP}/ingest", json=message).raise_for_status()
                page.wait_for_function(
                    f"(document.querySelector(\"#layer-objects g.object[data-id='{tv['id']}'] text\")?.textContent ?? '').endsWith('×{expected}')",
                    timeout=30_000)
                live.append((time.perf_counter() - started) * 1000)
            browser.close()
    scale = f"{len(everything)} objects"
    return [
        Result(TOPIC, f"page load to map drawn, {scale}", load_ms, "ms", higher_is_better=False, target="< 2000 ms"),
        Result(TOPIC, f"redraw all, {scale}", redraw_ms, "ms", higher_is_better=False, target="< 100 ms", note="what a reload frame costs"),
        Result(TOPIC, f"update one object, {scale}", upsert_ms, "ms", higher_is_better=False, target="< 5 ms", note="what an ordinary change costs"),
        Result(TOPIC, f"object details, {detections} detections ({shown} rows)", details_ms, "ms", higher_is_better=False, target="< 1000 ms"),
        Result(TOPIC, "detection ingested to redrawn (live), median", statistics.median(live), "ms", higher_is_better=False,
               target="< 500 ms", note=f"max {max(live):.0f} ms of {repeats}"),
    ]
