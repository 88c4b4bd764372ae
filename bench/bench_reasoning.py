"""Reasoning: freshness after a batch, the full OWL 2 RL closure against owlrl and reasonable, room-model accuracy.

- Freshness: a simulated small house (about 45 objects, 2,500 detections: anto's size) ingested into an on-disk
  store with the live reasoner attached; after the first 80 % of the stream, each batch of 10 messages is timed from
  its commit to the commit of the inferred graph's update (`LiveReasoning.fresh_seconds`).
- Closure: one generated map (tests/reasoning/generate.py) at 20k triples, closed by vimantic's compiled rules
  (T-box closure cached, as in the service), by owlrl and by reasonable, on the same statements; the entailments are
  compared with owlrl's (as the inferred graph holds them: no `x owl:sameAs x`, literal subjects, blank nodes).
  Then vimantic alone at ~220k triples, to show how time grows (reasonable was killed for lack of memory at that
  size; 2M was not run: the shared machine killed runs that large).
- Accuracy: simulated houses (the simulator's room types are the truth), for the crisp OWL categories, vimantic's
  probabilistic model and ViMantic's model (best category, and for crisp: exactly the true category).

`reasonable` is a peer installed by the `bench` extra; without it its rows say so.
"""

from __future__ import annotations

import json
import statistics
import tempfile
import time
from pathlib import Path

import owlrl

from bench.common import Result
from ingest import LayoutIn
from ingest.parse import parse_body
from kb import KnowledgeBase
from kb import vocabulary as v
from kb.ontology import load_vocabulary
from reasoning import LiveReasoning, close_tbox, load_tbox, reason_map, room_categories
from reasoning.engine import Materialization
from reasoning.reference import owlrl_entailments, publishable
from reasoning.tbox import TBox, split_owlrl_output, store_tbox
from reasoning.terms import Triple3, from_rdflib, rdflib_graph
from reasoning.upstream import read_ontology_file
from tests.reasoning.generate import generate_map
from vimantic.service import Service
from vimantic.simulator import generate

TOPIC = "reasoning"
UPSTREAM = Path(__file__).resolve().parents[2] / "shared" / "data" / "upstream-vimantic" / "SemanticMap.owl"
DETECTIONS_PER_20K = 2800  # a generated map of this many detections has about 22,600 statements


def run(quick: bool) -> list[Result]:
    results = freshness(quick)
    results += closure(quick)
    results += accuracy(quick)
    if not quick and UPSTREAM.exists():
        results += upstream_equivalence()
    return results


# ------------------------------------------------------------------------------------------------ freshness
def freshness(quick: bool) -> list[Result]:
    """The reasoner's mirrors in its thread (the library's default) and in a child process (as `vimantic serve` runs)."""
    return [*_freshness(quick, process=False), *_freshness(quick, process=True)]


def _freshness(quick: bool, *, process: bool) -> list[Result]:
    simulation = generate(0, house="small", duration=60.0 if quick else None)
    map_id = simulation.layout["map"]
    with tempfile.TemporaryDirectory() as folder, Service.open(Path(folder) / "store") as service:
        live = LiveReasoning(service.kb, service.ingestion, process=process)
        service.ingestion.put_map(map_id, LayoutIn.model_validate(simulation.layout)).result()
        messages = simulation.messages
        split = int(len(messages) * 0.8)

        def ingest(batch: list[dict[str, object]]) -> None:
            parsed, rejected = parse_body("\n".join(json.dumps(m) for m in batch).encode())
            service.ingestion.ingest(map_id, parsed, rejected=rejected, partial=True).result()

        for i in range(0, split, 200):
            ingest(messages[i : min(i + 200, split)])
        live.settled().result()
        jobs_before, fresh_before = len(live.job_seconds), len(live.fresh_seconds)
        for i in range(split, len(messages), 10):
            ingest(messages[i : i + 10])
            live.settled().result()
        jobs = list(live.job_seconds)[jobs_before:]
        fresh = list(live.fresh_seconds)[fresh_before:]
        objects = len(reason_map(service.kb, map_id).evidence.objects)
        live.close()
    detections = sum(len(m.get("detections", [])) for m in messages)
    p95 = sorted(fresh)[int(0.95 * (len(fresh) - 1))]
    note = f"{len(fresh)} batches of 10 messages; map of {objects} objects, {detections} detections; p95 {p95 * 1000:.1f} ms"
    where = "mirrors in a child process, as vimantic serve" if process else "mirrors in the reasoner's thread"
    return [
        Result(TOPIC, f"fresh after a batch (batch commit to inferred commit), median; {where}", statistics.median(fresh) * 1000, "ms",
               higher_is_better=False, target="≤ 50 ms", note=note),
        Result(TOPIC, f"reasoning job, median; {where}", statistics.median(jobs) * 1000 if jobs else 0.0, "ms",
               higher_is_better=False, note="DRed + semi-naive update of the map's closure, room model, consistency check"),
    ]


# ------------------------------------------------------------------------------------------------ closure
def _vimantic(tbox: TBox, abox: list[Triple3]) -> tuple[float, set[Triple3]]:
    best, output = float("inf"), set()
    for _ in range(3):
        started = time.perf_counter()
        m = Materialization(tbox.schema, tbox.closure)
        m.load(abox)
        output = m.output()
        best = min(best, time.perf_counter() - started)
    return best, output


def _owlrl(tbox: TBox, abox: list[Triple3]) -> tuple[float, set[Triple3]]:
    graph = rdflib_graph([*tbox.triples, *abox])
    started = time.perf_counter()
    owlrl.DeductiveClosure(owlrl.OWLRL_Semantics).expand(graph)
    seconds = time.perf_counter() - started
    closure, _ = split_owlrl_output(graph)
    xsd = "<http://www.w3.org/2001/XMLSchema#"
    return seconds, {t for t in closure - tbox.closure - tbox.triples - set(abox) if publishable(t) and not t[0].startswith(xsd)}


def _reasonable(tbox: TBox, abox: list[Triple3]) -> tuple[float, set[Triple3]] | None:
    try:
        import reasonable
    except ImportError:
        return None
    graph = rdflib_graph([*tbox.triples, *abox])
    reasoner = reasonable.PyReasoner()
    reasoner.from_graph(graph)
    started = time.perf_counter()
    triples = reasoner.reason()
    seconds = time.perf_counter() - started
    cache: dict[object, str] = {}

    def text(node: object) -> str:
        if node not in cache:
            cache[node] = from_rdflib(node)  # type: ignore[arg-type]
        return cache[node]

    base = tbox.closure | tbox.triples | set(abox)
    out = set()
    for s, p, o in triples:
        t = (text(s), text(p), text(o))
        if t not in base and publishable(t) and not (t[1].endswith("#sameAs>") and t[0] == t[2]):
            out.add(t)
    return seconds, out


def closure(quick: bool) -> list[Result]:
    kb = KnowledgeBase.open(None)
    try:
        tbox = load_tbox(kb)
    finally:
        kb.close()
    results: list[Result] = []
    detections = 280 if quick else DETECTIONS_PER_20K
    abox = generate_map(7, rooms=8, objects=40, detections=detections, robots=2).triples()
    ours, output = _vimantic(tbox, abox)
    theirs, expected = _owlrl(tbox, abox)
    same = "identical entailments" if output == expected else f"DIFFERENT: {len(output - expected)} extra, {len(expected - output)} missing"
    results.append(Result(TOPIC, f"full closure, {len(abox):,} triples", ours * 1000, "ms", peer="owlrl", peer_value=theirs * 1000,
                          higher_is_better=False, target="≥ 500× owlrl at 20k", note=f"{same} ({len(output):,}); T-box closed once by owlrl, cached"))
    peer = _reasonable(tbox, abox)
    if peer is None:
        results.append(Result(TOPIC, f"full closure, {len(abox):,} triples", ours * 1000, "ms", note="reasonable not installed (pip install -e '.[bench]')"))
    else:
        seconds, found = peer
        agree = "same entailments as owlrl" if found == expected else f"reasonable differs from owlrl: {len(found - expected)} extra, {len(expected - found)} missing"
        results.append(Result(TOPIC, f"full closure, {len(abox):,} triples", ours * 1000, "ms", peer="reasonable", peer_value=seconds * 1000,
                              higher_is_better=False, note=agree))
    # 28k detections make 223k triples, 280k make 2.2M (the "near-linear to 2M"); the note gives µs per triple.
    sizes = [2800] if quick else [28_000, 280_000]
    for n in sizes:
        big = generate_map(8, rooms=12, objects=200, detections=n, robots=4).triples()
        seconds, output = _vimantic(tbox, big) if len(big) < 500_000 else _once(tbox, big)
        note = f"{seconds / len(big) * 1e6:.2f} µs per asserted triple; {len(output):,} entailments"
        # reasonable was killed for lack of memory on this map at 223k triples (24 GB machine): not run past 30k.
        peer = _reasonable(tbox, big) if len(big) <= 30_000 else None
        if peer is None and len(big) > 30_000:
            note += "; reasonable not run (killed, out of memory, at this size)"
        results.append(Result(TOPIC, f"full closure, {len(big):,} triples", seconds * 1000, "ms",
                              peer=None if peer is None else "reasonable", peer_value=None if peer is None else peer[0] * 1000,
                              higher_is_better=False, target="near-linear to 2M", note=note))
        del big
    return results


def _once(tbox: TBox, abox: list[Triple3]) -> tuple[float, set[Triple3]]:
    started = time.perf_counter()
    m = Materialization(tbox.schema, tbox.closure)
    m.load(abox)
    output = m.output()
    return time.perf_counter() - started, output


# ------------------------------------------------------------------------------------------------ accuracy
def accuracy(quick: bool) -> list[Result]:
    houses = [("small", 0)] if quick else [("small", s) for s in range(3)] + [("medium", s) for s in range(3)]
    counts = {"crisp": 0, "covered": 0, "bayes": 0, "bayes_inferred": 0, "paper": 0, "rooms": 0}
    for house, seed in houses:
        simulation = generate(seed, house=house)
        map_id = simulation.layout["map"]
        with Service.open(None) as service:
            service.ingestion.put_map(map_id, LayoutIn.model_validate(simulation.layout)).result()
            parsed, rejected = parse_body("\n".join(json.dumps(m) for m in simulation.messages).encode())
            service.ingestion.ingest(map_id, parsed, rejected=rejected, partial=True).result()
            names = load_vocabulary(service.kb, v.ROOM)
            truth = {r["id"]: names.resolve(r["category"]) for r in simulation.ground_truth["rooms"]}
            reasoning = reason_map(service.kb, map_id)
            bayes = room_categories(service.kb, map_id, reasoning=reasoning)
            paper = room_categories(service.kb, map_id, reasoning=reasoning, model="paper")
        for b, p in zip(bayes, paper):
            counts["rooms"] += 1
            counts["crisp"] += set(b.crisp) == {truth[b.id]}
            counts["covered"] += bool(b.crisp)
            counts["bayes"] += b.best is not None and b.best.class_iri == truth[b.id]
            counts["bayes_inferred"] += b.inferred == truth[b.id]
            counts["paper"] += p.best is not None and p.best.class_iri == truth[b.id]
    n = counts["rooms"]
    where = f"{n} rooms of {len(houses)} simulated houses ({', '.join(f'{h} {s}' for h, s in houses)})"
    paper_share = 100 * counts["paper"] / n
    return [
        Result(TOPIC, "room accuracy, crisp OWL categories", 100 * counts["crisp"] / n, "%",
               note=f"{where}; a category for {counts['covered']} rooms, exactly the true one for {counts['crisp']}"),
        Result(TOPIC, "room accuracy, vimantic's model (best)", 100 * counts["bayes"] / n, "%", peer="ViMantic's model", peer_value=paper_share,
               note=f"{where}; inferred (p ≥ 0.5) and right: {counts['bayes_inferred']}"),
        Result(TOPIC, "room accuracy, ViMantic's model (best)", paper_share, "%", note=where),
    ]


# ------------------------------------------------------------------------------------------------ upstream
def upstream_equivalence() -> list[Result]:
    extra = read_ontology_file(UPSTREAM)
    kb = KnowledgeBase.open(None)
    try:
        started = time.perf_counter()
        tbox = close_tbox([*store_tbox(kb), *extra.triples])
        tbox_seconds = time.perf_counter() - started
    finally:
        kb.close()
    abox = generate_map(31, rooms=3, objects=8, detections=30).triples()
    m = Materialization(tbox.schema, tbox.closure)
    m.load(abox)
    expected, _ = owlrl_entailments(tbox, abox)
    same = m.output() == expected
    return [Result(TOPIC, "upstream SemanticMap.owl aligned: entailments equal owlrl's", 1.0 if same else 0.0, "bool",
                   note=f"{len(abox)} triples; owlrl closes the aligned T-box in {tbox_seconds:.1f} s (once, cached)")]
