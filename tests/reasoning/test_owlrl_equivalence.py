"""The fast path yields exactly owlrl's entailments on generated maps, built at once or followed change by change.

owlrl is slow (a few seconds for a few hundred statements), so the maps are small and owlrl runs once per test.
The same check with the upstream ViMantic ontology aligned (whose T-box closure alone takes owlrl ~12 s) runs in
`bench/bench_reasoning.py`.
"""

from __future__ import annotations

import random
from pathlib import Path

import pytest

from kb import KnowledgeBase
from reasoning.engine import Materialization
from reasoning.reference import owlrl_entailments
from reasoning.tbox import load_tbox
from tests.reasoning.generate import generate_map

CONFIRMED = "<https://w3id.org/vimantic/ontology#ConfirmedObject>"
TYPE = "<http://www.w3.org/1999/02/22-rdf-syntax-ns#type>"


@pytest.fixture(scope="module")
def tbox():
    kb = KnowledgeBase.open(None)
    try:
        yield load_tbox(kb)
    finally:
        kb.close()


def confirmed(abox: list[tuple[str, str, str]]) -> list[tuple[str, str, str]]:
    """Materialised vm:ConfirmedObject statements for the odd-numbered objects (the reasoner adds them from the data)."""
    objects = sorted({s for s, _, _ in abox if "/object/" in s})
    return [(o, TYPE, CONFIRMED) for o in objects if int(o[:-1].rsplit("/", 1)[1]) % 2 == 1]


def test_a_generated_map_closes_to_owlrls_entailments(tbox) -> None:
    abox = generate_map(11, rooms=4, objects=8, detections=24, robots=2).triples()
    extra = confirmed(abox)
    m = Materialization(tbox.schema, tbox.closure)
    m.load(abox, extra)
    expected, errors = owlrl_entailments(tbox, [*abox, *extra])
    assert m.output() == expected | set(extra)  # materialised statements are output too
    assert any(t[2].endswith("#Bathroom>") or t[2].endswith("#Kitchen>") or t[2].endswith("#Bedroom>") for t in expected)
    assert errors == [] or all("Disjoint" in e for e in errors)


def test_a_map_followed_through_changes_ends_at_owlrls_entailments(tbox) -> None:
    rng = random.Random(5)
    abox = generate_map(21, rooms=3, objects=6, detections=24).triples()
    m = Materialization(tbox.schema, tbox.closure)
    m.load(abox[: len(abox) // 2])
    shown = m.track()
    current = set(abox[: len(abox) // 2])
    for step in range(12):
        outside = [t for t in abox if t not in current]
        adding = rng.sample(outside, min(len(outside), rng.randrange(5, 40)))
        removing = rng.sample(sorted(current), rng.randrange(0, 15))
        added, removed = m.update(asserted_out=removing, asserted_in=adding)
        current = (current - set(removing)) | set(adding)
        assert not added & removed
        shown = (shown - removed) | added
        assert shown == m.output(), step
    expected, _ = owlrl_entailments(tbox, current)
    assert m.output() == expected


def test_the_tbox_closure_is_shared_by_stores_whose_blank_nodes_differ(tmp_path: Path) -> None:
    first, second = KnowledgeBase.open(None), KnowledgeBase.open(tmp_path / "store")
    try:
        a, b = load_tbox(first), load_tbox(second)
        blanks_a = {t for s, _, o in a.triples for t in (s, o) if t.startswith("_:")}
        blanks_b = {t for s, _, o in b.triples for t in (s, o) if t.startswith("_:")}
        assert blanks_a and not blanks_a & blanks_b  # each store labels its blank nodes its own way
        assert len(a.closure) == len(b.closure)
        assert {t for t in a.closure if not any(x.startswith("_:") for x in t)} == {t for t in b.closure if not any(x.startswith("_:") for x in t)}
        # Each closure speaks its own store's labels.
        assert {t for s, _, o in b.closure for t in (s, o) if t.startswith("_:")} <= blanks_b
    finally:
        first.close()
        second.close()
