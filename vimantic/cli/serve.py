"""`vimantic serve`: the HTTP and websocket service over an on-disk store."""

from __future__ import annotations

import ipaddress
import logging
import signal
import sys
from enum import Enum
from pathlib import Path

import typer
import uvicorn.logging

from kb import KnowledgeBase
from kb.errors import InvalidInput, VimanticError
from kb.heap import HeapFreezer
from reasoning import LiveReasoning
from vimantic.cli.output import console, errors
from vimantic.config import Settings, default_data_dir
from vimantic.server import uvicorn_server
from vimantic.service import Service

class LogLevel(str, Enum):
    """uvicorn's log levels (`trace` is below `debug`)."""

    critical = "critical"
    error = "error"
    warning = "warning"
    info = "info"
    debug = "debug"
    trace = "trace"


THREAD_SWITCH_SECONDS = 0.001
"""How long a thread may hold the interpreter while others wait (`sys.setswitchinterval`; Python's default: 5 ms)."""


def serve(
    data: Path | None = typer.Option(None, "--data", help="Store directory (default: $VIMANTIC_DATA or ~/.local/share/vimantic)."),
    host: str = typer.Option("127.0.0.1", help="Address to bind; loopback unless told otherwise."),
    port: int = typer.Option(8000, min=0, max=65535),
    token_file: Path | None = typer.Option(None, "--token-file", help="File holding the bearer token writes need (else $VIMANTIC_TOKEN)."),
    max_body: int = typer.Option(8 * 1024 * 1024, "--max-body", min=1024, help="Largest request body, bytes."),
    query_timeout: float = typer.Option(10.0, "--query-timeout", min=0.01, help="Deadline of every SPARQL query, seconds."),
    log_level: LogLevel = typer.Option(LogLevel.info, "--log-level", case_sensitive=False, help="uvicorn's and the service's own records."),
    store: str | None = typer.Option(
        None, "--store", help="Keep the maps in a remote store instead of --data: an Oxigraph server's base URL (`oxigraph serve`)."
    ),
    store_update: str | None = typer.Option(
        None, "--store-update", help="Any other SPARQL 1.1 store: its update endpoint (then --store is its query endpoint)."
    ),
    store_data: str | None = typer.Option(None, "--store-data", help="With --store-update: the store's Graph Store endpoint, for bulk loads."),
    protect_reads: bool = typer.Option(False, "--protect-reads", help="Reads need the token too (all but /healthz)."),
    cors_origin: list[str] = typer.Option([], "--cors-origin", help="An origin allowed to call the API from a browser (repeat); CORS is off without."),
    query_row_limit: int = typer.Option(100_000, "--query-row-limit", min=1, help="Most rows (or triples) a SPARQL answer may have."),
    query_workers: int = typer.Option(2, "--query-workers", min=1, help="SPARQL queries that may run at once (worker processes)."),
    query_memory: int = typer.Option(4096, "--query-memory", min=0, help="Memory limit of each query worker, MiB (0: none)."),
    ws_deflate: bool = typer.Option(
        False, "--ws-deflate/--no-ws-deflate", help="Offer websocket compression (permessage-deflate); off saves both ends CPU."
    ),
) -> None:
    """Serve the vimantic API (OpenAPI docs at /docs)."""
    data_dir = data or default_data_dir()
    show_logs(log_level.value)
    try:
        settings = Settings.from_environment(
            token_file=token_file, data_dir=data_dir, host=host, port=port, max_body_bytes=max_body, query_timeout=query_timeout,
            query_row_limit=query_row_limit, query_workers=query_workers, query_memory_mb=query_memory, ws_deflate=ws_deflate,
            protect_reads=protect_reads, cors_origins=tuple(cors_origin), store_url=store,
        )
        check_exposure(settings)
        if store is not None:
            service = Service(KnowledgeBase.remote(store, update_url=store_update, graph_store_url=store_data))
        else:
            service = Service.open(data_dir)
    except VimanticError as error:
        errors.print(f"[red]error:[/red] {error}")
        raise typer.Exit(2) from error
    console.print(
        f"vimantic serving store [bold]{store or data_dir}[/bold] on http://{host}:{port} "
        f"(writes {'need a token' if settings.token else 'open: no token configured'})"
    )
    # uvicorn shuts down gracefully on SIGINT/SIGTERM and then re-raises the signal with the handler it found;
    # make that handler a normal exit, so that the store is closed (queued writes committed, files flushed).
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    # The event loop (robots' frames and acks) shares the interpreter with the writer and the reasoner, which run
    # Python for milliseconds at a time: hand it over every millisecond rather than every five. Measured with 50
    # robots (two runs each): 2,349-2,494 vs 2,132-2,309 det/s, ack p99 1.7-2.3 s vs 3.1-3.6 s; batch ingest unchanged.
    sys.setswitchinterval(THREAD_SWITCH_SECONDS)
    # The reasoner's mirrors (each map's closure) in a process of their own: reasoning takes the second core instead
    # of a quarter of the interpreter. Same-session runs, 50 robots for 20 s: 50,000 detections acked in 20.4-20.5 s
    # with ack p99 1.8-2.0 s, vs 28.1 s and 8.1 s; HTTP batch ingest 4,830-4,882 vs 4,039-4,668 det/s.
    service.reasoning = LiveReasoning(service.kb, service.ingestion, process=True)
    heap = HeapFreezer().start()  # short collections however large the maps grow (see kb.heap)
    try:
        uvicorn_server(service, settings, log_level=log_level.value).run()
    except KeyboardInterrupt:
        pass
    finally:
        heap.stop()
        service.close()
        console.print("vimantic stopped; store closed")


SERVICE_LOGGERS = ("kb", "ingest", "reasoning", "queries", "vimantic")
"""The service's own loggers (one per layer), which `--log-level` sets as it sets uvicorn's."""


def show_logs(level: str) -> None:
    """Show the service's own log records (the store's, ingestion's, the reasoner's, the robots' connections) on stderr
    from `level` up, as uvicorn shows its own; without this only their warnings would show, unformatted."""
    numeric = logging.DEBUG if level.lower() == "trace" else logging.getLevelNamesMapping().get(level.upper(), logging.INFO)
    handler = logging.StreamHandler()
    handler.setFormatter(uvicorn.logging.DefaultFormatter("%(levelprefix)s %(name)s: %(message)s", use_colors=False))
    handler.set_name("vimantic serve")
    for name in SERVICE_LOGGERS:
        logger = logging.getLogger(name)
        logger.setLevel(numeric)
        for old in [h for h in logger.handlers if h.get_name() == "vimantic serve"]:
            logger.removeHandler(old)  # called again in one process (a test): one handler, not two
        logger.addHandler(handler)


def check_exposure(settings: Settings) -> None:
    """Warn when binding beyond loopback without a token; refuse read protection without one.

    Raises:
        InvalidInput: --protect-reads without a token.
    """
    if settings.protect_reads and settings.token is None:
        raise InvalidInput("--protect-reads needs a token: set VIMANTIC_TOKEN or give --token-file")
    if settings.token is None and not is_loopback(settings.host):
        message = f"binding {settings.host} without a token: anyone who can reach this port can write and delete maps; give --token-file"
        logging.getLogger(__name__).warning(message)
        errors.print(f"[yellow]warning:[/yellow] {message}")


def is_loopback(host: str) -> bool:
    """Whether `host` names only this machine (127.0.0.0/8, ::1, localhost)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False
