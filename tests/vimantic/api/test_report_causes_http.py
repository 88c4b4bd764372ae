"""`POST /maps/{map}/report` through a real uvicorn: where the errors come from, in the JSON, with the SPARQL it ran."""

from __future__ import annotations

from tests.conftest import RunningServer
from tests.helpers import map_statements
from tests.queries.error_houses import TRUTH, furnish


def test_the_report_json_names_the_cause_of_each_error(server: RunningServer) -> None:
    furnish(server.service)
    before = map_statements(server.service.kb, "errs")
    odd = {**TRUTH["objects"][6], "id": 'tv" } ; DROP ALL ; #'}  # tv_0 again, under an id that is SPARQL-looking text
    truth = {**TRUTH, "objects": [*TRUTH["objects"][:6], odd, *TRUTH["objects"][7:]]}
    with server.client() as http:
        answer = http.post("/maps/errs/report", json=truth, params={"explain": "true"})
    assert answer.status_code == 200
    body = answer.json()
    assert (body["distance"]["right"], body["distance"]["wrong"], body["distance"]["undetected"]) == (4, 4, 8)  # as before
    errors = body["errors"]
    assert errors["criterion"] == "distance"
    assert errors["causes"] == {
        "false_positives": {"confusion": 1, "duplicate": 1, "misplaced": 1, "phantom": 1},
        "false_negatives": {"never-seen": 2, "below-threshold": 1, "confusion": 1, "filtered": 1, "merged": 1, "misplaced": 1, "removed": 1},
    }
    vase = next(e for e in errors["false_positives"] if e["object"] == 5)
    assert vase["explanation"] == "a phantom: seen by one robot only (r1), 3 times"
    assert vase["robots"] == [{"name": "r1", "detections": 3, "mean_score": 0.9, "first_seen": 1010.0, "last_seen": 1012.0}]
    by_ref = {e["reference"]: e for e in errors["false_negatives"]}
    assert by_ref["chair_0"]["explanation"] == "fused into #2, a couch"
    assert by_ref["chair_0"]["fused"] == [{"object": 2, "category": "couch", "detections": 3, "shown": True, "counted": True, "matched": None}]
    assert by_ref["bottle_0"]["filtered"] == {"low-score": 3, "too-far": 1}
    assert by_ref[odd["id"]]["explanation"] == "never seen"
    names = [run["name"] for run in body["explain"]]
    assert names.count("queries/report_object_sources") == 4 and names.count("queries/report_detections") == 1
    sources = next(run for run in body["explain"] if run["name"] == "queries/report_object_sources")
    assert sources["bindings"]["object"].startswith("<https://w3id.org/vimantic/map/errs/object/")
    assert map_statements(server.service.kb, "errs") == before  # a report writes nothing
