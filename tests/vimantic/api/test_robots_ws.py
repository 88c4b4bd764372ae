"""`WS /maps/{map}/robots/{robot}` through a real uvicorn over an on-disk store, with real `websockets` clients."""

from __future__ import annotations

import asyncio
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from pyoxigraph import NamedNode
from websockets.asyncio.client import ClientConnection, connect
from websockets.exceptions import ConnectionClosed, InvalidStatus

from kb.iris import MapIris
from tests.conftest import RunningServer
from tests.helpers import TWO_ROOMS, detection, detections_message, localization, map_statements
from tests.vimantic.live_server import LiveServer, store_counts
from vimantic.client import RobotClient
from vimantic.config import Settings
from vimantic.service import Service
from vimantic.simulator import generate


def ws_url(server: RunningServer | LiveServer, robot: str = "r1", map_id: str = "anto") -> str:
    return f"{server.url.replace('http://', 'ws://')}/maps/{map_id}/robots/{robot}"


@pytest.fixture
def anto(server: RunningServer) -> RunningServer:
    with server.client() as c:
        assert c.put("/maps/anto", json=TWO_ROOMS).status_code == 201
    return server


@pytest.fixture
def limited(tmp_path: Path) -> Iterator[LiveServer]:
    """A second service whose robot sockets allow 20 messages/s, 20 at once, 4 in flight."""
    settings = Settings(ws_max_rate=20.0, ws_burst=20, ws_max_in_flight=4, ws_max_frame_bytes=4096)
    with Service.open(tmp_path / "limited") as service:
        live = LiveServer(service, settings).start()
        with httpx.Client(base_url=live.url) as c:
            assert c.put("/maps/anto", json=TWO_ROOMS).status_code == 201
        yield live
        live.stop()


async def hello(ws: ClientConnection) -> dict[str, Any]:
    frame = json.loads(await ws.recv())
    assert frame["type"] == "hello"
    return frame  # type: ignore[no-any-return]


async def answer(ws: ClientConnection) -> dict[str, Any]:
    return json.loads(await ws.recv())  # type: ignore[no-any-return]


def detections_of(service: Service, map_id: str = "anto") -> set[str]:
    rows = service.kb.select(
        "PREFIX vm: <https://w3id.org/vimantic/ontology#> SELECT ?graph ?d WHERE { GRAPH ?graph { ?d a vm:Detection } }",
        {"graph": NamedNode(MapIris.of(map_id).graph)},
    )
    return {row["d"] for row in rows}


def test_each_message_is_acknowledged_once_it_is_in_the_store(anto: RunningServer) -> None:
    service = anto.service
    seen: list[tuple[float, float, Any]] = []

    async def run() -> None:
        async with connect(ws_url(anto)) as ws:
            limits = await hello(ws)
            assert limits["map"] == "anto" and limits["robot"] == "r1" and limits["max_in_flight"] == 64
            await ws.send(json.dumps(localization(1, 2.5, 1.5, 0.3, stamp=1000.0)))
            assert await answer(ws) == {"ack": 1}
            link = service.fleet.get("anto", "r1")
            assert link is not None and link.transport == "websocket" and link.connected
            robot = service.kb.select(
                "PREFIX vm: <https://w3id.org/vimantic/ontology#> SELECT ?graph ?x ?y ?seen WHERE { GRAPH ?graph { ?r a vm:Robot ; vm:x ?x ; vm:y ?y ; vm:lastSeen ?seen } }",
                {"graph": NamedNode(MapIris.of("anto").graph)},
            )
            seen.extend((row["x"], row["y"], row["seen"]) for row in robot)
            for seq in (2, 3):
                await ws.send(json.dumps(detections_message(seq, detection(), detection("chair", y=0.5, size=(0.5, 0.5, 0.9)))))
                assert await answer(ws) == {"ack": seq}
                # The ack comes after the commit: the detections are readable the moment it arrives.
                assert len(detections_of(service)) == 2 * (seq - 1)

    asyncio.run(run())
    assert [(x, y) for x, y, _ in seen] == [(2.5, 1.5)]
    assert str(seen[0][2]).startswith("1970-01-01T00:16:40")
    link = service.fleet.get("anto", "r1")
    assert link is not None and link.messages == 3 and link.errors == 0


def test_a_connection_killed_mid_stream_and_resent_stores_nothing_twice(anto: RunningServer) -> None:
    messages = [detections_message(seq, detection(), detection(x=1.5, y=0.4)) for seq in range(1, 41)]

    async def run() -> list[dict[str, Any]]:
        ws = await connect(ws_url(anto))
        await hello(ws)
        for message in messages[:30]:
            await ws.send(json.dumps(message))
        await answer(ws)  # at least one is stored before the line goes dead
        ws.transport.abort()  # no close handshake: the robot's link just drops
        async with connect(ws_url(anto)) as again:
            await hello(again)
            for message in messages:  # everything resent, as a client that lost track of its acks would
                await again.send(json.dumps(message))
            return [await answer(again) for _ in messages]

    answers = asyncio.run(run())
    assert [a["ack"] for a in answers] == list(range(1, 41))  # in seq order
    assert sum(1 for a in answers if a.get("duplicate")) >= 1
    counts = store_counts(anto.service, "anto")
    assert counts["detections"] == 80 and counts["frames"] == 40
    assert counts["linked"] == counts["counted"] == 80  # no detection fused twice


BAD_FRAMES = [
    ("not json", None, "Invalid JSON"),
    ("[1, 2]", None, "message"),
    ('{"type": "localization", "robot": "r1", "seq": 7, "stamp": 1, "pose": {"x": NaN, "y": 0}}', 7, "finite number"),
    ('{"type": "localization", "robot": "r1", "seq": "seven", "stamp": 1, "pose": {"x": 0, "y": 0}}', None, "seq"),
    (json.dumps(detections_message(8, detection(size=(-1.0, 0.1, 0.1)))), 8, "size.x"),
    (json.dumps(detections_message(9, detection(score=1.5))), 9, "score"),
    (json.dumps({"type": "teleport", "robot": "r1", "seq": 10}), 10, "type"),
    (json.dumps(detections_message(11, detection(), pose=None)), 11, "robot_pose or an earlier localization"),
    (json.dumps(detections_message(12, detection(), robot="r2")), 12, "belongs to robot 'r1'"),
    (json.dumps(detections_message(13, detection("chair' } ; DROP ALL ; #"))), None, None),  # stored as a label, harmlessly
]


def test_malformed_frames_get_error_frames_and_the_connection_and_service_survive(anto: RunningServer) -> None:
    before = map_statements(anto.service.kb, "anto")

    after_refusals: set[str] = set()

    async def run() -> tuple[list[dict[str, Any]], dict[str, Any]]:
        async with connect(ws_url(anto)) as ws:
            await hello(ws)
            answers = []
            for text, _, _ in BAD_FRAMES[:-1]:
                await ws.send(text)
                answers.append(await answer(ws))
            await ws.send(b"\x00\x01binary")
            answers.append(await answer(ws))
            after_refusals.update(map_statements(anto.service.kb, "anto"))
            await ws.send(BAD_FRAMES[-1][0])
            return answers, await answer(ws)

    answers, injection = asyncio.run(run())
    for (_, seq, expected), got in zip(BAD_FRAMES[:-1], answers, strict=False):
        assert expected in got["error"] and got.get("seq") == seq and "ack" not in got
    assert "text frame" in answers[-1]["error"]
    assert after_refusals == before  # the refused frames wrote nothing
    assert injection == {"ack": 13}
    labels = anto.service.kb.select(
        "PREFIX vm: <https://w3id.org/vimantic/ontology#> SELECT ?graph ?label WHERE { GRAPH ?graph { ?d vm:detectedLabel ?label } }",
        {"graph": NamedNode(MapIris.of("anto").graph)},
    )
    assert [row["label"] for row in labels] == ["chair' } ; DROP ALL ; #"]
    with anto.client() as c:
        assert c.get("/healthz").json()["status"] == "ok"
    link = anto.service.fleet.get("anto", "r1")
    assert link is not None and link.errors == len(answers) and link.messages == 1


def test_an_oversized_frame_closes_with_1009_and_nothing_is_written(limited: LiveServer) -> None:
    big = detections_message(1, *[detection(x=1.0 + i * 0.01) for i in range(60)])  # about 9 KB, over 4 KB
    before = map_statements(limited.service.kb, "anto")

    async def run() -> tuple[int | None, str, dict[str, Any]]:
        async with connect(ws_url(limited)) as ws:
            assert (await hello(ws))["max_frame_bytes"] == 4096
            await ws.send(json.dumps(big))
            with pytest.raises(ConnectionClosed):
                await ws.recv()
            code, reason = ws.close_code, ws.close_reason
        async with connect(ws_url(limited)) as ws:  # the service takes new connections
            await hello(ws)
            await ws.send(json.dumps(detections_message(2, detection())))
            return code, reason or "", await answer(ws)

    code, reason, after = asyncio.run(run())
    assert code == 1009 and "over the limit of 4096 bytes" in reason
    assert after == {"ack": 2}
    assert not any("/detection/r1/1/" in s for s in map_statements(limited.service.kb, "anto") - before)


def test_unknown_maps_and_invalid_names_close_with_a_reason(anto: RunningServer) -> None:
    async def closed(url: str) -> tuple[int | None, str | None]:
        async with connect(url) as ws:
            with pytest.raises(ConnectionClosed):
                await ws.recv()
            return ws.close_code, ws.close_reason

    base = anto.url.replace("http://", "ws://")
    assert asyncio.run(closed(f"{base}/maps/nowhere/robots/r1")) == (4404, "there is no map 'nowhere'; create it with PUT /maps/nowhere")
    code, reason = asyncio.run(closed(f"{base}/maps/anto/robots/two%20words"))
    assert code == 1008 and "robot name" in (reason or "")
    code, reason = asyncio.run(closed(f"{base}/maps/bad%20map/robots/r1"))
    assert code == 1008 and "map id" in (reason or "")


def test_a_configured_token_is_required_on_the_handshake(tmp_path: Path) -> None:
    with Service.open(tmp_path / "secured") as service:
        live = LiveServer(service, Settings(token="s3cret")).start()
        try:
            with httpx.Client(base_url=live.url, headers={"Authorization": "Bearer s3cret"}) as c:
                assert c.put("/maps/anto", json=TWO_ROOMS).status_code == 201

            async def refused(url: str, headers: dict[str, str]) -> tuple[int, str]:
                with pytest.raises(InvalidStatus) as error:
                    async with connect(url, additional_headers=headers):
                        pass
                return error.value.response.status_code, error.value.response.body.decode()

            async def accepted(url: str, headers: dict[str, str]) -> dict[str, Any]:
                async with connect(url, additional_headers=headers) as ws:
                    await hello(ws)
                    await ws.send(json.dumps(localization(1, 1.0, 1.0)))
                    return await answer(ws)

            url = ws_url(live)
            status, body = asyncio.run(refused(url, {}))
            assert status == 401 and "Authorization: Bearer" in json.loads(body)["error"]
            status, body = asyncio.run(refused(url, {"Authorization": "Bearer wrong"}))
            assert status == 401 and "wrong" in json.loads(body)["error"]
            assert asyncio.run(refused(url + "?token=wrong", {}))[0] == 401
            assert asyncio.run(accepted(url, {"Authorization": "Bearer s3cret"})) == {"ack": 1}
            assert asyncio.run(accepted(url + "?token=s3cret", {})) == {"ack": 1, "duplicate": True}
            assert service.fleet.get("anto", "r1") is not None
        finally:
            live.stop()


def test_a_flooding_robot_is_closed_while_another_robots_acks_keep_coming(limited: LiveServer) -> None:
    async def flood() -> tuple[int | None, list[int]]:
        acks: list[int] = []
        async with connect(ws_url(limited, "flooder")) as ws:
            await hello(ws)

            async def read() -> None:
                async for raw in ws:
                    acks.append(json.loads(raw)["ack"])

            reader = asyncio.create_task(read())
            try:
                for seq in range(1, 501):
                    await ws.send(json.dumps(localization(seq, 1.0, 1.0, robot="flooder")))
            except ConnectionClosed:
                pass
            await asyncio.gather(reader, return_exceptions=True)
            return ws.close_code, acks

    async def steady() -> list[dict[str, Any]]:
        async with connect(ws_url(limited, "steady")) as ws:
            await hello(ws)
            answers = []
            for seq in range(1, 11):
                await ws.send(json.dumps(localization(seq, 2.0, 1.0, robot="steady")))
                answers.append(await answer(ws))
            return answers

    async def run() -> tuple[tuple[int | None, list[int]], list[dict[str, Any]]]:
        return await asyncio.gather(flood(), steady())

    (code, flooder_acks), steady_answers = asyncio.run(run())
    assert code == 1008
    assert steady_answers == [{"ack": seq} for seq in range(1, 11)]
    assert flooder_acks == list(range(1, len(flooder_acks) + 1)) and len(flooder_acks) < 500
    # What the flooder was told is stored is stored; nothing else of it is.
    frames = limited.service.kb.select(
        "PREFIX vm: <https://w3id.org/vimantic/ontology#> PREFIX prov: <http://www.w3.org/ns/prov#> "
        "SELECT ?graph (COUNT(?f) AS ?n) WHERE { GRAPH ?graph { ?f a vm:Frame ; prov:wasAttributedTo ?robot } } GROUP BY ?graph ?robot ORDER BY ?n",
        {"graph": NamedNode(MapIris.of("anto").graph)},
    )
    assert sorted(row["n"] for row in frames) == sorted([10, len(flooder_acks)])
    link = limited.service.fleet.get("anto", "flooder")
    assert link is not None and not link.connected and "messages/s" in (link.last_error or "")


def test_two_robots_fuse_into_the_same_objects_each_detection_attributed_to_its_robot(server: RunningServer) -> None:
    simulation = generate(0, robots=2, rate_hz=1.0)  # both robots tour the whole house (one frame a second)
    with server.client() as c:
        assert c.put(f"/maps/{simulation.layout['map']}", json=simulation.layout).status_code == 201
    map_id = simulation.layout["map"]
    by_robot: dict[str, list[dict[str, Any]]] = {}
    for message in simulation.messages:
        by_robot.setdefault(message["robot"], []).append(message)
    assert sorted(by_robot) == ["robot-1", "robot-2"]

    async def stream(robot: str, messages: list[dict[str, Any]]) -> None:
        async with RobotClient(server.url, map_id, robot) as client:
            for message in messages:
                await client.submit(message)

    async def run() -> None:
        await asyncio.gather(*(stream(robot, messages) for robot, messages in by_robot.items()))

    asyncio.run(run())
    graph = {"graph": NamedNode(MapIris.of(map_id).graph)}
    shared = server.service.kb.select(
        """PREFIX vm: <https://w3id.org/vimantic/ontology#>
        PREFIX prov: <http://www.w3.org/ns/prov#>
        SELECT ?graph ?object (COUNT(DISTINCT ?robot) AS ?robots) WHERE {
          GRAPH ?graph { ?d vm:isPartOf ?object ; vm:inFrame ?frame . ?frame prov:wasAttributedTo ?robot }
        } GROUP BY ?graph ?object HAVING (COUNT(DISTINCT ?robot) = 2)""",
        graph,
    )
    assert len(shared) >= 1
    per_robot = server.service.kb.select(
        """PREFIX vm: <https://w3id.org/vimantic/ontology#>
        PREFIX prov: <http://www.w3.org/ns/prov#> PREFIX rdfs: <http://www.w3.org/2000/01/rdf-schema#>
        SELECT ?graph ?name (COUNT(?d) AS ?n) WHERE {
          GRAPH ?graph { ?d vm:inFrame ?frame . ?frame prov:wasAttributedTo ?robot . ?robot rdfs:label ?name }
        } GROUP BY ?graph ?name""",
        graph,
    )
    sent = {robot: sum(len(m.get("detections", [])) for m in messages) for robot, messages in by_robot.items()}
    assert {row["name"]: row["n"] for row in per_robot} == sent


def test_a_goal_reaches_the_robot_over_its_websocket(anto: RunningServer) -> None:
    async def run() -> tuple[int, dict[str, Any], dict[str, Any]]:
        async with connect(ws_url(anto)) as ws, httpx.AsyncClient(base_url=anto.url) as http:
            await hello(ws)
            await ws.send(json.dumps(localization(1, 1.0, 1.0)))
            assert await answer(ws) == {"ack": 1}
            sent = await http.post("/maps/anto/robots/r1/goal", json={"x": 3.5, "y": 1.25, "yaw": 1.57})
            return sent.status_code, sent.json(), await answer(ws)

    status, body, goal = asyncio.run(run())
    assert status == 200 and body["transport"] == "websocket"
    assert goal == {"type": "goal", "pose": {"x": 3.5, "y": 1.25, "yaw": 1.57}, "frame": "map"}
    with anto.client() as c:  # the robot has left: the goal cannot be sent
        assert c.post("/maps/anto/robots/r1/goal", json={"x": 1.0, "y": 1.0, "yaw": 0.0}).status_code == 409


def test_compression_is_not_negotiated_unless_the_service_offers_it(anto: RunningServer, tmp_path: Path) -> None:
    """The `websockets` client offers permessage-deflate; by default the service declines it (`--ws-deflate` on)."""

    async def extensions(url: str) -> str | None:
        async with connect(url) as ws:
            await hello(ws)
            await ws.send(json.dumps(localization(1, 1.0, 1.0)))
            assert (await answer(ws)) == {"ack": 1}  # acknowledged uncompressed
            return ws.response.headers.get("Sec-WebSocket-Extensions") if ws.response is not None else None

    assert asyncio.run(extensions(ws_url(anto))) is None
    with Service.open(tmp_path / "deflate") as service:
        live = LiveServer(service, Settings(ws_deflate=True)).start()
        try:
            with httpx.Client(base_url=live.url) as c:
                assert c.put("/maps/anto", json=TWO_ROOMS).status_code == 201
            offered = asyncio.run(extensions(ws_url(live)))
        finally:
            live.stop()
    assert offered is not None and "permessage-deflate" in offered
