"""`WS /maps/{map}/rosbridge` and `WS /rosbridge?map=`: the rosbridge v2 server endpoint for unchanged ROS clients.

A robot running roslibpy or roslibjs connects as it would to a rosbridge_server: it advertises and publishes
`vimantic/DetectionArray` on `/ViMantic/Detections` (or the paper-era `vimantic/SemanticObjectArray` on
`/ViMantic/SemanticObjects`) and `tf2_msgs/TFMessage` on `/tf`, and subscribes to `/ViMantic/room_scores`,
`/ViMantic/objectsInRoom` and `/move_base_simple/goal` (see `vimantic.rosbridge.session`).

Query parameters: `map` (for `/rosbridge`), `robot` (its name; else learned from its tf frames), `frame` (the tf
frame that stands for the robot; else its base frame or the camera), `token` (for clients that cannot set an
`Authorization: Bearer` header, which is needed when the service has a token: without it the handshake is
refused with 401). An invalid or unknown map gets a `status` error op and the close code 1008 or 4404.

This module's `lifespan` runs the hub that publishes to these sessions and the client-mode connections.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections.abc import AsyncIterator

from fastapi import APIRouter, FastAPI, WebSocket
from fastapi.responses import JSONResponse
from starlette.concurrency import run_in_threadpool

from kb.errors import InvalidInput, Unauthorized
from kb.iris import validate_map_id, validate_name
from kb.maps import map_exists
from vimantic.api.auth import check_token
from vimantic.config import Settings
from vimantic.rosbridge import RosbridgeClients, RosbridgeHub, Session, protocol
from vimantic.service import Service

log = logging.getLogger(__name__)
router = APIRouter(tags=["rosbridge"])

CLOSE_POLICY = 1008
CLOSE_NO_SUCH_MAP = 4404
"""Close codes as the native robot websocket uses them."""


@contextlib.asynccontextmanager
async def lifespan(app: FastAPI) -> AsyncIterator[None]:
    service: Service = app.state.service
    settings: Settings = app.state.settings
    hub = RosbridgeHub(service, asyncio.get_running_loop())
    hub.start()
    clients = RosbridgeClients(service, hub, max_frame_bytes=settings.max_body_bytes)
    app.state.rosbridge_hub = hub
    app.state.rosbridge_clients = clients
    try:
        yield
    finally:
        await clients.close()
        await hub.close()


@router.websocket("/maps/{map_id}/rosbridge")
async def map_rosbridge(websocket: WebSocket, map_id: str) -> None:
    await serve(websocket, map_id)


@router.websocket("/rosbridge")
async def rosbridge(websocket: WebSocket) -> None:
    await serve(websocket, websocket.query_params.get("map"))


async def serve(websocket: WebSocket, map_id: str | None) -> None:
    """Run one robot's rosbridge session until it disconnects."""
    service: Service = websocket.app.state.service
    settings: Settings = websocket.app.state.settings
    header = websocket.headers.get("authorization")
    if header is None and "token" in websocket.query_params:
        header = f"Bearer {websocket.query_params['token']}"
    try:
        check_token(settings.token, header)
    except Unauthorized as error:
        await _refuse(websocket, str(error))
        return
    await websocket.accept()
    robot = websocket.query_params.get("robot") or None
    try:
        if map_id is None:
            raise InvalidInput("which map? connect to /maps/{map}/rosbridge or /rosbridge?map={map}")
        validate_map_id(map_id)
        if robot is not None:
            validate_name("robot name", robot)
    except InvalidInput as error:
        await _close(websocket, CLOSE_POLICY, str(error))
        return
    if not await run_in_threadpool(map_exists, service.kb, map_id):
        await _close(websocket, CLOSE_NO_SUCH_MAP, f"there is no map {map_id!r}; create it with PUT /maps/{map_id}")
        return
    session = Session(
        service,
        websocket.app.state.rosbridge_hub,
        map_id,
        role="server",
        send=websocket.send_text,
        robot=robot,
        frame=websocket.query_params.get("frame") or None,
        max_frame_bytes=settings.max_body_bytes,
    )
    async with session:
        while True:
            event = await websocket.receive()
            if event["type"] == "websocket.disconnect":
                return
            text = event.get("text")
            if text is None:
                session.receive_binary()
            else:
                await session.receive(text)


async def _close(websocket: WebSocket, code: int, message: str) -> None:
    """Say why in a status op (what a rosbridge client shows), then close with `code`."""
    await websocket.send_text(protocol.encode(protocol.status("error", message)))
    reason = message.encode()[:120].decode(errors="ignore")
    await websocket.close(code, reason)


async def _refuse(websocket: WebSocket, message: str) -> None:
    """Refuse the handshake with 401 and a JSON body (or close 1008 where the server cannot send a body)."""
    if "websocket.http.response" in websocket.scope.get("extensions", {}):
        response = JSONResponse({"error": message}, status_code=401, headers={"WWW-Authenticate": "Bearer"})
        await websocket.send_denial_response(response)
    else:
        await websocket.close(CLOSE_POLICY, message[:120])
