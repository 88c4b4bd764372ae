"""`WS /rosbridge`: an unchanged roslibpy client (its asyncio transport) and raw rosbridge frames, end to end.

roslibpy sends nothing back for a publish; a blocking service call after the publishes is the barrier that
says they are in the store, since the server carries out one connection's frames in order, each write
committed before the next frame is read.
"""

from __future__ import annotations

import json
import math
import queue
from collections.abc import Callable, Iterator
from typing import Any

import httpx
import pytest
import roslibpy
from websockets.exceptions import ConnectionClosed, InvalidStatus
from websockets.sync.client import ClientConnection, connect

from tests.conftest import RunningServer, start_server
from tests.helpers import TWO_ROOMS, eventually, layout, map_statements
from tests.rosbridge_builders import detection_array, insert_room_scores, tf_message
from vimantic.config import Settings
from vimantic.rosbridge.semantic import read_snapshot
from vimantic.service import Service

VM = "https://w3id.org/vimantic/ontology#"
TIMEOUT = 15.0

RosFactory = Callable[..., roslibpy.Ros]
roslibpy.set_rosapi_timeout(TIMEOUT)  # the service calls used as barriers wait for the writes before them


@pytest.fixture
def client(server: RunningServer) -> Iterator[httpx.Client]:
    with server.client() as c:
        assert c.put("/maps/anto", json=TWO_ROOMS).status_code == 201
        yield c


@pytest.fixture
def ros(server: RunningServer) -> Iterator[RosFactory]:
    """Connect roslibpy clients (asyncio transport) to the server; closes them at the end."""
    opened: list[roslibpy.Ros] = []
    ws_url = server.url.replace("http://", "ws://")

    def open_ros(path: str = "/rosbridge?map=anto&robot=giraff", **options: Any) -> roslibpy.Ros:
        ros = roslibpy.Ros(ws_url + path, transport="asyncio", **options)
        ros.run(timeout=TIMEOUT)
        opened.append(ros)
        return ros

    yield open_ros
    for ros in opened:
        if ros.is_connected:
            ros.close()


def subscribe(ros: roslibpy.Ros, name: str, msg_type: str) -> queue.Queue[dict[str, Any]]:
    received: queue.Queue[dict[str, Any]] = queue.Queue()
    roslibpy.Topic(ros, name, msg_type).subscribe(received.put)
    return received


def sparql(client: httpx.Client, query: str) -> list[dict[str, str]]:
    body = client.get("/sparql", params={"query": query}).json()
    return [{k: b["value"] for k, b in row.items()} for row in body["results"]["bindings"]]


def test_roslibpy_publishes_detections_and_tf_and_the_objects_appear(client: httpx.Client, ros: RosFactory) -> None:
    robot = ros()
    tf = roslibpy.Topic(robot, "/tf", "tf2_msgs/TFMessage")
    detections = roslibpy.Topic(robot, "/ViMantic/Detections", "vimantic/DetectionArray")
    tf.publish(roslibpy.Message(tf_message(99, ("map", "odom", 0.5, 0.0, 0.0), ("odom", "base_link", 0.5, 1.0, math.pi / 2))))
    for secs in (100, 101):  # γ = 2: the bottle shows after its second detection
        detections.publish(roslibpy.Message(detection_array(secs, ("bottle", 0.9, (1.5, 1.0, 0.7)), wrapped=secs == 101)))
    assert "/ViMantic/Detections" in robot.get_topics()  # the barrier: everything before it is stored

    rows = sparql(client, f"""PREFIX vm: <{VM}> PREFIX prov: <http://www.w3.org/ns/prov#> PREFIX rdfs: <http://www.w3.org/2000/01/rdf-schema#>
        SELECT ?object ?x ?y ?n WHERE {{ GRAPH <https://w3id.org/vimantic/map/anto> {{
          ?object a vm:Bottle ; vm:x ?x ; vm:y ?y ; vm:nDetections ?n .
          ?detection vm:isPartOf ?object ; vm:inFrame ?frame . ?frame prov:wasAttributedTo ?robot . ?robot rdfs:label "giraff" }} }}""")
    assert {(round(float(r["x"]), 3), round(float(r["y"]), 3), r["n"]) for r in rows} == {(1.5, 1.0, "2")}
    (giraff,) = client.get("/maps/anto/robots").json()["robots"]
    state = (giraff["name"], giraff["transport"], giraff["connected"], giraff["messages"], giraff["errors"])
    assert state == ("giraff", "rosbridge-server", True, 3, 0)
    assert giraff["last_seen"] == 101.0
    assert (giraff["pose"]["x"], giraff["pose"]["y"]) == (1.0, 1.0)  # the camera origin of the last detections


def test_tf_moves_the_robot_and_names_it_when_the_url_does_not(client: httpx.Client, ros: RosFactory) -> None:
    robot = ros("/maps/anto/rosbridge")
    tf = roslibpy.Topic(robot, "/tf", "tf2_msgs/TFMessage")
    tf.publish(roslibpy.Message(tf_message(200, ("map", "odom", 1.0, 0.0, 0.0), ("odom", "rb7/base_link", 2.0, 0.5, 0.3))))
    robot.get_topics()
    (rb7,) = client.get("/maps/anto/robots").json()["robots"]
    assert (rb7["name"], rb7["connected"], rb7["last_seen"]) == ("rb7", True, 200.0)
    assert (rb7["pose"]["x"], rb7["pose"]["y"], rb7["pose"]["yaw"]) == pytest.approx((3.0, 0.5, 0.3))
    robot.close()
    assert eventually(lambda: not client.get("/maps/anto/robots").json()["robots"][0]["connected"])


def next_where(messages: queue.Queue[dict[str, Any]], condition: Callable[[dict[str, Any]], bool]) -> dict[str, Any]:
    """The next message that meets `condition` (earlier ones are passed over)."""
    while not condition(message := messages.get(timeout=TIMEOUT)):
        pass
    return message


def test_subscribers_get_room_scores_and_objects_in_room_after_a_change(client: httpx.Client, ros: RosFactory) -> None:
    robot = ros()
    scores = subscribe(robot, "/ViMantic/room_scores", "vimantic/SemanticRoom")
    objects = subscribe(robot, "/ViMantic/objectsInRoom", "vimantic/SemanticObjectArray")
    # A new subscriber gets the current scores at once, as from a latched topic: the room reasoning's priors.
    before = next_where(scores, lambda m: m["id"] == "kitchen1")
    assert before["header"]["frame_id"] == "kitchen1"
    assert {p["type"] for p in before["probabilities"]} >= {"kitchen", "bathroom", "living room"}
    assert sum(p["score"] for p in before["probabilities"]) == pytest.approx(1.0, abs=1e-3)

    detections = roslibpy.Topic(robot, "/ViMantic/Detections", "vimantic/DetectionArray")
    for secs in (300, 301):
        fridge = detection_array(secs, ("refrigerator", 0.95, (1.0, 2.5, 0.9)), size=(0.7, 0.7, 1.8))
        detections.publish(roslibpy.Message(fridge))
    after = next_where(scores, lambda m: m["id"] == "kitchen1" and m["probabilities"] != before["probabilities"])
    assert after["probabilities"][0]["type"] == "kitchen"  # a refrigerator makes it a kitchen
    assert after["probabilities"][0]["score"] > next(p["score"] for p in before["probabilities"] if p["type"] == "kitchen")
    in_room = next_where(objects, lambda m: m["header"]["frame_id"] == "kitchen1")
    (fridge,) = in_room["semanticObjects"]
    assert (fridge["scores"][0]["id"], fridge["roomId"], fridge["roomType"], fridge["detections"]) == ("refrigerator", "kitchen1", "kitchen", 2)
    assert (fridge["pose"]["position"]["x"], fridge["size"]["z"]) == pytest.approx((1.0, 1.8))
    assert fridge["id"].startswith("https://w3id.org/vimantic/map/anto/object/")


def test_room_scores_are_read_from_the_inferred_graph(service: Service) -> None:
    service.ingestion.put_map("anto", layout()).result(30)
    insert_room_scores(service.kb, "anto", "kitchen1", {"Kitchen": 0.7, "LivingRoom": 0.3})
    insert_room_scores(service.kb, "anto", "nowhere", {"Kitchen": 1.0})  # not a room of the map: left out
    snapshot = read_snapshot(service, "anto")
    kitchen = [{"type": "kitchen", "score": 0.7}, {"type": "living room", "score": 0.3}]
    assert snapshot.rooms == {"kitchen1": {"id": "kitchen1", "probabilities": kitchen}}
    assert snapshot.objects == {}


def test_call_service_answers_the_rosapi_lists_as_rosapi_would(client: httpx.Client, ros: RosFactory) -> None:
    robot = ros()
    topics = robot.get_topics()
    assert {"/ViMantic/Detections", "/tf", "/ViMantic/room_scores", "/ViMantic/objectsInRoom", "/move_base_simple/goal"} <= set(topics)
    assert robot.get_topic_type("/ViMantic/room_scores") == "vimantic/SemanticRoom"
    assert robot.get_topic_type("/nowhere") == ""
    assert "/rosapi/topics" in robot.get_services()
    assert robot.get_topics_for_type("tf2_msgs/TFMessage") == ["/tf", "/tf_static"]
    failed: queue.Queue[Any] = queue.Queue()
    roslibpy.Service(robot, "/add_two_ints", "rospy_tutorials/AddTwoInts").call(roslibpy.ServiceRequest({"a": 1}), lambda r: None, failed.put)
    assert "does not exist" in str(failed.get(timeout=TIMEOUT))


# ---------------------------------------------------------------- raw frames


def frames_until(ws: ClientConnection, op: str) -> dict[str, Any]:
    while True:
        frame = json.loads(ws.recv(timeout=TIMEOUT))
        if frame["op"] == op:
            return frame


def status_of(ws: ClientConnection, frame: str | bytes) -> dict[str, Any]:
    ws.send(frame)
    return frames_until(ws, "status")


def raw(server: RunningServer, path: str, **options: Any) -> ClientConnection:
    return connect(server.url.replace("http://", "ws://") + path, open_timeout=TIMEOUT, **options)


def test_bad_frames_get_status_errors_change_nothing_and_the_connection_survives(server: RunningServer, client: httpx.Client) -> None:
    before = map_statements(server.service.kb, "anto")
    good = json.dumps({"op": "publish", "topic": "/ViMantic/Detections", "msg": detection_array(400, ("bottle", 0.9, (1.5, 1.0, 0.7)))})
    bad_corners = detection_array(401, ("bottle", 0.9, (1.5, 1.0, 0.7)))
    bad_corners["detections"][0]["corners"] = bad_corners["detections"][0]["corners"][:5]
    with raw(server, "/maps/anto/rosbridge?robot=giraff") as ws:
        cases: list[tuple[str | bytes, str]] = [
            ("{not json", "not valid JSON"),
            ("[1, 2]", "JSON object"),
            (json.dumps({"op": "teleport", "id": "t1"}), "unknown op 'teleport'"),
            (json.dumps({"op": "publish", "topic": "/ViMantic/Detections"}), "'msg' is required"),
            (json.dumps({"op": "publish", "topic": "/ViMantic/Detections", "msg": {"detections": [{"scores": []}]}}), "detections.0.scores"),
            (json.dumps({"op": "publish", "topic": "/ViMantic/Detections", "msg": bad_corners}), "detections.0.corners"),
            (good.replace('"score": 0.9', '"score": NaN'), "NaN"),
            (json.dumps({"op": "advertise", "topic": "/ViMantic/Detections", "type": "std_msgs/String"}), "carries vimantic/DetectionArray"),
            (json.dumps({"op": "publish", "topic": "/ViMantic/room_scores", "msg": {}}), "vimantic publishes"),
            (json.dumps({"op": "subscribe", "topic": 7}), "'topic' to be a string"),
            (json.dumps({"op": "set_level", "level": "loud"}), "set_level"),
            (b"\x00\x01binary", "binary frames"),
        ]
        for frame, expected in cases:
            status = status_of(ws, frame)
            assert status["level"] == "error" and expected in status["msg"], (frame, status)
        assert status_of(ws, json.dumps({"op": "teleport", "id": "t9"}))["id"] == "t9"  # the op's id comes back
        assert map_statements(server.service.kb, "anto") == before
        ws.send(good)
        ws.send(json.dumps({"op": "call_service", "service": "/rosapi/topics", "id": "barrier"}))
        assert frames_until(ws, "service_response")["id"] == "barrier"
    assert client.get("/maps/anto/objects", params={"min_detections": 1}).json()["count"] == 1
    assert client.get("/healthz").json()["status"] == "ok"
    (giraff,) = client.get("/maps/anto/robots").json()["robots"]
    assert giraff["errors"] == 13 and "unknown op" in giraff["last_error"]


def test_detections_of_an_unnamed_robot_and_paper_era_objects(server: RunningServer, client: httpx.Client) -> None:
    objects = {"header": {"stamp": {"secs": 500, "nsecs": 0}, "frame_id": "map"},
               "semanticObjects": [{"id": "Tv_1", "scores": [{"id": "tv", "score": 0.95}], "size": {"x": 1.0, "y": 0.1, "z": 0.6},
                                    "pose": {"position": {"x": 2.0, "y": 2.0, "z": 1.0}, "orientation": {"w": 1.0}}}]}
    with raw(server, "/rosbridge?map=anto") as ws:
        status = status_of(ws, json.dumps({"op": "publish", "topic": "/ViMantic/SemanticObjects", "msg": objects}))
        assert "?robot=NAME" in status["msg"]
        named_badly = tf_message(498, ("map", "odom", 0.0, 0.0, 0.0), ("odom", "my robot/base_link", 1.0, 2.0, 0.0))
        assert "robot name" in status_of(ws, json.dumps({"op": "publish", "topic": "/tf", "msg": named_badly}))["msg"]
        ws.send(json.dumps({"op": "publish", "topic": "/tf", "msg": tf_message(499, ("map", "giraff", 1.0, 2.0, 0.0))}))
        for secs in (500, 501):
            objects["header"]["stamp"]["secs"] = secs
            ws.send(json.dumps({"op": "publish", "topic": "/ViMantic/SemanticObjects", "msg": objects}))
        ws.send(json.dumps({"op": "call_service", "service": "/rosapi/topics", "id": "barrier"}))
        assert frames_until(ws, "service_response")["id"] == "barrier"
    (tv,) = client.get("/maps/anto/objects").json()["objects"]
    assert (tv["category"], tv["detections"], tv["position"]["x"], tv["size"]["x"]) == ("tv", 2, 2.0, 1.0)


def test_a_resend_after_reconnecting_is_not_doubled(server: RunningServer, client: httpx.Client) -> None:
    def publish(ws: ClientConnection, secs: int) -> None:
        ws.send(json.dumps({"op": "publish", "topic": "/ViMantic/Detections", "msg": detection_array(secs, ("bottle", 0.9, (1.5, 1.0, 0.7)))}))

    with raw(server, "/maps/anto/rosbridge?robot=giraff") as ws:
        publish(ws, 600)
        publish(ws, 601)
    with raw(server, "/maps/anto/rosbridge?robot=giraff") as ws:  # the robot comes back and resends what it is unsure of
        for secs in (601, 602):
            publish(ws, secs)
        ws.send(json.dumps({"op": "call_service", "service": "/rosapi/topics", "id": "barrier"}))
        frames_until(ws, "service_response")
    (bottle,) = client.get("/maps/anto/objects").json()["objects"]
    assert bottle["detections"] == 3


def test_a_map_that_is_missing_or_unknown_is_said_and_closed(server: RunningServer, client: httpx.Client) -> None:
    cases = [
        ("/rosbridge", "which map", 1008),
        ("/rosbridge?map=a%20b", "map id", 1008),
        ("/rosbridge?map=anto&robot=two%20words", "robot name", 1008),
        ("/maps/nope/rosbridge", "no map 'nope'", 4404),
    ]
    for path, said, code in cases:
        with raw(server, path) as ws:
            status = json.loads(ws.recv(timeout=TIMEOUT))
            assert status["op"] == "status" and said in status["msg"]
            with pytest.raises(ConnectionClosed) as closed:
                ws.recv(timeout=TIMEOUT)
        assert closed.value.rcvd is not None and closed.value.rcvd.code == code


# ---------------------------------------------------------------- goals


def test_goals_reach_a_rosbridge_robot_that_subscribes(client: httpx.Client, ros: RosFactory) -> None:
    listener = ros()
    goals = subscribe(listener, "/move_base_simple/goal", "geometry_msgs/PoseStamped")
    listener.get_topics()  # the subscription is in place
    sent = client.post("/maps/anto/robots/giraff/goal", json={"x": 2.0, "y": 1.5, "yaw": math.pi / 2})
    assert sent.status_code == 200 and sent.json()["transport"] == "rosbridge-server"
    goal = goals.get(timeout=TIMEOUT)
    assert goal["header"]["frame_id"] == "map"
    assert (goal["pose"]["position"]["x"], goal["pose"]["position"]["y"]) == (2.0, 1.5)
    assert (goal["pose"]["orientation"]["z"], goal["pose"]["orientation"]["w"]) == pytest.approx((math.sqrt(0.5), math.sqrt(0.5)))

    deaf = ros("/rosbridge?map=anto&robot=deaf")
    deaf.get_topics()
    refused = client.post("/maps/anto/robots/deaf/goal", json={"x": 0, "y": 0})
    assert refused.status_code == 409 and "has not subscribed" in refused.json()["error"]
    assert client.post("/maps/anto/robots/ghost/goal", json={"x": 0, "y": 0}).status_code == 404
    assert client.post("/maps/anto/robots/giraff/goal", json={"x": "north", "y": 0}).status_code == 422
    assert client.post("/maps/nope/robots/giraff/goal", json={"x": 0, "y": 0}).status_code == 404
    deaf.close()
    assert eventually(lambda: "not connected now" in client.post("/maps/anto/robots/deaf/goal", json={"x": 0, "y": 0}).json()["error"])


# ---------------------------------------------------------------- authorisation


def test_with_a_token_the_handshake_needs_it(service: Service) -> None:
    uv, thread, url = start_server(service, Settings(token="s3cret"))
    try:
        with httpx.Client(base_url=url, headers={"Authorization": "Bearer s3cret"}) as c:
            assert c.put("/maps/anto", json=TWO_ROOMS).status_code == 201
        ws_url = url.replace("http://", "ws://")
        for wrong in ("/rosbridge?map=anto", "/rosbridge?map=anto&token=nope"):
            with pytest.raises(InvalidStatus) as refused:
                connect(ws_url + wrong, open_timeout=TIMEOUT)
            assert refused.value.response.status_code == 401
        with connect(ws_url + "/rosbridge?map=anto&token=s3cret", open_timeout=TIMEOUT) as ws:
            ws.send(json.dumps({"op": "call_service", "service": "/rosapi/services", "id": "1"}))
            assert frames_until(ws, "service_response")["result"] is True
        robot = roslibpy.Ros(ws_url + "/rosbridge?map=anto&robot=r1", headers={"Authorization": "Bearer s3cret"}, transport="asyncio")
        robot.run(timeout=TIMEOUT)
        try:
            assert "/tf" in robot.get_topics()
        finally:
            robot.close()
    finally:
        uv.should_exit = True
        thread.join(10)
