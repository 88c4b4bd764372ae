"""The service's settings: read once at start-up into one typed object and passed down."""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from pathlib import Path

from kb.errors import InvalidInput

DEFAULT_MAX_BODY = 8 * 1024 * 1024


@dataclass(frozen=True)
class Settings:
    """Everything configurable about a running service.

    `data_dir` None keeps the store in memory (tests); `token` None leaves writes open (loopback default).
    """

    data_dir: Path | None = None
    host: str = "127.0.0.1"
    port: int = 8000
    token: str | None = None
    max_body_bytes: int = DEFAULT_MAX_BODY
    query_timeout: float = 10.0
    query_row_limit: int = 100_000
    query_workers: int = 2
    """Worker processes for client SPARQL queries over an on-disk store (queries that may run at once)."""
    query_memory_mb: int = 4096
    """Address-space limit of each query worker; a query needing more is stopped."""
    protect_reads: bool = False
    """Reads need the bearer token too (every route but /healthz)."""
    cors_origins: tuple[str, ...] = ()
    """Origins allowed to call the API from a browser; none (CORS off) unless configured."""
    store_url: str | None = None
    """A remote SPARQL 1.1 store (an Oxigraph server's base URL) holding the maps instead of `data_dir`."""
    ws_max_frame_bytes: int = 1024 * 1024
    """The largest websocket frame (one v1 message) a robot may send; a bigger one closes with 1009."""
    ws_max_in_flight: int = 64
    """Unacknowledged messages per robot websocket; at this many the server stops reading (TCP backpressure)."""
    ws_max_rate: float = 2000.0
    """Messages per second a robot websocket may send on average (token bucket); past it, close 1008."""
    ws_burst: int = 2000
    """Messages a robot websocket may send at once above `ws_max_rate` (the token bucket's size)."""
    ws_deflate: bool = False
    """Offer websocket compression (permessage-deflate). Off: a robot's frame is a few hundred bytes of JSON, and
    compressing every frame and ack cost both ends CPU (50 robots: 0.13 of a core of the 2 the machine has)."""

    @classmethod
    def from_environment(cls, token_file: Path | None = None, **overrides: object) -> Settings:
        """Settings from `overrides`, the token from `token_file` or else `VIMANTIC_TOKEN`.

        Raises:
            InvalidInput: the token file cannot be read or is empty.
        """
        token = os.environ.get("VIMANTIC_TOKEN") or None
        if token_file is not None:
            try:
                token = token_file.read_text(encoding="utf-8").strip()
            except OSError as error:
                raise InvalidInput(f"cannot read the token file {token_file}: {error.strerror}") from error
            if not token:
                raise InvalidInput(f"the token file {token_file} is empty")
        return replace(cls(token=token), **overrides)  # type: ignore[arg-type]


def default_data_dir() -> Path:
    """Where maps live when no --data is given: $VIMANTIC_DATA, else $XDG_DATA_HOME/vimantic."""
    if os.environ.get("VIMANTIC_DATA"):
        return Path(os.environ["VIMANTIC_DATA"])
    base = Path(os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share")
    return base / "vimantic"
