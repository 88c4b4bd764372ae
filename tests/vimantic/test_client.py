"""`vimantic.client` against a real server: acks, refusals, resends after the server goes away, goals, HTTP batches."""

from __future__ import annotations

import asyncio
import socket
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest

from tests.helpers import detection, detections_message, layout, localization
from tests.vimantic.live_server import LiveServer, after_ingests, store_counts
from vimantic.client import (
    Ack,
    Backoff,
    ConnectionLost,
    Goal,
    HttpIngest,
    MessageRejected,
    MessageTooLarge,
    Refused,
    RobotClient,
    robot_url,
)
from vimantic.config import Settings
from vimantic.service import Service

FAST = Backoff(initial=0.02, maximum=0.2)


@pytest.fixture
def live(service: Service) -> Iterator[LiveServer]:
    """A real server over the `service` store with map `anto`, which a test may stop and start again."""
    service.ingestion.put_map("anto", layout()).result()
    server = LiveServer(service).start()
    yield server
    server.stop()


def test_send_returns_once_the_message_is_stored(live: LiveServer) -> None:
    async def run() -> tuple[list[Ack], dict[str, int]]:
        async with RobotClient(live.url, "anto", "r1") as robot:
            acks = [await robot.send_localization(1, 1000.0, x=1.0, y=1.0)]
            acks.append(await robot.send_detections(2, 1000.1, [detection(), detection("chair", y=0.5, size=(0.5, 0.5, 0.9))]))
            stored = store_counts(live.service, "anto")  # right after the ack
            acks.append(await robot.send(detections_message(3, detection())))
            assert robot.unacknowledged == 0 and robot.connected
            return acks, stored

    acks, stored = asyncio.run(run())
    assert acks == [Ack(1), Ack(2), Ack(3)]
    assert stored["detections"] == 2 and stored["frames"] == 2


def test_a_refused_message_raises_with_the_services_reason_and_the_stream_goes_on(live: LiveServer) -> None:
    async def run() -> tuple[MessageRejected, Ack]:
        async with RobotClient(live.url, "anto", "r1") as robot:
            with pytest.raises(MessageRejected) as refused:
                await robot.send(detections_message(1, detection(score=2.0)))
            return refused.value, await robot.send(detections_message(2, detection()))

    refused, ack = asyncio.run(run())
    assert refused.seq == 1 and "score" in refused.error
    assert ack == Ack(2)
    with pytest.raises(ValueError, match="JSON"):
        asyncio.run(RobotClient(live.url, "anto", "r1").submit(localization(1, float("nan"), 0.0)))


def test_unacknowledged_messages_are_resent_after_the_server_restarts(live: LiveServer) -> None:
    messages = [detections_message(seq, detection(), detection(x=1.5, y=0.4)) for seq in range(1, 301)]
    restarted = after_ingests(live.service, 60, live.restart)  # the server goes away mid-stream and comes back

    async def run() -> RobotClient:
        async with RobotClient(live.url, "anto", "r1", backoff=FAST) as robot:
            futures = [await robot.submit(message) for message in messages]
            acks = await asyncio.gather(*futures)
        assert [ack.seq for ack in acks] == list(range(1, 301))
        return robot

    robot = asyncio.run(run())
    restarted.join(30)
    assert robot.stats.reconnects >= 1 and robot.stats.acked == 300 and robot.stats.sent == 300
    counts = store_counts(live.service, "anto")
    assert counts["frames"] == 300 and counts["detections"] == 600
    assert counts["linked"] == counts["counted"] == 600  # nothing fused twice


def test_a_dropped_connection_is_resumed_without_loss_or_duplicates(live: LiveServer) -> None:
    messages = [detections_message(seq, detection()) for seq in range(1, 121)]

    async def run() -> RobotClient:
        async with RobotClient(live.url, "anto", "r1", backoff=FAST, window=16) as robot:
            futures = []
            for message in messages:
                futures.append(await robot.submit(message))
                if message["seq"] in (40, 80):
                    robot._ws.transport.abort()  # type: ignore[union-attr]  # the network drops, no close handshake
            await asyncio.gather(*futures)
        return robot

    robot = asyncio.run(run())
    assert robot.stats.reconnects >= 2 and robot.stats.resent >= 1
    counts = store_counts(live.service, "anto")
    assert counts["frames"] == 120 and counts["detections"] == 120 and counts["linked"] == counts["counted"] == 120


def test_unknown_maps_and_bad_tokens_are_refused_without_retrying(live: LiveServer, tmp_path: Path) -> None:
    async def refused(url: str, map_id: str, token: str | None = None) -> Refused:
        client = RobotClient(url, map_id, "r1", token=token, backoff=FAST)
        with pytest.raises(Refused) as error:
            await client.connect()
        with pytest.raises(Refused):
            await client.submit(localization(1, 0.0, 0.0))
        await client.close()
        return error.value

    assert asyncio.run(refused(live.url, "nowhere")).code == 4404
    with Service.open(tmp_path / "secured") as service:
        service.ingestion.put_map("anto", layout()).result()
        secured = LiveServer(service, Settings(token="s3cret")).start()
        try:
            error = asyncio.run(refused(secured.url, "anto", "wrong"))
            assert error.code == 401 and "the bearer token is wrong" in str(error)

            async def accepted() -> Ack:
                async with RobotClient(secured.url, "anto", "r1", token="s3cret") as robot:
                    return await robot.send_localization(1, 1.0, x=0.0, y=0.0)

            assert asyncio.run(accepted()) == Ack(1)
        finally:
            secured.stop()


def test_the_client_gives_up_when_the_service_stays_away() -> None:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]  # nothing listens here once the socket is closed

    async def run() -> None:
        client = RobotClient(f"http://127.0.0.1:{port}", "anto", "r1", backoff=FAST, give_up_after=0.3)
        try:
            await client.connect()
        finally:
            await client.close(flush=False)

    with pytest.raises(ConnectionLost, match="giving up"):
        asyncio.run(run())


def test_a_message_over_the_frame_limit_is_not_sent(service: Service) -> None:
    service.ingestion.put_map("anto", layout()).result()
    server = LiveServer(service, Settings(ws_max_frame_bytes=2048)).start()

    async def run() -> Ack:
        async with RobotClient(server.url, "anto", "r1") as robot:
            with pytest.raises(MessageTooLarge, match="2048"):
                await robot.submit(detections_message(1, *[detection() for _ in range(30)]))
            return await robot.send(detections_message(2, detection()))

    try:
        assert asyncio.run(run()) == Ack(2)  # the connection is still open
    finally:
        server.stop()


def test_goal_frames_reach_the_callback(live: LiveServer) -> None:
    async def run() -> list[Goal]:
        goals: list[Goal] = []
        arrived = asyncio.Event()

        async def on_goal(goal: Goal) -> None:
            goals.append(goal)
            arrived.set()

        async with RobotClient(live.url, "anto", "r1", on_goal=on_goal) as robot, httpx.AsyncClient(base_url=live.url) as http:
            await robot.send_localization(1, 1.0, x=1.0, y=1.0)
            sent = await http.post("/maps/anto/robots/r1/goal", json={"x": 2.0, "y": 1.0, "yaw": 0.5})
            assert sent.status_code == 200, sent.text
            await arrived.wait()
        return goals

    assert asyncio.run(run()) == [Goal(2.0, 1.0, 0.5, "map")]


def test_http_ingest_sends_batches_and_a_resend_is_counted_as_duplicates(live: LiveServer) -> None:
    messages: list[dict[str, Any]] = [detections_message(seq, detection()) for seq in range(1, 12)]
    messages[6] = detections_message(7, detection(score=-1.0))
    with HttpIngest(live.url, "anto") as http:
        first = http.send_all(messages, batch=4)
        again = http.send_all(messages, batch=4)
    with HttpIngest(live.url, "nowhere") as nowhere, pytest.raises(Refused) as missing:
        nowhere.send([localization(1, 0.0, 0.0)])
    assert (first.accepted, first.duplicates, first.requests) == (10, 0, 3)
    assert [index for index, _ in first.rejected] == [6] and "score" in first.rejected[0][1]
    assert (again.accepted, again.duplicates) == (0, 10)
    assert missing.value.code == 404
    assert store_counts(live.service, "anto")["detections"] == 10


def test_http_ingest_retries_until_the_service_is_back(live: LiveServer) -> None:
    live.stop()

    class ComesBack(Backoff):
        """The service comes back when the client first backs off."""

        def delays(self) -> Iterator[float]:
            live.start()
            yield from FAST.delays()

    with HttpIngest(live.url, "anto", backoff=ComesBack(), give_up_after=20) as http:
        result = http.send([detections_message(1, detection())])
    assert result.accepted == 1 and result.retries == 1 and result.requests == 2
    assert store_counts(live.service, "anto")["detections"] == 1


def test_robot_urls_are_built_from_the_service_url() -> None:
    assert robot_url("https://maps.example/api/", "anto", "giraff 1") == "wss://maps.example/api/maps/anto/robots/giraff%201"
    with pytest.raises(ValueError, match="http://"):
        robot_url("ftp://x", "anto", "r1")
