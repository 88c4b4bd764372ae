"""The README's examples work when pasted, and the README names every route and command of the service.

Every ```bash and ```python block of README.md runs, in the README's order, against one real server on a free
loopback port (an on-disk store), so that each example finds the maps the earlier ones made, as a reader's would.
Before running, a block's `127.0.0.1:8000` becomes the server's address, `.venv/bin/` this interpreter's
directory and `/tmp/` a temporary directory; a curl without `-w '%{http_code}'` gets `-f`, so an HTTP error
fails it. Markers, as an HTML comment on the line before a block:

- `<!-- not run: REASON -->`: the block needs what this test cannot have (a ROS robot, a long-running server,
  an installation); every other block must run and succeed;
- `<!-- run against a service whose token is TOKEN -->`: the block runs against a second server started with
  that token.

A block that talks to no server (no `127.0.0.1:8000`) and runs vimantic on an embedded store (`--data`) runs
beside the blocks after it, which never read what it writes: the CLI's start-up dominates the test's time. The
servers run as vimantic does without the optional `nlp` extra (`make test` installs none), as the README's
answers of `ask` show.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import pytest

from tests.conftest import start_server
from vimantic.config import Settings
from vimantic.service import Service

README = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
BIN = str(Path(sys.executable).parent)
README_ADDRESS = "127.0.0.1:8000"
NOT_RUN = "not run:"
TOKEN_MARK = re.compile(r"run against a service whose token is (\S+)")
FENCE = re.compile(r"(?:<!--(?P<mark>[^>]*)-->[ \t]*\n)?^```(?P<lang>[a-z]*)\n(?P<body>.*?)^```$", re.S | re.M)
RUNNABLE = ("bash", "python")
TIMEOUT = 120  # seconds a block may take (the slowest takes ~30 s on a loaded 2-core machine)


@dataclass(frozen=True)
class Block:
    line: int
    lang: str
    body: str
    mark: str

    @property
    def runnable(self) -> bool:
        return self.lang in RUNNABLE and not self.mark.startswith(NOT_RUN)

    @property
    def token(self) -> str | None:
        found = TOKEN_MARK.fullmatch(self.mark)
        return None if found is None else found.group(1)

    def __str__(self) -> str:
        return f"README.md line {self.line} ({self.lang})"


def blocks(text: str = README) -> list[Block]:
    return [
        Block(text.count("\n", 0, m.start("body")), m.group("lang"), m.group("body"), (m.group("mark") or "").strip())
        for m in FENCE.finditer(text)
    ]


BLOCKS = blocks()


def localised(block: Block, address: str, tmp: Path) -> str:
    """The block as it runs here: this test's server, interpreter and temporary directory."""
    # /tmp/ first: the interpreter's own directory may lie under /tmp (a clone there), and must stay as it is.
    text = block.body.replace(README_ADDRESS, address).replace("/tmp/", f"{tmp}/").replace(".venv/bin/", BIN + "/")
    if block.lang == "bash":
        text = "\n".join(line if "%{http_code}" in line else line.replace("curl -s ", "curl -sf ") for line in text.split("\n"))
    return text


def start(block: Block, address: str, tmp: Path) -> subprocess.Popen[str]:
    script = localised(block, address, tmp)
    env = {k: v for k, v in os.environ.items() if k != "VIMANTIC_TOKEN"}
    env["COLUMNS"] = "160"  # rich tables wide enough for their words
    command = ["bash", "-euo", "pipefail", "-c", script] if block.lang == "bash" else [sys.executable, "-c", script]
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp, env=env)


def offline(block: Block) -> bool:
    """A block on the embedded store alone: it may run beside the blocks that follow it."""
    return block.lang == "bash" and README_ADDRESS not in block.body and "--data " in block.body


def run(block: Block, address: str, tmp: Path) -> subprocess.CompletedProcess[str]:
    process = start(block, address, tmp)
    try:
        stdout, stderr = process.communicate(timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        process.kill()
        stdout, stderr = process.communicate()
        stderr += f"\n(killed after {TIMEOUT} s)"
    return subprocess.CompletedProcess(process.args, process.returncode, stdout, stderr)


# ------------------------------------------------------------------------------------------- servers
@dataclass
class Served:
    address: str
    service: Service

    def client(self) -> httpx.Client:
        return httpx.Client(base_url=f"http://{self.address}", timeout=30.0)


def _serve(service: Service, settings: Settings) -> Iterator[Served]:
    uv, thread, url = start_server(service, settings)
    try:
        yield Served(url.removeprefix("http://"), service)
    finally:
        uv.should_exit = True
        thread.join(15)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("readme")


@pytest.fixture(scope="module")
def without_nlp() -> Iterator[None]:
    """The service as installed by `make` (no `nlp` extra), whatever this venv holds: `ask` matches labels only."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr("vimantic.api.ask.model_installed", lambda: False)
        yield


@pytest.fixture(scope="module")
def open_server(workdir: Path, without_nlp: None) -> Iterator[Served]:
    """The README's `vimantic serve`: no token, an on-disk store."""
    with Service.open(workdir / "server-store") as service:
        yield from _serve(service, Settings())


@pytest.fixture(scope="module")
def token_servers(workdir: Path, without_nlp: None) -> Iterator[dict[str, Served]]:
    """A server per token the README's blocks are marked with (in-memory stores)."""
    tokens = sorted({b.token for b in BLOCKS if b.token is not None})
    services = [Service.open(None) for _ in tokens]
    generators = [_serve(s, Settings(token=t)) for s, t in zip(services, tokens, strict=True)]
    try:
        yield {t: next(g) for t, g in zip(tokens, generators, strict=True)}
    finally:
        for g in generators:
            g.close()
        for s in services:
            s.close()


@dataclass
class Outcome:
    block: Block
    result: subprocess.CompletedProcess[str]


@pytest.fixture(scope="module")
def outcomes(open_server: Served, token_servers: dict[str, Served], workdir: Path) -> list[Outcome]:
    """Every runnable block, run once in the README's order (the other tests read what they did)."""
    tmp = workdir / "tmp"
    tmp.mkdir()
    done: list[Outcome] = []
    with ThreadPoolExecutor(max_workers=1) as beside:  # the offline blocks, one after the other, in order
        later = []
        for block in BLOCKS:
            if not block.runnable:
                continue
            address = (open_server if block.token is None else token_servers[block.token]).address
            if offline(block):
                later.append((block, beside.submit(run, block, address, tmp)))
            else:
                done.append(Outcome(block, run(block, address, tmp)))
        done += [Outcome(block, future.result()) for block, future in later]
    return sorted(done, key=lambda o: o.block.line)


def outcome(outcomes: list[Outcome], needle: str) -> Outcome:
    found = [o for o in outcomes if needle in o.block.body]
    assert len(found) == 1, f"{len(found)} runnable README blocks hold {needle!r}; name one"
    return found[0]


# ------------------------------------------------------------------------------------------- tests
def test_every_runnable_block_of_the_readme_runs_as_pasted(outcomes: list[Outcome]) -> None:
    failures = [
        f"{o.block} exited {o.result.returncode}:\n{o.block.body}\n--- stdout:\n{o.result.stdout[-2000:]}\n--- stderr:\n{o.result.stderr[-3000:]}"
        for o in outcomes
        if o.result.returncode != 0
    ]
    assert failures == [], "\n\n".join(failures)
    runnable = [b for b in BLOCKS if b.runnable]
    assert [o.block for o in outcomes] == runnable
    assert len(runnable) >= 25


def test_the_blocks_not_run_say_why_and_are_few() -> None:
    not_run = [b for b in BLOCKS if b.lang in RUNNABLE and not b.runnable]
    assert all(len(b.mark) > len(NOT_RUN) + 10 for b in not_run), [str(b) for b in not_run]
    assert len(not_run) <= 8, "mark a block 'not run' only when it needs what a test cannot have"
    marks = [b.mark for b in BLOCKS if b.mark]
    assert all(m.startswith(NOT_RUN) or TOKEN_MARK.fullmatch(m) for m in marks), marks


def test_the_ingest_example_answers_what_the_readme_says(outcomes: list[Outcome]) -> None:
    ingest = outcome(outcomes, "--data-binary @- <<'EOF'")
    promised = json.loads(re.search(r"^# (\{.*\})$", ingest.block.body, re.M).group(1))  # type: ignore[union-attr]
    assert json.loads(ingest.result.stdout) == promised


EXPECTED_OUTPUT = {
    "/healthz": ['"status":"ok"'],
    "maps/anto/settings": ['"mode":"paper"', '"mode":"default"'],
    "RobotClient(": ["Ack(seq=10, duplicate=False)", "Ack(seq=11, duplicate=True)", "Goal(x=2.0, y=1.5, yaw=0.0, frame='map')"],
    "import roslibpy": ["/ViMantic/Detections", "room scores of "],
    "/maps/anto/events": ["'type': 'hello'", "['ingest'] 1 ["],
    "pack_frame(": ["'category': 'microwave'", "1 0 []"],
    "robots/giraff-2/goal": ["409", "giraff-3"],
    "tasks/choose-robot": ['"chosen":"robot-1"'],
    "vimantic grid anto": ['"via":"grid"', '"reachable":true'],
    "export VIMANTIC_TOKEN": [" 401", '"created":true'],
    "tasks/ask": ['"semantic":false', "the optional model is not installed", '"label":"sitting"'],
    "vimantic reason sim-3 --data": ["100.0% │ 100.0% │ 100.0%", "4 of 6 categorised right"],
    "sim-3-copy": ["re-fused in paper mode", "90.2% │  94.9% │ 92.5%", "confusion 2, duplicate 1, phantom 1"],
    "vimantic find-for": ["oven", "bathroom1: bathroom", "crisp: bathroom because it contains toilet", "chosen: robot-1", "12.23 m over rooms", "602 acknowledged (0 duplicates)"],
}


@pytest.mark.parametrize("needle", [k for k, v in EXPECTED_OUTPUT.items() if v])
def test_an_example_prints_what_the_readme_says_it_does(outcomes: list[Outcome], needle: str) -> None:
    found = outcome(outcomes, needle)
    printed = found.result.stdout + found.result.stderr
    missing = [text for text in EXPECTED_OUTPUT[needle] if text not in printed]
    assert missing == [], f"{found.block} printed:\n{printed[-4000:]}"


def test_the_examples_leave_the_service_as_the_readme_says(outcomes: list[Outcome], open_server: Served, workdir: Path) -> None:
    with open_server.client() as client:
        assert set(client.get("/maps").json()["maps"]) == {"anto", "anto-copy", "sim-3", "sim-5"}
        removed = client.get("/maps/anto/objects", params={"category": "bottle", "min_detections": 1}).json()
        assert removed["count"] == 0  # the person removed it; re-fusion kept it removed
        kinds = {o["category"] for o in client.get("/maps/anto/objects", params={"min_detections": 1}).json()["objects"]}
        assert {"cup", "refrigerator", "microwave", "chair"} <= kinds  # the client's, roslibpy's, the packer's, the feed's
        assert client.get("/maps/anto/settings").json()["mode"] == "default"
        assert client.get("/maps/anto/grid").json()["free_cells"] == 7100
        robots = {r["name"]: r["transport"] for r in client.get("/maps/anto/robots").json()["robots"]}
        assert robots == {"giraff-1": "websocket", "giraff-2": "rosbridge-server"}  # giraff-3 was disconnected
        assert len(client.get("/maps/sim-5/robots").json()["robots"]) == 2
    tmp = workdir / "tmp"
    assert (tmp / "anto.owl").read_text(encoding="utf-8").startswith("<?xml")
    bottles = json.loads((tmp / "bottles.json").read_text(encoding="utf-8"))
    assert [c["category"] for c in bottles["candidates"]] == ["bottle", "bottle"]  # the house's two bottles


# ------------------------------------------------------------------------------------------- coverage
IGNORED_PATHS = {"/openapi.json", "/docs/oauth2-redirect", "/redoc", "/web/{relative:path}", "/sparql/page/{name}"}
"""FastAPI's own pages and the static files behind the web page and the query page."""


def _routes(service: Service) -> list[Any]:
    from vimantic.api.app import create_app

    def walk(routes: list[Any]) -> Iterator[Any]:
        for route in routes:
            if hasattr(route, "original_router"):  # FastAPI keeps included routers as such
                yield from walk(route.original_router.routes)
            else:
                yield route

    return list(walk(create_app(service, Settings()).routes))


def _path_pattern(path: str) -> re.Pattern[str]:
    parts = re.split(r"\{[^}]+\}", path)
    return re.compile(r"[^/\s`'\"]+".join(re.escape(p) for p in parts) + r"(?![\w-])")


def test_the_readme_names_every_route_of_the_service(open_server: Served) -> None:
    paths = {route.path for route in _routes(open_server.service)} - IGNORED_PATHS
    missing = sorted(p for p in paths if not _path_pattern(p).search(README))
    assert missing == [], "routes the README does not mention"


NOT_RUN_COMMANDS = {"serve", "demo"}
"""Commands whose examples this test cannot run: the server runs until stopped; `make demo` builds the venv."""


def test_the_readme_runs_an_example_of_every_command_of_the_cli() -> None:
    from typer.main import get_command

    from vimantic.cli.commands import app

    names = set(get_command(app).commands)  # type: ignore[attr-defined]
    assert {"serve", "ingest", "find", "replay"} <= names

    def shown(name: str, blocks: list[Block]) -> bool:
        return any(f"vimantic {name} " in b.body for b in blocks if b.lang == "bash")

    runnable = [b for b in BLOCKS if b.runnable]
    missing = sorted(n for n in names - NOT_RUN_COMMANDS if not shown(n, runnable))
    assert missing == [], "commands the README runs no example of"
    assert all(shown(n, BLOCKS) for n in NOT_RUN_COMMANDS)


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def _anchors(markdown: str) -> set[str]:
    prose = FENCE.sub("", markdown)  # a `# comment` in a code block is no heading
    return {_slug(h) for h in re.findall(r"^#{1,6} (.+)$", prose, re.M)}


def test_the_readme_links_to_its_own_sections_and_docs() -> None:
    links = re.findall(r"\]\(#([^)]+)\)", README)
    assert links and sorted(set(links) - _anchors(README)) == []
    root = Path(__file__).resolve().parents[1]
    for path, anchor in re.findall(r"\]\((docs/[^)#]+)(?:#([^)]+))?\)", README):
        text = (root / path).read_text(encoding="utf-8")
        assert not anchor or anchor in _anchors(text), (path, anchor)
