"""`vimantic replay STREAM.ndjson --server URL`: a recorded stream to a running service over the robots' websocket.

Exit codes: 0 every message acknowledged (duplicates of an earlier replay included); 1 the replay ended with
messages unacknowledged (the service could not be reached again within --give-up-after); 2 a usage or input
error: a bad option, an unreadable file or line, a message the service refused, an unknown map, a refused token.
"""

from __future__ import annotations

import asyncio
import json
from pathlib import Path

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from vimantic.cli.backend import CommandError, RemoteBackend
from vimantic.cli.output import console, errors, reporting
from vimantic.client import ConnectionLost, Refused
from vimantic.client.replay import Replay, ReplayTotals, StreamLine, read_stream


def parse_rate(text: str) -> float | None:
    """`max` (None: as fast as acks allow) or a positive speed-up of the stamps' timing.

    >>> parse_rate("max"), parse_rate("2")
    (None, 2.0)
    """
    if text.strip().lower() == "max":
        return None
    try:
        rate = float(text)
    except ValueError:
        rate = float("nan")
    if not rate > 0 or rate == float("inf"):
        raise typer.BadParameter(f"expected a positive number or 'max', got {text!r}", param_hint="--rate")
    return rate


def replay(
    stream: Path = typer.Argument(..., exists=True, dir_okay=False, readable=True, help="NDJSON file of v1 messages."),
    server: str = typer.Option(..., "--server", help="URL of the running vimantic service (http://host:8000)."),
    map_id: str | None = typer.Option(None, "--map", help="The map to feed (default: the `map` of --layout)."),
    layout: Path | None = typer.Option(None, "--layout", exists=True, dir_okay=False, help="layout.json to create or update the map with first."),
    rate: str = typer.Option("1.0", "--rate", help="Speed-up of the stamps' timing (1.0 = as recorded), or 'max'."),
    robot: str | None = typer.Option(None, "--robot", help="Replay only this robot's messages (a filter, not a rename)."),
    token: str | None = typer.Option(None, "--token", envvar="VIMANTIC_TOKEN", help="Bearer token for a service that needs one."),
    window: int = typer.Option(32, "--window", min=1, max=1024, help="Messages in flight per robot before waiting for acks."),
    give_up_after: float = typer.Option(60.0, "--give-up-after", min=0.1, help="Seconds of failed reconnection before stopping."),
) -> None:
    """Stream a recording to a service as its robots would, one websocket per robot; resumes after a dropped connection."""
    speed = parse_rate(rate)
    with reporting():
        lines, unreadable = _read(stream)
        map_id = _prepare_map(server, token, map_id, layout)
        session = Replay(server, map_id, token=token, rate=speed, robot=robot, window=window, give_up_after=give_up_after)
        chosen = session.select(lines)
        if not chosen:
            raise CommandError(f"{stream} has no messages{f' of robot {robot!r}' if robot else ''} to replay")
        failure = _run(session, chosen, stream.name)
    print_summary(session.totals, unreadable)
    if failure is not None:
        errors.print(f"[red]error:[/red] {failure}")
        raise typer.Exit(1 if isinstance(failure, ConnectionLost) else 2)
    if session.totals.errors or unreadable:
        raise typer.Exit(2)


def _read(stream: Path) -> tuple[list[StreamLine], list[tuple[int, str]]]:
    try:
        return read_stream(stream)
    except OSError as error:
        raise CommandError(f"cannot read {stream}: {error.strerror}") from error


def _prepare_map(server: str, token: str | None, map_id: str | None, layout: Path | None) -> str:
    """The map to feed, created or updated from `layout` first when given."""
    body = None
    if layout is not None:
        try:
            body = json.loads(layout.read_text(encoding="utf-8"))
        except ValueError as error:
            raise CommandError(f"{layout} is not valid JSON: {error}") from error
        map_id = map_id or (body.get("map") if isinstance(body, dict) else None)
    if not map_id:
        raise CommandError("give the map to feed with --map (or a --layout whose `map` names it)")
    backend = RemoteBackend(server, token)
    try:
        if body is not None:
            put = backend.put_map(map_id, body)
            console.print(f"map [bold]{map_id}[/bold] {'created' if put['created'] else 'updated'}: {put['rooms']} rooms, {put['doors']} doors")
        elif not backend.map_exists(map_id):
            raise CommandError(f"there is no map {map_id!r} on {server}; give its --layout (a layout.json) to create it")
    finally:
        backend.close()
    return map_id


def _run(session: Replay, lines: list[StreamLine], name: str) -> Exception | None:
    """Run the replay with a progress bar; the failure that stopped it, if any (the totals say how far it got)."""
    with Progress(
        TextColumn("[bold]replay[/bold] {task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[reconnects]} reconnects"),
        TimeElapsedColumn(),
        console=errors,
        transient=False,
    ) as progress:
        task = progress.add_task(name, total=len(lines), reconnects=0)

        def advance(totals: ReplayTotals) -> None:
            reconnects = sum(c.stats.reconnects for c in session.clients.values())
            progress.update(task, completed=totals.answered, reconnects=reconnects)

        session.on_answer = advance
        try:
            asyncio.run(session.run(lines))
        except (Refused, ConnectionLost) as error:
            return error
    return None


def print_summary(totals: ReplayTotals, unreadable: list[tuple[int, str]]) -> None:
    console.print(
        f"{totals.sent} sent, {totals.acked} acknowledged ({totals.duplicates} duplicates), {len(totals.errors)} refused, "
        f"{totals.unacknowledged} unacknowledged, {len(unreadable)} unreadable lines; {totals.detections} detections; "
        f"{totals.rate:,.1f} messages/s over {totals.seconds:.1f} s; {totals.reconnects} reconnects ({totals.resent} resent)"
    )
    problems = sorted([*unreadable, *totals.errors])
    for line, error in problems[:10]:
        errors.print(f"[yellow]line {line}:[/yellow] {error}")
    if len(problems) > 10:
        errors.print(f"… and {len(problems) - 10} more")
