"""`vimantic review MAP [--max-score 0.9]`: uncertain objects worth revisiting, with a pose to look from."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.table import Table

from vimantic.cli.backend import open_backend
from vimantic.cli.output import console, reporting


def review_command(
    map_id: str = typer.Argument(..., metavar="MAP"),
    max_score: float = typer.Option(0.9, "--max-score", min=0.0, max=1.0),
    max_detections: int | None = typer.Option(None, "--max-detections", min=0, help="Default: the map's γ."),
    category: str | None = typer.Option(None, "--category"),
    room: str | None = typer.Option(None, "--room"),
    limit: int = typer.Option(50, "--limit", min=1, max=1000),
    as_json: bool = typer.Option(False, "--json"),
    data: Path | None = typer.Option(None, "--data"),
    server: str | None = typer.Option(None, "--server"),
    token: str | None = typer.Option(None, "--token", envvar="VIMANTIC_TOKEN"),
) -> None:
    """Uncertain objects worth revisiting (low score, few detections, conflicting labels), with a pose to look from.

    Exit 0 when something is worth revisiting, 1 when nothing is, 2 on bad input.
    """
    with reporting():
        params: dict[str, object] = {"max_score": max_score, "limit": limit}
        for key, value in (("max_detections", max_detections), ("category", category), ("room", room)):
            if value is not None:
                params[key] = value
        backend = open_backend(data, server, token)
        try:
            answer = backend.request("GET", f"/maps/{map_id}/review", params=params).json()
        finally:
            backend.close()
    if as_json:
        console.print_json(json.dumps(answer))
    else:
        table = Table(title=f"map {map_id}: {len(answer['items'])} of {answer['examined']} objects worth revisiting, least believed first")
        for column in ("id", "category", "room", "belief", "why", "look from (x, y, yaw)"):
            table.add_column(column)
        for item in answer["items"]:
            o, pose = item["object"], item["look_from"]
            where = "—" if pose is None else f"({pose['x']:.2f}, {pose['y']:.2f}, {pose['yaw']:.2f})"
            table.add_row(str(o["id"]), o["category"], o["room"] or "—", f"{item['belief']:.2f}", "; ".join(item["reasons"]), where)
        console.print(table)
    if not answer["items"]:
        raise typer.Exit(1)
