"""`GET /maps/{map}/rooms`, `POST /maps/{map}/rooms` (another ontology) and `POST /maps/{map}/reason`, on a real server."""

from __future__ import annotations

import time

import httpx

from tests.conftest import RunningServer, start_server, upstream_file
from tests.helpers import detection, detections_message, layout, ndjson
from tests.reasoning.builders import new_map, see
from vimantic.config import Settings
from vimantic.service import Service


def fresh(server: RunningServer) -> None:
    """Wait until the server's live reasoner has committed every queued job."""
    server.service.reasoning.settled().result()


def test_rooms_show_the_category_distribution_and_why(server: RunningServer) -> None:
    new_map(server.service)
    see(server.service, "home", "toilet", 3, start_seq=1)
    fresh(server)
    with server.client() as client:
        answer = client.get("/maps/home/rooms").json()
    rooms = {r["id"]: r for r in answer["rooms"]}
    bath = rooms["bath"]
    assert bath["category"] == "bathroom" and bath["crisp"] == ["bathroom"] and bath["inferred"] == "bathroom"
    assert bath["best"]["category"] == "bathroom"
    assert abs(sum(c["probability"] for c in bath["distribution"]) - 1.0) < 1e-3
    assert bath["explanation"]["crisp"][0]["objects"][0]["category"] == "toilet"
    assert bath["explanation"]["probabilistic"][0]["objects"][0]["detections"] == 3
    assert answer["consistent"] is True and rooms["bed"]["category"] is None


def test_vimantics_model_is_an_option_and_a_bad_model_is_refused(server: RunningServer) -> None:
    new_map(server.service)
    see(server.service, "home", "toilet", 3, start_seq=1)
    with server.client() as client:
        paper = client.get("/maps/home/rooms", params={"model": "paper"})
        bad = client.get("/maps/home/rooms", params={"model": "astrology"})
        missing = client.get("/maps/nowhere/rooms")
    assert paper.status_code == 200 and paper.json()["model"] == "paper"
    assert {r["id"]: r["best"]["category"] for r in paper.json()["rooms"]}["bath"] == "bathroom"
    assert bad.status_code == 422 and "model" in bad.json()["error"]
    assert missing.status_code == 404 and "nowhere" in missing.json()["error"]


def test_an_inconsistent_room_is_reported_not_a_crash(server: RunningServer) -> None:
    new_map(server.service)
    seq = see(server.service, "home", "bed", 3, start_seq=1)
    see(server.service, "home", "toilet-in-bed", 3, start_seq=seq)
    fresh(server)
    with server.client() as client:
        response = client.get("/maps/home/rooms")
    assert response.status_code == 200
    answer = response.json()
    assert answer["consistent"] is False
    bed = {r["id"]: r for r in answer["rooms"]}["bed"]
    assert bed["issues"][0]["rule"] == "cax-dw" and bed["issues"][0]["resources"] == [bed["iri"]]


def test_rooms_with_the_upstream_ontology_use_its_alignment_and_priors(server: RunningServer) -> None:
    new_map(server.service)
    see(server.service, "home", "toilet", 3, start_seq=1)
    data = upstream_file("SemanticMap.owl").read_bytes()
    with httpx.Client(base_url=server.url, timeout=300.0) as client:  # owlrl closes the aligned T-box once (seconds)
        response = client.post("/maps/home/rooms", content=data, headers={"Content-Type": "application/rdf+xml"})
    assert response.status_code == 200, response.text
    answer = response.json()
    assert answer["ontology"] == "request body"
    bath = {r["id"]: r for r in answer["rooms"]}["bath"]
    assert bath["crisp"] == ["bathroom"] and bath["best"]["probability"] > 0.5
    assert {c["category"] for c in bath["distribution"]} == {"bathroom", "bedroom", "dressing room", "kitchen", "living room"}


def test_a_body_that_is_not_an_ontology_is_refused_and_changes_nothing(server: RunningServer) -> None:
    new_map(server.service)
    with server.client() as client:
        before = client.get("/maps/home/rooms").json()
        garbage = client.post("/maps/home/rooms", content=b"<rdf:RDF oops", headers={"Content-Type": "application/rdf+xml"})
        empty = client.post("/maps/home/rooms", content=b"", headers={"Content-Type": "text/turtle"})
        after = client.get("/maps/home/rooms").json()
    assert garbage.status_code == 422 and "RDF/XML" in garbage.json()["error"]
    assert empty.status_code == 422
    assert before == after


def test_reason_rebuilds_the_inferred_graph(server: RunningServer) -> None:
    new_map(server.service)
    see(server.service, "home", "toilet", 3, start_seq=1)
    with server.client() as client:
        response = client.post("/maps/home/reason")
        missing = client.post("/maps/nowhere/reason")
    assert response.status_code == 200, response.text
    body = response.json()
    assert body["asserted"] > 0 and body["inferred"] > 0 and body["consistent"] is True
    assert missing.status_code == 404
    assert server.service.kb.ask(
        "ASK { GRAPH <https://w3id.org/vimantic/map/home/inferred> { <https://w3id.org/vimantic/map/home/room/bath> a <https://w3id.org/vimantic/ontology#Bathroom> } }"
    )


def test_posting_needs_the_token_when_the_service_has_one(service: Service) -> None:
    uv, thread, url = start_server(service, Settings(token="sesame"))
    try:
        new_map(service)
        with httpx.Client(base_url=url, timeout=30) as client:
            refused = client.post("/maps/home/reason")
            allowed = client.post("/maps/home/reason", headers={"Authorization": "Bearer sesame"})
            read = client.get("/maps/home/rooms")
        assert refused.status_code == 401 and allowed.status_code == 200 and read.status_code == 200
    finally:
        uv.should_exit = True
        thread.join(10)


def test_the_live_reasoner_follows_ingest_through_the_http_api(server: RunningServer) -> None:
    with server.client() as client:
        client.put("/maps/flat", json=layout().model_dump())
        body = ndjson(*(detections_message(i, detection("toilet", 1.0, 1.0, 0.4, size=(0.65, 0.4, 0.78)), frame="map", pose=(0.5, 1.0, 0.0)) for i in range(1, 4)))
        assert client.post("/maps/flat/ingest", content=body, headers={"Content-Type": "application/x-ndjson"}).status_code == 200
        deadline = time.monotonic() + 30
        while True:
            rooms = {r["id"]: r for r in client.get("/maps/flat/rooms").json()["rooms"]}
            if rooms["kitchen1"]["crisp"] == ["bathroom"] or time.monotonic() > deadline:
                break
            fresh(server)
    assert rooms["kitchen1"]["crisp"] == ["bathroom"]
