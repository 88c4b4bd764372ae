"""`vimantic find MAP CATEGORY`: objects of a category, cheapest to reach first, or likely places when none is known."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import typer
from rich.table import Table

from vimantic.cli.backend import CommandError, open_backend
from vimantic.cli.output import console, reporting


def parse_point(text: str, option: str = "--from") -> dict[str, float]:
    """'1.5,-2' -> {"x": 1.5, "y": -2.0}."""
    try:
        x, y = (float(part) for part in text.split(","))
    except ValueError as error:
        raise CommandError(f"{option} takes X,Y in metres (for example 1.5,-2), got {text!r}") from error
    return {"x": x, "y": y}


def start_of(robot: str | None, start: str | None) -> dict[str, object]:
    """The task body's start: `{"robot": NAME}` or `{"from": {x, y}}`; exactly one of --robot and --from."""
    if (robot is None) == (start is None):
        raise CommandError("give exactly one of --robot NAME or --from X,Y")
    return {"robot": robot} if robot is not None else {"from": parse_point(start)}  # type: ignore[arg-type]


def _metres(value: float | None) -> str:
    return "unreachable" if value is None else f"{value:.2f}"


def candidates_table(title: str, candidates: list[dict[str, Any]]) -> Table:
    table = Table(title=title)
    for column in ("id", "category", "x", "y", "room", "score", "detections", "P(real)", "path (m)", "straight (m)", "cost (m)"):
        table.add_column(column, justify="left" if column in ("category", "room") else "right")
    for c in candidates:
        p = c["position"]
        table.add_row(
            str(c["id"]), c["category"], f"{p['x']:.2f}", f"{p['y']:.2f}", c["room"] or "—", f"{c['score']:.2f}", str(c["detections"]),
            f"{c['p_real']:.3f}", _metres(c["path_length"]), f"{c['distance']:.2f}", _metres(c["expected_cost"]),
        )
    return table


def places_table(title: str, places: list[dict[str, Any]]) -> Table:
    table = Table(title=title)
    for column in ("kind", "category", "room", "x", "y", "likelihood", "path (m)"):
        table.add_column(column, justify="right" if column in ("x", "y", "likelihood", "path (m)") else "left")
    for p in places:
        table.add_row(p["kind"], p["category"], p["room"] or "—", f"{p['position']['x']:.2f}", f"{p['position']['y']:.2f}", f"{p['likelihood']:.2f}", _metres(p["path_length"]))
    return table


def find(
    map_id: str = typer.Argument(..., metavar="MAP"),
    category: str = typer.Argument(..., help="A class label, e.g. bottle, 'dining table', furniture."),
    robot: str | None = typer.Option(None, "--robot", help="Start from this robot's last pose."),
    start: str | None = typer.Option(None, "--from", help="Start from this point: X,Y in metres."),
    room: str | None = typer.Option(None, "--room", help="Only objects (and places) in this room."),
    limit: int = typer.Option(5, "--limit", min=1, max=1000),
    miss_penalty: float = typer.Option(10.0, "--miss-penalty", min=0.0, help="Metres an object that is not there costs."),
    robot_radius: float | None = typer.Option(None, "--robot-radius", min=0.0, max=5.0, help="Grid inflation, metres."),
    explain: bool = typer.Option(False, "--explain", help="Print the SPARQL the answer ran."),
    as_json: bool = typer.Option(False, "--json", help="Print the API's JSON answer."),
    data: Path | None = typer.Option(None, "--data"),
    server: str | None = typer.Option(None, "--server"),
    token: str | None = typer.Option(None, "--token", envvar="VIMANTIC_TOKEN"),
) -> None:
    """Objects of a category, cheapest to reach first (path length + (1 − P(real)) · miss penalty).

    Exit 0 when a candidate is found, 1 when none is (likely places are printed then), 2 on bad input.
    """
    with reporting():
        body: dict[str, object] = {"category": category, "limit": limit, "miss_penalty": miss_penalty, "explain": explain, **start_of(robot, start)}
        if room is not None:
            body["room"] = room
        if robot_radius is not None:
            body["robot_radius"] = robot_radius
        backend = open_backend(data, server, token)
        try:
            answer = backend.request("POST", f"/maps/{map_id}/tasks/find-object", json=body).json()
        finally:
            backend.close()
    if as_json:
        console.print_json(json.dumps(answer))
    else:
        where = f"robot {answer['robot']}" if answer["robot"] else "the given point"
        s = answer["start"]
        if answer["candidates"]:
            console.print(candidates_table(f"{answer['category']} from {where} at ({s['x']:.2f}, {s['y']:.2f}), paths over {answer['via']}", answer["candidates"]))
        else:
            console.print(f"no {answer['category']} is shown in map {map_id}")
            if answer["places"]:
                console.print(places_table(f"likely places for a {answer['category']}, nearest first", answer["places"]))
        for run in answer.get("explain") or []:
            console.print(f"[bold]{run['name']}[/bold] ({run['rows']} rows) bindings {run['bindings']}\n{run['query']}")
    if not answer["candidates"]:
        raise typer.Exit(1)
