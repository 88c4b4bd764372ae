"""`vimantic refuse MAP [--mode paper|default]`: rebuild a map's objects from its stored detections."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from vimantic.cli.backend import CommandError, open_backend
from vimantic.cli.output import console, reporting


def refuse(
    map_id: str = typer.Argument(..., metavar="MAP"),
    mode: str | None = typer.Option(None, "--mode", help="Re-fuse in this mode, 'default' or 'paper' (it becomes the map's); default: the map's."),
    as_json: bool = typer.Option(False, "--json"),
    data: Path | None = typer.Option(None, "--data"),
    server: str | None = typer.Option(None, "--server"),
    token: str | None = typer.Option(None, "--token", envvar="VIMANTIC_TOKEN"),
) -> None:
    """Replay a map's stored detections through a fresh object manager (what live ingestion of the same stream gives).

    Exit 0 when done, 2 on bad input (an unknown map or mode).
    """
    with reporting():
        if mode is not None and mode not in ("default", "paper"):
            raise CommandError(f"--mode takes 'default' or 'paper', got {mode!r}")
        backend = open_backend(data, server, token)
        try:
            answer = backend.request("POST", f"/maps/{map_id}/refuse", json={"mode": mode} if mode else None).json()
        finally:
            backend.close()
    if as_json:
        console.print_json(json.dumps(answer))
        return
    filtered = ", ".join(f"{n} {reason}" for reason, n in sorted(answer["filtered"].items())) or "none"
    console.print(
        f"map {answer['map']} re-fused in {answer['mode']} mode: {answer['frames']} frames, {answer['detections']} detections "
        f"({answer['fused']} fused; filtered: {filtered}); {answer['objects']} objects, {answer['shown']} shown; "
        f"{answer['relinked']} detections relinked"
    )
