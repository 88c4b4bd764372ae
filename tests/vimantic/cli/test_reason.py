"""`vimantic reason MAP` on the embedded store and against a server: the table, --explain, --json, exit codes."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tests.conftest import RunningServer, upstream_file
from tests.helpers import detection, detections_message
from tests.reasoning.builders import PLACES, new_map, see
from vimantic.cli import app
from vimantic.cli import commands  # noqa: F401  (registers the commands)
from vimantic.service import Service

runner = CliRunner()


@pytest.fixture
def store(tmp_path: Path) -> Path:
    """A store directory with map "home": a toilet seen three times in room "bath" (closed again, so unlocked)."""
    path = tmp_path / "data"
    with Service.open(path) as service:
        new_map(service)
        see(service, "home", "toilet", 3, start_seq=1)
    return path


def test_reason_prints_the_rooms_and_writes_the_inferred_graph(store: Path) -> None:
    result = runner.invoke(app, ["reason", "home", "--data", str(store)])
    assert result.exit_code == 0, result.output
    assert "bath" in result.output and "bathroom" in result.output
    with Service.open(store) as service:
        assert service.kb.ask(
            "ASK { GRAPH <https://w3id.org/vimantic/map/home/inferred> { <https://w3id.org/vimantic/map/home/room/bath> a <https://w3id.org/vimantic/ontology#Bathroom> } }"
        )


def test_explain_says_which_objects_decided(store: Path) -> None:
    result = runner.invoke(app, ["reason", "home", "--data", str(store), "--explain", "bath"])
    assert result.exit_code == 0, result.output
    assert "crisp: bathroom because it contains toilet #1" in result.output
    assert re.search(r"toilet #1: score 0\.\d\d, 3 detections, weight", result.output)


def test_json_and_full_give_the_apis_shape_and_the_closure(store: Path) -> None:
    result = runner.invoke(app, ["reason", "home", "--data", str(store), "--json", "--full", "--model", "paper"])
    assert result.exit_code == 0, result.output
    answer = json.loads(result.output)
    assert answer["model"] == "paper" and answer["closure"]["inferred"] > 0
    assert {r["id"] for r in answer["rooms"]} == {"bath", "bed"}


def test_bad_input_exits_2(store: Path, tmp_path: Path) -> None:
    unknown_room = runner.invoke(app, ["reason", "home", "--data", str(store), "--explain", "attic"])
    unknown_map = runner.invoke(app, ["reason", "nowhere", "--data", str(store)])
    bad_model = runner.invoke(app, ["reason", "home", "--data", str(store), "--model", "astrology"])
    (tmp_path / "bad.ttl").write_text("this is { not turtle")
    bad_ontology = runner.invoke(app, ["reason", "home", "--data", str(store), "--ontology", str(tmp_path / "bad.ttl")])
    missing_ontology = runner.invoke(app, ["reason", "home", "--data", str(store), "--ontology", str(tmp_path / "none.owl")])
    assert unknown_room.exit_code == 2 and "attic" in unknown_room.output
    assert unknown_map.exit_code == 2 and "nowhere" in unknown_map.output
    assert bad_model.exit_code == 2
    assert bad_ontology.exit_code == 2 and "not an RDF/XML or Turtle" in bad_ontology.output
    assert missing_ontology.exit_code == 2


def test_an_inconsistent_map_exits_1(tmp_path: Path) -> None:
    path = tmp_path / "data"
    with Service.open(path) as service:
        new_map(service)
        seq = see(service, "home", "bed", 3, start_seq=1)
        see(service, "home", "toilet-in-bed", 3, start_seq=seq)
    result = runner.invoke(app, ["reason", "home", "--data", str(path)])
    assert result.exit_code == 1, result.output
    assert "inconsistent" in result.output and "cax-dw" in result.output


def test_the_upstream_ontology_is_used_with_ontology(store: Path) -> None:
    owl = upstream_file("SemanticMap.owl")
    result = runner.invoke(app, ["reason", "home", "--data", str(store), "--ontology", str(owl), "--json"])
    assert result.exit_code == 0, result.output
    answer = json.loads(result.output)
    assert answer["ontology"] == "SemanticMap.owl"
    assert {r["id"]: r["category"] for r in answer["rooms"]}["bath"] == "bathroom"


def test_reason_against_a_server(server: RunningServer) -> None:
    new_map(server.service)
    see(server.service, "home", "toilet", 3, start_seq=1)
    result = runner.invoke(app, ["reason", "home", "--server", server.url, "--full", "--json"])
    assert result.exit_code == 0, result.output
    answer = json.loads(result.output)
    assert {r["id"]: r["category"] for r in answer["rooms"]}["bath"] == "bathroom"
    assert answer["closure"]["inferred"] > 0
    missing = runner.invoke(app, ["reason", "nowhere", "--server", server.url])
    assert missing.exit_code == 2 and "404" in missing.output


def test_commands_on_the_embedded_store_keep_the_inferred_graph_fresh(tmp_path: Path) -> None:
    """`vimantic ingest --data` reasons as a server would: the bathroom is inferred without `vimantic reason`."""
    path = tmp_path / "data"
    with Service.open(path) as service:
        new_map(service)
    x, y, size = PLACES["toilet"]
    stream = tmp_path / "toilet.ndjson"
    stream.write_text("\n".join(
        json.dumps(detections_message(seq, detection("toilet", x, y, size[2] / 2, score=0.9, size=size), frame="map", pose=(x - 0.5, y, 0.0)))
        for seq in (1, 2, 3)
    ))
    result = runner.invoke(app, ["ingest", "home", str(stream), "--data", str(path)])
    assert result.exit_code == 0, result.output
    with Service.open(path) as service:
        assert service.kb.ask(
            "ASK { GRAPH <https://w3id.org/vimantic/map/home/inferred> { <https://w3id.org/vimantic/map/home/room/bath> a <https://w3id.org/vimantic/ontology#Bathroom> } }"
        )
