"""`vimantic choose-robot MAP --room-category bathroom [--category sink] [--near bedroom] [--dispatch]`."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.table import Table

from vimantic.cli.backend import open_backend
from vimantic.cli.output import console, reporting


def choose_robot(
    map_id: str = typer.Argument(..., metavar="MAP"),
    room_category: str = typer.Option(..., "--room-category", help="The room to go to, e.g. bathroom."),
    category: str | None = typer.Option(None, "--category", help="The object to check there, e.g. sink."),
    near: str | None = typer.Option(None, "--near", help="Prefer the room nearest to rooms of this category, e.g. bedroom."),
    robots: list[str] | None = typer.Option(None, "--robot", help="Only these robots (repeat the option)."),
    dispatch: bool = typer.Option(False, "--dispatch", help="Send the chosen robot the goal."),
    explain: bool = typer.Option(False, "--explain"),
    as_json: bool = typer.Option(False, "--json"),
    data: Path | None = typer.Option(None, "--data"),
    server: str | None = typer.Option(None, "--server"),
    token: str | None = typer.Option(None, "--token", envvar="VIMANTIC_TOKEN"),
) -> None:
    """Which robot should go to the room of a category (nearest to rooms of another), and check an object there.

    Exit 0 when a robot is chosen (and, with --dispatch, the goal sent), 1 when none is, 2 on bad input.
    """
    with reporting():
        body: dict[str, object] = {"room_category": room_category, "dispatch": dispatch, "explain": explain}
        if category is not None:
            body["category"] = category
        if near is not None:
            body["near_room_category"] = near
        if robots:
            body["robots"] = robots
        backend = open_backend(data, server, token)
        try:
            answer = backend.request("POST", f"/maps/{map_id}/tasks/choose-robot", json=body, allow={409}).json()
        finally:
            backend.close()
    if as_json:
        console.print_json(json.dumps(answer))
    else:
        rooms = Table(title=f"{answer['room_category']} rooms" + (f", by path to the nearest {answer['near_room_category']}" if answer["near_room_category"] else ""))
        for column in ("room", "category", "source", "nearest", "path (m)"):
            rooms.add_column(column)
        for r in answer["rooms"]:
            distance = "—" if r["distance_to_near"] is None else f"{r['distance_to_near']:.2f}"
            rooms.add_row(r["room"], r["category"], r["source"], r["near_room"] or "—", distance)
        console.print(rooms)
        target = answer["target"]
        if target is not None:
            what = f"{target['object']['category']} {target['object']['id']}" if target["object"] else "the room"
            g = target["goal"]
            console.print(f"target: {what} in {target['room']}; goal ({g['x']:.2f}, {g['y']:.2f}, yaw {g['yaw']:.2f})")
        table = Table(title=f"robots (paths over {answer['via']})")
        for column in ("robot", "path (m)", "battery", "workload", "note"):
            table.add_column(column)
        for r in answer["robots"]:
            table.add_row(
                ("→ " if r["name"] == answer["chosen"] else "") + r["name"],
                "—" if r["path_length"] is None else f"{r['path_length']:.2f}",
                "—" if r["battery"] is None else f"{r['battery']:.0%}",
                "—" if r["workload"] is None else str(r["workload"]),
                r["note"] or "",
            )
        console.print(table)
        console.print(f"chosen: {answer['chosen'] or 'none'} — {answer['reason']}")
        if answer.get("dispatch"):
            d = answer["dispatch"]
            console.print("goal sent" if d["sent"] else f"[red]goal not sent:[/red] {d['error']}")
    if answer["chosen"] is None or (answer.get("dispatch") and not answer["dispatch"]["sent"]):
        raise typer.Exit(1)
