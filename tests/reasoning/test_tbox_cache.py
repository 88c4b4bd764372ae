"""The T-box closure kept beside a store (`reasoning.tbox_cache`): read by the next process instead of running owlrl,
and never trusted over owlrl when it is damaged, stale or cannot be written."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import pytest

from kb import KnowledgeBase
from reasoning import tbox, tbox_cache
from reasoning.tbox import close_tbox, load_tbox
from reasoning.upstream import parse_ontology

ONTOLOGY = parse_ontology(b"""@prefix : <urn:x:> . @prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
:Cup rdfs:subClassOf :Vessel . :Vessel rdfs:subClassOf :Thing . :holds rdfs:domain :Vessel .
:Kitchen owl:equivalentClass [ a owl:Restriction ; owl:onProperty :holds ; owl:someValuesFrom :Cup ] .
""")


@pytest.fixture(autouse=True)
def fresh_process(monkeypatch: pytest.MonkeyPatch) -> None:
    """Each test starts as a new process would: nothing closed in memory yet."""
    monkeypatch.setattr(tbox, "_cache", {})


def owlrl_forbidden(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(_: object) -> None:
        raise AssertionError("owlrl ran although the closure was kept")

    monkeypatch.setattr(tbox, "_owlrl_closure", refuse)


def kept_files(cache: Path) -> list[Path]:
    return sorted(cache.glob(f"{tbox_cache.PREFIX}*.json"))


def test_the_next_process_reads_the_closure_instead_of_running_owlrl(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    computed = close_tbox(ONTOLOGY, cache=tmp_path)
    assert len(kept_files(tmp_path)) == 1
    monkeypatch.setattr(tbox, "_cache", {})
    owlrl_forbidden(monkeypatch)
    read = close_tbox(ONTOLOGY, cache=tmp_path)
    assert read.closure == computed.closure and read.schema == computed.schema and read.errors == computed.errors
    assert ("<urn:x:Cup>", "<http://www.w3.org/2000/01/rdf-schema#subClassOf>", "<urn:x:Thing>") in read.closure


def test_a_store_keeps_its_closure_beside_it_and_a_reopened_store_reads_it(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    kb = KnowledgeBase.open(tmp_path / "store")
    try:
        assert kb.cache_dir == tmp_path / "store.cache"
        computed = load_tbox(kb)
    finally:
        kb.close()
    assert len(kept_files(tmp_path / "store.cache")) == 1
    monkeypatch.setattr(tbox, "_cache", {})
    owlrl_forbidden(monkeypatch)
    kb = KnowledgeBase.open(tmp_path / "store")
    try:
        assert load_tbox(kb) == computed
    finally:
        kb.close()


def test_an_in_memory_store_has_no_cache_directory() -> None:
    kb = KnowledgeBase.open(None)
    try:
        assert kb.cache_dir is None
    finally:
        kb.close()


@pytest.mark.parametrize("content", [
    "{\"closure\": [[\"<urn:x:a>\", \"<urn:x:b>\"",  # cut short
    "\x00\x01 not json",
    json.dumps({"closure": [["<urn:x:a>", "<urn:x:b>"]], "errors": []}),  # a statement of two terms
    json.dumps({"closure": [], "errors": []}),  # an ontology's closure is never empty
    json.dumps({"closure": [["<urn:x:a>", "<urn:x:b>", 3]], "errors": []}),
    json.dumps(["<urn:x:a>", "<urn:x:b>", "<urn:x:c>"]),
])
def test_a_damaged_file_is_ignored_and_written_anew(
    tmp_path: Path, content: str, caplog: pytest.LogCaptureFixture, monkeypatch: pytest.MonkeyPatch
) -> None:
    expected = close_tbox(ONTOLOGY, cache=tmp_path)
    [kept] = kept_files(tmp_path)
    kept.write_text(content, encoding="utf-8")
    tbox._cache.clear()
    with caplog.at_level(logging.WARNING, logger="reasoning.tbox_cache"):
        assert close_tbox(ONTOLOGY, cache=tmp_path) == expected
    assert "ignoring the T-box closure cache" in caplog.text
    tbox._cache.clear()
    owlrl_forbidden(monkeypatch)
    assert close_tbox(ONTOLOGY, cache=tmp_path) == expected  # the file was written anew, whole


def test_a_cache_directory_that_cannot_be_written_only_costs_the_time(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    blocked = tmp_path / "a-file"
    blocked.write_text("not a directory", encoding="utf-8")
    with caplog.at_level(logging.WARNING, logger="reasoning.tbox_cache"):
        closed = close_tbox(ONTOLOGY, cache=blocked)
    assert "cannot keep the T-box closure" in caplog.text
    assert closed == close_tbox(ONTOLOGY)
    assert blocked.read_text(encoding="utf-8") == "not a directory"


def test_another_ontology_or_library_version_names_another_file_and_the_old_one_goes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    close_tbox(ONTOLOGY, cache=tmp_path)
    [first] = kept_files(tmp_path)
    other = close_tbox([*ONTOLOGY, ("<urn:x:Mug>", "<http://www.w3.org/2000/01/rdf-schema#subClassOf>", "<urn:x:Cup>")], cache=tmp_path)
    [second] = kept_files(tmp_path)
    assert second != first
    assert ("<urn:x:Mug>", "<http://www.w3.org/2000/01/rdf-schema#subClassOf>", "<urn:x:Thing>") in other.closure

    key = tbox_cache.cache_key("0" * 64)
    real_version = tbox_cache.metadata.version
    monkeypatch.setattr(tbox_cache.metadata, "version", lambda name: "999" if name == "owlrl" else real_version(name))
    assert tbox_cache.cache_key("0" * 64) != key
