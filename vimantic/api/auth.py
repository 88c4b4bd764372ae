"""Bearer-token protection: when a token is configured, every write route requires it (`require_writer`);
with `--protect-reads` every read does too (`ReadGuard`). CORS is off unless origins are configured.
"""

from __future__ import annotations

import hmac

from fastapi import FastAPI, Request
from fastapi.middleware.cors import CORSMiddleware
from fastapi.responses import JSONResponse
from starlette.requests import HTTPConnection
from starlette.types import ASGIApp, Receive, Scope, Send

from kb.errors import InvalidInput, Unauthorized
from vimantic.config import Settings


def check_token(expected: str | None, header: str | None) -> None:
    """Raise Unauthorized unless `header` is `Bearer <expected>` (or no token is configured)."""
    if expected is None:
        return
    if not header or not header.startswith("Bearer "):
        raise Unauthorized("this write needs 'Authorization: Bearer <token>' (the service was started with a token)")
    if not hmac.compare_digest(header[len("Bearer ") :].strip().encode(), expected.encode()):
        raise Unauthorized("the bearer token is wrong")


async def require_writer(request: Request) -> None:
    """FastAPI dependency for write routes (a coroutine, so that it runs on the event loop: see `vimantic.api.deps`)."""
    check_token(request.app.state.settings.token, request.headers.get("authorization"))


OPEN_PATHS = frozenset({"/healthz"})
"""Paths that stay open when reads are protected (liveness probes)."""


class ReadGuard:
    """With `Settings.protect_reads`, every HTTP request and websocket but `OPEN_PATHS` needs the bearer token.

    Pure ASGI middleware, so that it covers every route, also those added later, before any handler runs.
    CORS preflight requests (OPTIONS) pass, since browsers send them without credentials; the CORS middleware
    answers them. A websocket may give the token as `?token=` (browsers cannot set its headers).
    """

    def __init__(self, app: ASGIApp, token: str | None) -> None:
        self.app = app
        self.token = token

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket") or self.token is None or scope.get("path") in OPEN_PATHS:
            await self.app(scope, receive, send)
            return
        if scope["type"] == "http" and scope.get("method") == "OPTIONS":
            await self.app(scope, receive, send)
            return
        connection = HTTPConnection(scope)
        header = connection.headers.get("authorization")
        if header is None and scope["type"] == "websocket" and "token" in connection.query_params:
            header = f"Bearer {connection.query_params['token']}"
        try:
            check_token(self.token, header)
        except Unauthorized as error:
            message = str(error).replace("this write", "this service (reads are protected)")
            if scope["type"] == "websocket":
                await send({"type": "websocket.close", "code": 1008, "reason": message[:120]})
                return
            response = JSONResponse({"error": message}, status_code=401, headers={"WWW-Authenticate": "Bearer"})
            await response(scope, receive, send)
            return
        await self.app(scope, receive, send)


def install(app: FastAPI, settings: Settings) -> None:
    """Add read protection and CORS to `app` as configured (both off by default)."""
    if settings.protect_reads:
        if settings.token is None:
            raise InvalidInput("--protect-reads needs a token (VIMANTIC_TOKEN or --token-file)")
        app.add_middleware(ReadGuard, token=settings.token)
    if settings.cors_origins:
        # Added last, so it is outermost: it answers preflights before the read guard sees them.
        app.add_middleware(
            CORSMiddleware,
            allow_origins=list(settings.cors_origins),
            allow_methods=["GET", "HEAD", "POST", "PUT", "DELETE"],
            allow_headers=["Authorization", "Content-Type", "Accept"],
        )
