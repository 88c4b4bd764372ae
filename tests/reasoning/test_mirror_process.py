"""The reasoner's mirrors in a child process: the same answers as in the thread, and a dead child costs a reload only."""

from __future__ import annotations

import os
import signal

import pytest

from reasoning import LiveReasoning, reason_map
from reasoning.mirror_process import MirrorProcess
from reasoning.mirrors import GraphChanges, Mirrors, MirrorsLost
from reasoning.schema import compile_schema
from tests.reasoning.builders import new_map, see
from tests.reasoning.test_live import inferred
from vimantic.service import Service

SUB = "<http://www.w3.org/2000/01/rdf-schema#subClassOf>"
TYPE = "<http://www.w3.org/1999/02/22-rdf-syntax-ns#type>"
SCHEMA = [("<urn:Cup>", SUB, "<urn:Tableware>"), ("<urn:Tableware>", SUB, "<urn:Thing>")]


def cup(n: int) -> str:
    return f"<urn:c{n}> {TYPE} <urn:Cup> ."


def test_the_process_answers_as_the_thread_does() -> None:
    schema = compile_schema(SCHEMA)
    local, child = Mirrors(schema, ()), MirrorProcess(schema, ())
    try:
        dump = (cup(1) + "\n").encode()
        assert local.load("m", dump, [], b"") == child.load("m", dump, [], b"")
        steps = [
            [GraphChanges([], {}, [cup(2), cup(3)])],
            [GraphChanges([cup(2)], {}, []), GraphChanges([], {"urn:c4": [cup(4)]}, [])],
            [GraphChanges([], {"urn:c4": []}, [])],  # a replaced subject removed: its entailments go too
        ]
        for changes in steps:
            here, there = local.update("m", changes, set(), set()), child.update("m", changes, set(), set())
            assert (here.added, here.removed) == (there.added, there.removed)
        assert there.removed == {("<urn:c4>", TYPE, "<urn:Tableware>"), ("<urn:c4>", TYPE, "<urn:Thing>")}
        with pytest.raises(KeyError):
            child.update("unknown", [], set(), set())  # the child's error is raised in the caller
    finally:
        child.close()


def test_a_killed_child_is_replaced_and_says_its_maps_are_lost() -> None:
    child = MirrorProcess(compile_schema(SCHEMA), ())
    try:
        child.load("m", (cup(1) + "\n").encode(), [], b"")
        assert child.pid is not None
        os.kill(child.pid, signal.SIGKILL)
        with pytest.raises(MirrorsLost):
            child.update("m", [], set(), set())
        assert child.restarts == 1
        with pytest.raises(KeyError):
            child.update("m", [], set(), set())  # the new child knows no map
        assert child.load("m", b"", [], b"").inferred == 0
    finally:
        child.close()


def test_live_reasoning_reloads_its_maps_when_its_process_dies(service: Service) -> None:
    live = LiveReasoning(service.kb, service.ingestion, process=True)
    try:
        iris = new_map(service)
        seq = see(service, "home", "toilet", 3, start_seq=1)
        live.settled().result()
        mirrors = live.mirrors
        assert isinstance(mirrors, MirrorProcess) and mirrors.pid is not None
        os.kill(mirrors.pid, signal.SIGKILL)
        seq = see(service, "home", "bed", 3, start_seq=seq)
        service.ingestion.delete_object("home", 1).result()
        live.settled().result()
        assert mirrors.restarts == 1
        assert inferred(service, iris) == reason_map(service.kb, "home").output()
    finally:
        live.close()


def test_ctrl_c_in_the_terminal_leaves_the_child_to_its_parent() -> None:
    # Ctrl-C signals the whole process group; the service shuts down gracefully and still needs its reasoner.
    child = MirrorProcess(compile_schema(SCHEMA), ())
    try:
        child.load("m", b"", [], b"")
        assert child.pid is not None
        os.kill(child.pid, signal.SIGINT)
        assert child.update("m", [GraphChanges([], {}, [cup(1)])], set(), set()).added
        assert child.restarts == 0
    finally:
        child.close()
