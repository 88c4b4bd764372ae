"""Client mode: the service connects out to a robot's rosbridge, played here by a small rosbridge-protocol server.

The fake robot is a `websockets` server in its own thread and event loop, speaking the real JSON ops: it takes
the service's `subscribe` and `advertise`, publishes only on topics the service subscribed to (as
rosbridge_server does), and hears what the service publishes (room scores, objects in rooms, goals).
"""

from __future__ import annotations

import asyncio
import itertools
import json
import queue
import threading
from collections.abc import Callable, Iterator
from http import HTTPStatus
from typing import Any

import httpx
import pytest
from websockets.asyncio.server import Server, ServerConnection, serve
from websockets.exceptions import ConnectionClosed
from websockets.http11 import Request, Response
from websockets.sync.client import connect

from tests.conftest import RunningServer
from tests.helpers import TWO_ROOMS, detections_message
from tests.rosbridge_builders import detection_array, tf_message
from vimantic.config import Settings
from vimantic.rosbridge import Backoff

TOKEN = "r0bot-token"
TIMEOUT = 15.0
AUTH = {"Authorization": f"Bearer {TOKEN}"}


@pytest.fixture
def server_settings() -> Settings:
    return Settings(token=TOKEN)


class FakeRobot:
    """A robot's rosbridge_server on a free loopback port."""

    def __init__(self) -> None:
        self.loop = asyncio.new_event_loop()
        self.thread = threading.Thread(target=self.loop.run_forever, daemon=True)
        self.thread.start()
        self.ops: queue.Queue[tuple[int, dict[str, Any]]] = queue.Queue()
        """Every op the service sent, with the number of the connection it came on."""
        self.connections: queue.Queue[int] = queue.Queue()
        self.closed: queue.Queue[int] = queue.Queue()
        self.refuse = 0
        """Handshakes to refuse (503, as a robot whose rosbridge is still starting) before accepting."""
        self.subscribed: set[str] = set()
        self._count = itertools.count(1)
        self._current: ServerConnection | None = None
        self._server: Server = self._run(self._serve())
        self.url = f"ws://127.0.0.1:{self._server.sockets[0].getsockname()[1]}"

    async def _serve(self) -> Server:
        return await serve(self._handle, "127.0.0.1", 0, process_request=self._process_request)

    def _run(self, coroutine: Any) -> Any:
        return asyncio.run_coroutine_threadsafe(coroutine, self.loop).result(TIMEOUT)

    def _process_request(self, connection: ServerConnection, request: Request) -> Response | None:
        if self.refuse > 0:
            self.refuse -= 1
            return connection.respond(HTTPStatus.SERVICE_UNAVAILABLE, "rosbridge is starting\n")
        return None

    async def _handle(self, ws: ServerConnection) -> None:
        number = next(self._count)
        self._current, self.subscribed = ws, set()
        self.connections.put(number)
        try:
            async for text in ws:
                op = json.loads(text)
                if op["op"] == "subscribe":
                    self.subscribed.add(op["topic"])
                self.ops.put((number, op))
        except ConnectionClosed:
            pass
        finally:
            self.closed.put(number)

    def wait_op(self, predicate: Callable[[dict[str, Any]], bool], connection: int | None = None) -> dict[str, Any]:
        """The next op the service sends that matches (on `connection`, if given); the others are passed over."""
        while True:
            number, op = self.ops.get(timeout=TIMEOUT)
            if predicate(op) and connection in (None, number):
                return op

    def wait_publish(self, topic: str) -> dict[str, Any]:
        return self.wait_op(lambda op: op["op"] == "publish" and op["topic"] == topic)["msg"]

    def publish(self, topic: str, msg: dict[str, Any]) -> None:
        assert topic in self.subscribed, f"the service has not subscribed to {topic}"
        self.send_text(json.dumps({"op": "publish", "topic": topic, "msg": msg}))

    def send_text(self, text: str) -> None:
        assert self._current is not None
        self._run(self._current.send(text))

    def drop(self) -> None:
        """Kill the connection without a closing handshake (the robot's Wi-Fi goes away)."""
        assert self._current is not None
        self.loop.call_soon_threadsafe(self._current.transport.abort)

    def close(self) -> None:
        self._server.close()
        self._run(self._server.wait_closed())
        self.loop.call_soon_threadsafe(self.loop.stop)
        self.thread.join(TIMEOUT)
        self.loop.close()


@pytest.fixture
def robot() -> Iterator[FakeRobot]:
    fake = FakeRobot()
    yield fake
    fake.close()


@pytest.fixture
def client(server: RunningServer) -> Iterator[httpx.Client]:
    with server.client(headers=AUTH) as c:
        assert c.put("/maps/anto", json=TWO_ROOMS).status_code == 201
        yield c


def robots(client: httpx.Client) -> dict[str, dict[str, Any]]:
    return {r["name"]: r for r in client.get("/maps/anto/robots").json()["robots"]}


def subscribed_to_everything(robot: FakeRobot, connection: int) -> None:
    for topic, msg_type in [("/ViMantic/Detections", "vimantic/DetectionArray"), ("/tf", "tf2_msgs/TFMessage")]:
        robot.wait_op(lambda op, t=topic, m=msg_type: op == {**op, "op": "subscribe", "topic": t, "type": m}, connection)
    for topic in ("/ViMantic/room_scores", "/ViMantic/objectsInRoom", "/move_base_simple/goal"):
        robot.wait_op(lambda op, t=topic: op["op"] == "advertise" and op["topic"] == t, connection)


def test_client_mode_subscribes_publishes_back_and_resumes_after_a_drop(server: RunningServer, client: httpx.Client, robot: FakeRobot) -> None:
    added = client.post("/maps/anto/robots", json={"name": "giraff", "url": robot.url})
    assert added.status_code == 202
    assert (added.json()["transport"], added.json()["url"]) == ("rosbridge-client", robot.url)
    first = robot.connections.get(timeout=TIMEOUT)
    subscribed_to_everything(robot, first)
    rooms = {robot.wait_publish("/ViMantic/room_scores")["id"] for _ in range(2)}  # what the map knows, sent on connecting
    assert rooms == {"kitchen1", "corridor1"}

    robot.publish("/tf", tf_message(99, ("map", "giraff/base_link", 1.0, 1.0, 0.0)))
    for secs in (100, 101):
        robot.publish("/ViMantic/Detections", detection_array(secs, ("bottle", 0.9, (1.5, 1.0, 0.7))))
    (bottle,) = robot.wait_publish("/ViMantic/objectsInRoom")["semanticObjects"]
    assert (bottle["scores"][0]["id"], bottle["detections"], bottle["roomId"]) == ("bottle", 2, "kitchen1")
    giraff = robots(client)["giraff"]
    assert (giraff["connected"], giraff["transport"], giraff["messages"], giraff["url"]) == (True, "rosbridge-client", 3, robot.url)

    robot.drop()
    second = robot.connections.get(timeout=TIMEOUT)  # reconnected after the backoff
    subscribed_to_everything(robot, second)
    robot.publish("/ViMantic/Detections", detection_array(101, ("bottle", 0.9, (1.5, 1.0, 0.7))))  # a resend: ignored
    robot.publish("/ViMantic/Detections", detection_array(102, ("bottle", 0.9, (1.5, 1.0, 0.7))))
    while (bottle := robot.wait_publish("/ViMantic/objectsInRoom")["semanticObjects"][0])["detections"] < 3:
        pass  # the state sent on reconnecting comes first
    assert bottle["detections"] == 3  # nothing lost, nothing doubled
    giraff = robots(client)["giraff"]
    assert giraff["connected"] and giraff["errors"] >= 1 and "lost" in giraff["last_error"]

    removed = client.delete("/maps/anto/robots/giraff")
    assert removed.status_code == 200 and removed.json() == {"disconnected": "giraff"}
    assert robot.closed.get(timeout=TIMEOUT) == first
    assert robot.closed.get(timeout=TIMEOUT) == second
    after = robots(client)["giraff"]  # still in the map (pose, last seen), no longer connected
    assert (after["connected"], after["transport"], after["last_seen"]) == (False, None, 102.0)
    assert client.delete("/maps/anto/robots/giraff").status_code == 404


def test_an_unreachable_robot_is_retried_with_backoff_until_it_answers(client: httpx.Client, robot: FakeRobot) -> None:
    robot.refuse = 2
    assert client.post("/maps/anto/robots", json={"name": "late", "url": robot.url}).status_code == 202
    assert robots(client)["late"]["connected"] is False
    robot.connections.get(timeout=TIMEOUT)
    subscribed_to_everything(robot, 1)
    late = robots(client)["late"]
    assert late["connected"] is True and late["errors"] == 2 and "503" in late["last_error"]


def test_backoff_doubles_up_to_its_bound() -> None:
    delays = list(itertools.islice(Backoff(initial=0.25, factor=2.0, maximum=2.0, jitter=0.0).delays(), 6))
    assert delays == [0.25, 0.5, 1.0, 2.0, 2.0, 2.0]
    jittered = list(itertools.islice(Backoff(initial=1.0, factor=2.0, maximum=8.0, jitter=0.1).delays(lambda: 1.0), 4))
    assert jittered == pytest.approx([1.1, 2.2, 4.4, 8.8])


def test_a_malformed_frame_from_the_robot_is_recorded_and_the_connection_survives(client: httpx.Client, robot: FakeRobot) -> None:
    client.post("/maps/anto/robots", json={"name": "giraff", "url": robot.url})
    subscribed_to_everything(robot, robot.connections.get(timeout=TIMEOUT))
    robot.send_text("{this is not json")
    broken = detection_array(100, ("bottle", 0.9, (1.5, 1.0, 0.7)))
    broken["detections"][0]["corners"] = []
    robot.publish("/ViMantic/Detections", broken)
    robot.publish("/tf", tf_message(99, ("map", "giraff/base_link", 1.0, 1.0, 0.0)))
    for secs in (100, 101):
        robot.publish("/ViMantic/Detections", detection_array(secs, ("bottle", 0.9, (1.5, 1.0, 0.7))))
    assert robot.wait_publish("/ViMantic/objectsInRoom")["semanticObjects"][0]["detections"] == 2
    giraff = robots(client)["giraff"]
    assert (giraff["connected"], giraff["errors"], giraff["messages"]) == (True, 2, 3)
    assert "detections" in giraff["last_error"] and "corners" in giraff["last_error"]
    assert robot.closed.empty()


def test_goals_reach_a_client_mode_robot_and_a_websocket_robot(server: RunningServer, client: httpx.Client, robot: FakeRobot) -> None:
    client.post("/maps/anto/robots", json={"name": "giraff", "url": robot.url})
    subscribed_to_everything(robot, robot.connections.get(timeout=TIMEOUT))
    sent = client.post("/maps/anto/robots/giraff/goal", json={"x": 3.0, "y": 1.0, "yaw": 0.0})
    assert sent.status_code == 200 and sent.json() == {"robot": "giraff", "transport": "rosbridge-client", "goal": {"x": 3.0, "y": 1.0, "yaw": 0.0}}
    goal = robot.wait_publish("/move_base_simple/goal")
    assert goal["header"]["frame_id"] == "map" and goal["pose"]["position"] == {"x": 3.0, "y": 1.0, "z": 0.0}
    assert goal["pose"]["orientation"] == {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}

    ws_url = server.url.replace("http://", "ws://") + "/maps/anto/robots/walker"
    with connect(ws_url, additional_headers=AUTH, open_timeout=TIMEOUT) as ws:
        assert json.loads(ws.recv(timeout=TIMEOUT))["type"] == "hello"
        ws.send(json.dumps(detections_message(1, robot="walker")))
        assert json.loads(ws.recv(timeout=TIMEOUT)) == {"ack": 1}
        assert client.post("/maps/anto/robots/walker/goal", json={"x": 1.0, "y": 2.0, "yaw": 0.5}).json()["transport"] == "websocket"
        assert json.loads(ws.recv(timeout=TIMEOUT)) == {"type": "goal", "pose": {"x": 1.0, "y": 2.0, "yaw": 0.5}, "frame": "map"}
        listed = robots(client)  # both kinds of robots in one listing
        assert (listed["walker"]["transport"], listed["walker"]["connected"], listed["walker"]["messages"]) == ("websocket", True, 1)
        assert (listed["giraff"]["transport"], listed["giraff"]["url"]) == ("rosbridge-client", robot.url)
    for secs in (100, 101):
        robot.publish("/ViMantic/Detections", detection_array(secs, ("cup", 0.9, (1.5, 1.0, 0.7))))
    robot.wait_publish("/ViMantic/objectsInRoom")  # giraff is in the store now
    client.delete("/maps/anto/robots/giraff")
    refused = client.post("/maps/anto/robots/giraff/goal", json={"x": 0.0, "y": 0.0})
    assert refused.status_code == 409 and "not connected" in refused.json()["error"]
    assert client.post("/maps/anto/robots/nobody/goal", json={"x": 0.0, "y": 0.0}).status_code == 404


def test_adding_a_robot_checks_the_map_name_url_and_transport(server: RunningServer, client: httpx.Client, robot: FakeRobot) -> None:
    assert client.post("/maps/nope/robots", json={"name": "giraff", "url": robot.url}).status_code == 404
    for body in (
        {"name": "giraff", "url": "http://127.0.0.1:9090"},
        {"name": "giraff", "url": "ws://"},
        {"name": "giraff", "url": "ws://127.0.0.1:port"},
        {"name": "two words", "url": robot.url},
        {"name": "giraff"},
        {"name": "giraff", "url": robot.url, "extra": 1},
    ):
        refused = client.post("/maps/anto/robots", json=body)
        assert refused.status_code == 422, body
    assert robots(client) == {}
    assert client.post("/maps/anto/robots", json={"name": "giraff", "url": robot.url}).status_code == 202
    assert client.post("/maps/anto/robots", json={"name": "giraff", "url": robot.url}).status_code == 200  # the same again
    server.service.fleet.connect("anto", "native", "websocket")
    taken = client.post("/maps/anto/robots", json={"name": "native", "url": robot.url})
    assert taken.status_code == 409 and "websocket" in taken.json()["error"]


def test_robot_writes_need_the_token(server: RunningServer, client: httpx.Client, robot: FakeRobot) -> None:
    with server.client() as anonymous:
        assert anonymous.get("/maps/anto/robots").status_code == 200  # reading is open
        for method, path, body in [
            ("POST", "/maps/anto/robots", {"name": "giraff", "url": robot.url}),
            ("DELETE", "/maps/anto/robots/giraff", None),
            ("POST", "/maps/anto/robots/giraff/goal", {"x": 0.0, "y": 0.0}),
        ]:
            for headers in ({}, {"Authorization": "Bearer wrong"}):
                answer = anonymous.request(method, path, json=body, headers=headers)
                assert answer.status_code == 401, (method, path, headers)
    assert robots(client) == {}
    assert robot.connections.empty()
