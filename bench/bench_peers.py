"""vimantic against its peers, in the same run: the object finder's SPARQL, and the exported map's size.

- Object finder: `queries/sparql/closest_objects.rq` (objects of a class and its subclasses, nearest first) on
  the map the ingest benchmark's stream makes (`bench.streams`), over HTTP on vimantic's `/sparql` against the
  same statements (N-Quads: T-box and map graph) in rdflib-endpoint (pip `rdflib-endpoint`, uvicorn in its own
  process), and in process: pyoxigraph with the values bound (what vimantic runs) against rdflib's in-memory
  Dataset. Over the SPARQL Protocol there is no way to bind values, so for the endpoints (and rdflib, to run the
  very same text) the benchmark's own values are written into the query as N-Triples terms made by `kb.ntriples`;
  no client value is ever formatted into a query in the service itself. Median and p99 of the same class/point
  sequence on each.
- Exported map size: `GET /maps/{map}/export` (Turtle, without inferences) of that map, per object instance,
  against the ViMantic paper's 0.56 KB per instance; the whole export (T-box and every detection) per object, and
  only the objects' own statements per object (the paper's instance).

Not here, to avoid measuring twice in one `make bench`: ingest against raw pyoxigraph `extend` is in
`bench_ingest.py`; reasoning against owlrl (and reasonable) is in `bench_reasoning.py`.

rdflib-endpoint is a peer-only dependency: `pip install -e '.[bench]'`; without it its row says so.
"""

from __future__ import annotations

import importlib.util
import random
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx
from pyoxigraph import Literal, NamedNode, RdfFormat, Store, serialize
from rdflib import Dataset

from bench.common import Result
from bench.server_process import ServerProcess, free_port
from bench.streams import LAYOUT, ndjson_batches, stream
from kb import ntriples as nt
from kb import vocabulary as v
from kb.iris import MapIris
from kb.queryfiles import load_query

TOPIC = "peers"
MAP = "peers"
PAPER_KB_PER_INSTANCE = 0.56
CLASSES = ["Bottle", "Cup", "Chair", "Furniture", "Object"]
QUERY = load_query("queries", "closest_objects")
JSON_RESULTS = {"Accept": "application/sparql-results+json"}


def run(quick: bool) -> list[Result]:
    frames = 2_000 if quick else 10_000
    repeats = 20 if quick else 100
    with tempfile.TemporaryDirectory(prefix="vimantic-peers-") as tmp:
        folder = Path(tmp)
        with ServerProcess(folder / "store") as server, httpx.Client(base_url=server.url, timeout=300) as http:
            http.put(f"/maps/{MAP}", json=LAYOUT).raise_for_status()
            for body in ndjson_batches(stream(frames), 500):
                http.post(f"/maps/{MAP}/ingest", content=body, headers={"Content-Type": "application/x-ndjson"}).raise_for_status()
            export = http.get(f"/maps/{MAP}/export", params={"format": "turtle"})
            export.raise_for_status()
            shown = http.get(f"/maps/{MAP}/objects").json()["count"]
            cases = _cases(repeats)
            ours_http = _time_http(http, "/sparql", cases)
        quads, statements = _dump(folder / "store")
        (folder / "data.nq").write_bytes(quads)
        results = _finder_results(folder, cases, ours_http, statements)
        results += _size_results(export.content, folder / "store", shown)
    return results


# ------------------------------------------------------------------------------------------------ finder
def _cases(n: int) -> list[dict[str, object]]:
    rng = random.Random(8)
    iris = MapIris.of(MAP)
    return [
        {"graph": NamedNode(iris.graph), "class": NamedNode(v.VM + rng.choice(CLASSES)), "minDetections": Literal(2),
         "minScore": Literal(0.8), "px": Literal(rng.uniform(0, 20)), "py": Literal(rng.uniform(0, 16))}
        for _ in range(n)
    ]


def _bound_text(bindings: dict[str, object]) -> str:
    """The finder query with the benchmark's values written in as N-Triples terms (see the module docstring)."""
    terms = {name: (nt.iri(term.value) if isinstance(term, NamedNode) else str(term)) for name, term in bindings.items()}
    text = "\n".join(line for line in QUERY.splitlines() if not line.lstrip().startswith("#"))
    head, body = text.split("WHERE {", 1)
    for name in terms:
        head = re.sub(rf"\?{name}\b", "", head)
    for name, term in terms.items():
        body = re.sub(rf"\?{name}\b", lambda _m, t=term: t, body)
    # The sub-select projected ?graph and ?class: with constants there, project what is left.
    body = re.sub(r"SELECT\s+<[^>]+>\s+<[^>]+>\s+\?object", "SELECT ?object", body)
    return head + "WHERE {" + body


def _time_http(http: httpx.Client, path: str, cases: list[dict[str, object]]) -> list[float]:
    times = []
    for bindings in cases:
        text = _bound_text(bindings)
        started = time.perf_counter()
        answer = http.post(path, content=text, headers={"Content-Type": "application/sparql-query", **JSON_RESULTS})
        answer.raise_for_status()
        times.append(time.perf_counter() - started)
    return times[len(times) // 10 :]  # the first calls warm caches


def _dump(store_path: Path) -> tuple[bytes, int]:
    store = Store.read_only(str(store_path))
    graphs = [NamedNode(v.ONTOLOGY_IRI), NamedNode(v.SUBCLASSES_IRI), NamedNode(MapIris.of(MAP).graph)]
    quads = [q for g in graphs for q in store.quads_for_pattern(None, None, None, g)]
    data = serialize(quads, format=RdfFormat.N_QUADS) or b""
    del store
    return data, len(quads)


def _finder_results(folder: Path, cases: list[dict[str, object]], ours_http: list[float], statements: int) -> list[Result]:
    shape = f"{statements:,} statements (T-box + map), {len(cases)} class/point cases"
    results = []
    rows = None
    if importlib.util.find_spec("rdflib_endpoint") is None:
        results.append(Result(TOPIC, "finder over HTTP, p50", statistics.median(ours_http) * 1000, "ms", higher_is_better=False,
                              note="rdflib-endpoint not installed (pip install -e '.[bench]')"))
    else:
        theirs_http = _rdflib_endpoint_times(folder / "data.nq", cases)
        results += [
            Result(TOPIC, "finder over HTTP (SPARQL Protocol), p50", statistics.median(ours_http) * 1000, "ms", peer="rdflib-endpoint",
                   peer_value=statistics.median(theirs_http) * 1000, higher_is_better=False, note=shape),
            Result(TOPIC, "finder over HTTP (SPARQL Protocol), p99", _p99(ours_http) * 1000, "ms", peer="rdflib-endpoint",
                   peer_value=_p99(theirs_http) * 1000, higher_is_better=False),
        ]
    store = Store()
    store.load(path=str(folder / "data.nq"), format=RdfFormat.N_QUADS)
    ours, rows = [], []
    for bindings in cases:
        started = time.perf_counter()
        rows.append(len(list(store.query(QUERY, substitutions={_variable(k): t for k, t in bindings.items()}))))  # type: ignore[arg-type]
        ours.append(time.perf_counter() - started)
    dataset = Dataset()
    dataset.parse(str(folder / "data.nq"), format="nquads")
    theirs, their_rows = [], []
    for bindings in cases:
        text = _bound_text(bindings)
        started = time.perf_counter()
        their_rows.append(len(list(dataset.query(text))))
        theirs.append(time.perf_counter() - started)
    agree = "same rows" if rows == their_rows else f"rows differ: {sum(a != b for a, b in zip(rows, their_rows))} cases"
    results.append(Result(TOPIC, "finder in process (pyoxigraph, bound), p50", statistics.median(ours) * 1000, "ms", peer="rdflib Dataset",
                          peer_value=statistics.median(theirs) * 1000, higher_is_better=False, note=f"{agree}; in memory"))
    return results


def _variable(name: str):  # type: ignore[no-untyped-def]
    from pyoxigraph import Variable

    return Variable(name)


def _rdflib_endpoint_times(data: Path, cases: list[dict[str, object]]) -> list[float]:
    port = free_port()
    process = subprocess.Popen([sys.executable, "-m", "bench.rdflib_endpoint_server", str(data), str(port)], stdout=subprocess.DEVNULL)
    try:
        url = f"http://127.0.0.1:{port}"
        deadline = time.monotonic() + 600
        while time.monotonic() < deadline:
            if process.poll() is not None:
                raise RuntimeError(f"rdflib-endpoint exited with {process.returncode}")
            try:
                httpx.get(url + "/sparql", params={"query": "ASK {}"}, headers=JSON_RESULTS, timeout=5).raise_for_status()
                break
            except httpx.HTTPError:
                time.sleep(0.2)  # still parsing the data
        with httpx.Client(base_url=url, timeout=600) as http:
            return _time_http(http, "/sparql", cases)
    finally:
        process.terminate()
        process.wait(30)


def _p99(values: list[float]) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(0.99 * len(ordered)))]


# ------------------------------------------------------------------------------------------------ size
def _size_results(export: bytes, store_path: Path, shown: int) -> list[Result]:
    store = Store.read_only(str(store_path))
    iris = MapIris.of(MAP)
    graph = NamedNode(iris.graph)
    prefix = iris.base + "object/"
    objects = [q.triple for q in store.quads_for_pattern(None, None, None, graph) if q.subject.value.startswith(prefix)]
    numbers = {q.subject.value for q in objects}
    del store
    object_turtle = serialize(objects, format=RdfFormat.TURTLE, prefixes={"vm": v.VM, "xsd": v.XSD}) or b""
    per_object = len(object_turtle) / max(1, len(numbers)) / 1024
    per_shown = len(export) / max(1, shown) / 1024
    return [
        Result(TOPIC, "exported map: an object's own statements (Turtle)", per_object, "KB", peer="ViMantic paper, per instance",
               peer_value=PAPER_KB_PER_INSTANCE, higher_is_better=False, note=f"{len(numbers)} objects"),
        Result(TOPIC, "exported map: whole export per object shown", per_shown, "KB", peer="ViMantic paper, per instance",
               peer_value=PAPER_KB_PER_INSTANCE, higher_is_better=False,
               note=f"GET /export, Turtle: {len(export) / 1024:,.0f} KB with T-box and every detection, {shown} objects shown (count ≥ γ)"),
    ]
