"""FastAPI dependencies shared by the routes."""

from __future__ import annotations

import asyncio
from concurrent.futures import Future
from typing import TypeVar

from fastapi import Request

from vimantic.config import Settings
from vimantic.service import Service

T = TypeVar("T")


# The dependencies are coroutines although they never wait: FastAPI runs a plain function dependency in its thread
# pool, a round trip through another thread (and the interpreter lock) for every request.
async def get_service(request: Request) -> Service:
    return request.app.state.service  # type: ignore[no-any-return]


async def get_settings(request: Request) -> Settings:
    return request.app.state.settings  # type: ignore[no-any-return]


async def committed(future: Future[T]) -> T:
    """Wait, without blocking the event loop, for a write job to be committed."""
    return await asyncio.wrap_future(future)
