"""The web page in a real headless Chromium, against a real server holding a simulated house.

The service has a token here, so every write from the page goes through its token dialog.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterator
from typing import Any

import httpx
import pytest
from pyoxigraph import NamedNode

from kb import vocabulary as v
from kb.iris import MapIris
from tests.conftest import RunningServer
from tests.helpers import detection, detections_message
from tests.vimantic.web.helpers import ARTIFACTS, load_simulation, open_map, tiny_grid
from vimantic.config import Settings
from vimantic.simulator import Simulation

TOKEN = "page-test-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}


@pytest.fixture
def server_settings() -> Settings:
    return Settings(token=TOKEN)


@pytest.fixture
def client(server: RunningServer) -> Iterator[httpx.Client]:
    with server.client(headers=AUTH) as c:
        yield c


@pytest.fixture
def house(client: httpx.Client, simulation: Simulation) -> str:
    """The simulated house, fully ingested; its map id."""
    return load_simulation(client, simulation)


def objects(client: httpx.Client, map_id: str, **params: Any) -> list[dict[str, Any]]:
    return client.get(f"/maps/{map_id}/objects", params=params).json()["objects"]  # type: ignore[no-any-return]


def shown_ids(page: Any) -> set[int]:
    return {int(i) for i in page.locator("#layer-objects g.object:visible").evaluate_all("nodes => nodes.map(n => n.dataset.id)")}


def give_token(page: Any) -> None:
    page.wait_for_selector("#token-dialog[open]")
    page.fill("#token-form input[name=token]", TOKEN)
    page.click("#token-submit")


def test_the_page_shows_the_rooms_objects_and_robots_of_the_house(page: Any, server: RunningServer, client: httpx.Client, house: str) -> None:
    described = client.get(f"/maps/{house}").json()
    shown, everything = objects(client, house), objects(client, house, min_detections=1)
    assert described["settings"]["mode"] == "default"
    assert len(everything) > len(shown) > 10  # the simulated house has objects the map shows and others it does not
    assert client.post(f"/maps/{house}/reason").status_code == 200  # the live reasoner has caught up: rooms are settled
    rooms = {r["id"]: r for r in client.get(f"/maps/{house}/rooms").json()["rooms"]}
    assert any(r["category"] for r in rooms.values())
    open_map(page, server, house)
    drawn = page.locator("#layer-rooms polygon.room").evaluate_all("nodes => nodes.map(n => [n.dataset.id, n.dataset.category])")
    assert dict(drawn) == {rid: r["category"] or "" for rid, r in rooms.items()}  # coloured by the inferred category
    assert page.locator("#layer-rooms polygon.room").count() == len(described["rooms"])
    assert page.locator("#layer-doors .door").count() == len(described["doors"])
    assert page.locator("#layer-objects g.object").count() == len(everything)
    assert shown_ids(page) == {o["id"] for o in shown}  # the service's `shown` flag, not a count of detections
    assert any(not o["shown"] and o["detections"] >= described["settings"]["gamma"] for o in everything)  # γ plays no part
    label = page.locator(f"#layer-objects g.object[data-id='{shown[0]['id']}'] text").text_content()
    assert label == f"{shown[0]['category']} {shown[0]['score']:.2f} ×{shown[0]['detections']}"
    assert f"{len(shown)} objects shown ({len(everything)} in all)" in page.text_content("#counts")
    page.wait_for_selector("#layer-robots g.robot")
    assert page.locator("#layer-robots g.robot").get_attribute("data-name") == "robot-1"
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "web-map.png"))
    page.check("#show-hidden")
    assert shown_ids(page) == {o["id"] for o in everything}
    first = described["rooms"][0]["id"]
    page.locator(f"#layer-rooms polygon.room[data-id='{first}']").dispatch_event("pointermove")
    assert page.locator("#tooltip h4").text_content() == first
    distribution = rooms[first]["distribution"]
    assert page.locator("#tooltip .bar").count() == min(6, len(distribution))
    if distribution:  # the most probable category first, with its probability
        top = max(distribution, key=lambda c: c["probability"])
        assert page.locator("#tooltip .bar").first.text_content() == f"{top['category']} {top['probability']:.2f}"


def test_a_streamed_detection_and_a_sparql_deletion_show_without_a_reload(page: Any, server: RunningServer, client: httpx.Client, house: str) -> None:
    open_map(page, server, house)
    page.evaluate("window.__notReloaded = true")
    before = {o["id"] for o in objects(client, house, min_detections=1)}
    # A teddy bear in the middle of the first room (a rectangle), seen twice, in the map frame.
    corners = client.get(f"/maps/{house}").json()["rooms"][0]["polygon"]
    x, y = (sum(c[0] for c in corners) / len(corners), sum(c[1] for c in corners) / len(corners))
    bear = [detections_message(s, detection("teddy bear", x, y, 0.3, score=0.95), robot="tester", frame="map", pose=None) for s in (1, 2)]
    for message in bear:
        assert client.post(f"/maps/{house}/ingest", json=message).json()["fused"] == 1
    (new,) = [o for o in objects(client, house) if o["id"] not in before]
    node = page.locator(f"#layer-objects g.object[data-id='{new['id']}']")
    node.wait_for(state="visible")
    assert node.get_attribute("data-category") == "teddy bear"
    assert node.locator("text").text_content() == f"teddy bear {new['score']:.2f} ×2"  # the posterior, in default mode
    # A raw write: the page hears that the map was rewritten and reads it again, without reloading itself.
    loads = int(page.evaluate("document.body.dataset.loads"))
    iris = MapIris.of(house)
    update = f"DELETE WHERE {{ GRAPH <{iris.graph}> {{ <{iris.object(new['id'])}> ?p ?o }} }}"
    assert client.post("/sparql", content=update, headers={"Content-Type": "application/sparql-update"}).status_code == 204
    node.wait_for(state="detached")
    page.wait_for_function("([n]) => Number(document.body.dataset.loads) > n", arg=[loads])
    assert page.locator("#layer-objects g.object").count() == len(objects(client, house, min_detections=1)) == len(before)
    assert page.evaluate("window.__notReloaded") is True


def test_removing_an_object_through_the_page_removes_it_from_the_store(page: Any, server: RunningServer, client: httpx.Client, house: str) -> None:
    target = max(objects(client, house), key=lambda o: o["size"]["x"] * o["size"]["y"])  # the largest: easy to click
    open_map(page, server, house)
    # Dispatched on the box itself: a smaller object standing on it could take a click at its centre.
    page.locator(f"#layer-objects g.object[data-id='{target['id']}'] rect").dispatch_event("click")
    page.wait_for_selector(f"#details-title:text('#{target['id']} {target['category']}')")
    # Default mode: the details say how probable the object is, and its category distribution.
    props = dict(zip(page.locator("#details-props dt").all_text_contents(), page.locator("#details-props > dd").all_text_contents(), strict=True))
    assert props["existence"] == f"{target['existence']:.2f}"
    assert props["shown"] == f"yes: existence {target['existence']:.2f} ≥ 0.80"
    ranked = sorted(target["categories"].items(), key=lambda item: -item[1])
    assert page.locator("#details-categories .bar").all_text_contents() == [f"{c} {p:.2f}" for c, p in ranked]
    rows = page.locator("#detections-table tbody tr")
    assert rows.count() == min(target["detections"], 500)
    page.click("#remove-object")
    give_token(page)
    page.locator(f"#layer-objects g.object[data-id='{target['id']}']").wait_for(state="detached")
    assert page.locator("#details").is_hidden()
    iris = MapIris.of(house)
    graph, node = NamedNode(iris.graph), NamedNode(iris.object(target["id"]))
    kb = server.service.kb
    assert not kb.ask("ASK { GRAPH ?graph { ?object ?p ?o } }", {"graph": graph, "object": node})
    assert not kb.ask(f"ASK {{ GRAPH ?graph {{ ?d <{v.IS_PART_OF}> ?object }} }}", {"graph": graph, "object": node})
    assert client.get(f"/maps/{house}/objects/{target['id']}").status_code == 404


def test_the_settings_panel_saves_every_setting_in_both_modes(page: Any, server: RunningServer, client: httpx.Client, house: str) -> None:
    camera = {"yaw": 0.1, "z": 1.1, "hfov": 1.0, "vfov": 0.75, "min_range": 0.3, "max_range": 4.5}
    start = {**client.get(f"/maps/{house}/settings").json(), "camera": camera}
    assert start["mode"] == "default" and client.put(f"/maps/{house}/settings", json=start).status_code == 200
    shown_before = {o["id"] for o in objects(client, house)}
    # A threshold that shows the most probable of the hidden objects.
    threshold = math.floor(max(o["existence"] for o in objects(client, house, min_detections=1) if not o["shown"]) * 100) / 100
    open_map(page, server, house)
    page.click("#settings-panel summary")
    form = "#settings-form"
    greyed = lambda mode: page.locator(f"{form} fieldset[data-mode={mode}]").evaluate("f => f.disabled")  # noqa: E731
    assert page.input_value(f"{form} select[name=mode]") == "default"
    assert page.input_value(f"{form} input[name=gamma]") == "2" and greyed("paper") and not greyed("default")
    page.fill(f"{form} input[name=existence_threshold]", str(threshold))
    page.fill(f"{form} input[name=fusion_max_distance]", "3.5")
    page.uncheck(f"{form} input[name=negative_evidence]")
    page.click(f"{form} button[type=submit]")
    give_token(page)
    page.wait_for_selector("#settings-status.ok")
    saved = client.get(f"/maps/{house}/settings").json()
    # Every setting sent, the camera as it was read (PUT replaces them all).
    assert saved == {**start, "existence_threshold": threshold, "fusion_max_distance": 3.5, "negative_evidence": False}
    shown = {o["id"] for o in objects(client, house)}
    assert shown > shown_before and shown_ids(page) == shown  # a lower threshold shows more objects, at once
    # The paper's rules: its fields are the live ones now; the default fusion's are still sent, as they were.
    page.select_option(f"{form} select[name=mode]", "paper")
    assert greyed("default") and not greyed("paper")
    page.fill(f"{form} input[name=gamma]", "1")
    page.fill(f"{form} input[name=merge_distance]", "0.2")
    page.click(f"{form} button[type=submit]")  # the token is remembered for the page's session
    page.wait_for_selector("#settings-status.ok")
    assert client.get(f"/maps/{house}/settings").json() == {**saved, "mode": "paper", "gamma": 1, "merge_distance": 0.2}
    assert shown_ids(page) == {o["id"] for o in objects(client, house, min_detections=1)}  # γ = 1 shows every object
    # A value the service refuses is shown, and nothing is saved.
    page.fill(f"{form} input[name=max_distance]", "5000")
    page.click(f"{form} button[type=submit]")
    page.wait_for_selector("#settings-status.error")
    assert "not saved" in page.text_content("#settings-status")
    assert client.get(f"/maps/{house}/settings").json()["max_distance"] == 2.0


def test_the_task_box_shows_the_candidates_on_the_map(page: Any, server: RunningServer, client: httpx.Client, house: str) -> None:
    category = objects(client, house)[0]["category"]
    answer = client.post(f"/maps/{house}/tasks/find-object", json={"category": category, "robot": "robot-1", "limit": 5}).json()
    open_map(page, server, house)
    page.fill("#task-input", f"find {category} from robot robot-1")
    page.press("#task-input", "Enter")
    page.wait_for_selector("#task-candidates li")
    items = page.locator("#task-candidates li")
    assert [int(i) for i in items.evaluate_all("nodes => nodes.map(n => n.dataset.id)")] == [c["id"] for c in answer["candidates"]]
    highlighted = page.locator("#layer-objects g.object.candidate").evaluate_all("nodes => nodes.map(n => Number(n.dataset.id))")
    assert sorted(highlighted) == sorted(c["id"] for c in answer["candidates"])
    assert page.locator("#layer-task line.task-line").count() == len(answer["candidates"])
    first = page.locator("#layer-task line.best")
    assert float(first.get_attribute("x1")) == pytest.approx(answer["start"]["x"])
    page.fill("#task-input", "find unicorn from robot robot-1")
    page.press("#task-input", "Enter")
    page.wait_for_selector("#task-result .error")
    assert "unknown category 'unicorn'" in page.text_content("#task-result")
    assert page.locator("#layer-task line").count() == 0
    unseen = next(c for c in ("hair drier", "teddy bear", "scissors", "toaster") if not objects(client, house, category=c, min_detections=1))
    places = client.post(f"/maps/{house}/tasks/find-object", json={"category": unseen, "robot": "robot-1", "limit": 5}).json().get("places", [])
    page.fill("#task-input", f"find {unseen} from robot robot-1")
    page.press("#task-input", "Enter")
    if places:  # none seen: where the priors say to look
        page.wait_for_selector("#task-places li")
        assert page.locator("#task-places li").count() == len(places)
        assert page.locator("#layer-task circle.task-place").count() == len(places)
    else:
        page.wait_for_selector(f"#task-result p:text('no {unseen} is known')")


def test_connecting_a_robot_shows_the_services_answer(page: Any, server: RunningServer, house: str) -> None:
    open_map(page, server, house)
    page.click("#connect-robot")
    page.fill("#robot-form input[name=name]", "visitor")
    page.fill("#robot-form input[name=url]", "http://not-a-websocket")
    page.click("#robot-submit")
    assert "starts with ws://" in page.text_content("#robot-status")
    page.fill("#robot-form input[name=url]", "ws://127.0.0.1:9")  # loopback; nothing listens there
    robots_route = re.compile(r"/maps/[^/]+/robots$")
    with page.expect_response(robots_route) as caught:
        page.click("#robot-submit")
    response = caught.value
    assert response.request.post_data_json == {"name": "visitor", "url": "ws://127.0.0.1:9"}
    if response.status == 401:  # the route exists and wants the token: the page asks for it and tries again
        with page.expect_response(robots_route) as again:
            give_token(page)
        response = again.value
    status = page.locator("#robot-status")
    page.wait_for_function("!document.querySelector('#robot-status').textContent.includes('connecting')")
    if response.ok:
        assert "asked the service to connect to visitor" in status.text_content()
    elif response.status in (404, 405):
        assert f"cannot connect out to robots: POST /maps/{house}/robots answered {response.status}" in status.text_content()
    else:
        assert response.json()["error"] in status.text_content()


def test_names_from_robots_and_layouts_are_shown_as_text_never_run(page: Any, server: RunningServer, client: httpx.Client) -> None:
    hostile = "<img/src=x/onerror=window.__pwned=1>"
    layout = {"rooms": [{"id": hostile, "polygon": [[0, 0], [4, 0], [4, 3], [0, 3]]}], "doors": []}
    assert client.put("/maps/hostile", json=layout).status_code == 201
    label = detection("bottle", 1.0, 1.0, 0.5, score=0.9)
    for seq in (1, 2):
        client.post("/maps/hostile/ingest", json=detections_message(seq, label, robot=hostile, frame="map", pose=None))
    client.post("/maps/hostile/ingest", json={"type": "localization", "robot": hostile, "seq": 3, "stamp": 1003.0, "pose": {"x": 2, "y": 2, "z": 0, "yaw": 0}})
    open_map(page, server, "hostile")
    page.wait_for_selector("#layer-robots g.robot")
    assert page.locator("#layer-rooms .room-label").text_content() == hostile
    assert hostile in page.locator("#layer-robots g.robot text").text_content()
    page.locator("#layer-objects g.object rect").dispatch_event("click")
    page.wait_for_selector("#detections-table tbody tr")
    assert page.locator("#detections-table tbody td").nth(1).text_content() == hostile
    assert page.locator("img").count() == 0 and page.evaluate("window.__pwned") is None


def test_the_occupancy_grid_and_asserted_room_categories_are_drawn(page: Any, server: RunningServer, client: httpx.Client) -> None:
    layout = {"rooms": [{"id": "k1", "polygon": [[0, 0], [1.5, 0], [1.5, 1], [0, 1]], "category": "kitchen"},
                        {"id": "c1", "polygon": [[1.5, 0], [3, 0], [3, 1], [1.5, 1]]}], "doors": [{"rooms": ["k1", "c1"], "at": [1.5, 0.5]}]}
    assert client.put("/maps/gridded", json=layout).status_code == 201
    assert client.put("/maps/gridded/grid", json=tiny_grid()).status_code == 200
    with page.expect_response(re.compile(r"/maps/gridded/grid\.png")) as picture:
        open_map(page, server, "gridded")
    assert picture.value.status == 200 and picture.value.headers["content-type"] == "image/png"
    image = page.locator("#layer-grid image")
    # 3 × 2 cells of 0.5 m with the lower-left corner at the origin: drawn from (0, -1) in SVG coordinates.
    assert [float(image.get_attribute(a)) for a in ("x", "y", "width", "height")] == [0.0, -1.0, 1.5, 1.0]
    kitchen = page.locator("#layer-rooms polygon[data-id=k1]")
    assert kitchen.get_attribute("data-category") == "kitchen" and kitchen.get_attribute("fill") == "#f4a261"
