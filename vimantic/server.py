"""Running the app under uvicorn, the same way for `vimantic serve` and for the tests."""

from __future__ import annotations

import socket

import uvicorn

from vimantic.api import create_app
from vimantic.config import Settings
from vimantic.service import Service


def uvicorn_server(service: Service, settings: Settings, *, log_level: str = "info") -> uvicorn.Server:
    """A uvicorn server for the app over `service` (bound later: `serve(server, settings)` or with sockets)."""
    config = uvicorn.Config(
        create_app(service, settings),
        host=settings.host,
        port=settings.port,
        log_level=log_level,
        # The sans-I/O websockets protocol: the legacy one is deprecated by websockets ≥ 14.
        ws="websockets-sansio",
        ws_per_message_deflate=settings.ws_deflate,
        lifespan="on",
        timeout_graceful_shutdown=10,
    )
    return uvicorn.Server(config)


def bound_socket(host: str, port: int) -> socket.socket:
    """A socket bound to (host, port); port 0 lets the OS choose a free one."""
    sock = socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.bind((host, port))
    return sock
