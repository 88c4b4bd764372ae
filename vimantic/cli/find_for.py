"""`vimantic find-for MAP FUNCTION`: the objects that afford a function, cheapest to reach first, or likely places."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from vimantic.cli.backend import open_backend
from vimantic.cli.find import candidates_table, places_table, start_of
from vimantic.cli.output import console, reporting


def find_for(
    map_id: str = typer.Argument(..., metavar="MAP"),
    function: str = typer.Argument(..., help="A function's label or alt label, e.g. 'heating food', sit, 'keep food fresh'."),
    robot: str | None = typer.Option(None, "--robot", help="Start from this robot's last pose."),
    start: str | None = typer.Option(None, "--from", help="Start from this point: X,Y in metres."),
    room: str | None = typer.Option(None, "--room", help="Only objects (and places) in this room."),
    limit: int = typer.Option(5, "--limit", min=1, max=1000),
    explain: bool = typer.Option(False, "--explain", help="Print the SPARQL the answer ran."),
    as_json: bool = typer.Option(False, "--json", help="Print the API's JSON answer."),
    data: Path | None = typer.Option(None, "--data"),
    server: str | None = typer.Option(None, "--server"),
    token: str | None = typer.Option(None, "--token", envvar="VIMANTIC_TOKEN"),
) -> None:
    """Objects that afford a function (through the class hierarchy of the T-box), each with its reasoning chain.

    Exit 0 when a candidate is found, 1 when none is (likely places are printed then), 2 on bad input.
    """
    with reporting():
        body: dict[str, object] = {"function": function, "limit": limit, "explain": explain, **start_of(robot, start)}
        if room is not None:
            body["room"] = room
        backend = open_backend(data, server, token)
        try:
            answer = backend.request("POST", f"/maps/{map_id}/tasks/find-for", json=body).json()
        finally:
            backend.close()
    if as_json:
        console.print_json(json.dumps(answer))
    else:
        where = f"robot {answer['robot']}" if answer["robot"] else "the given point"
        s = answer["start"]
        if answer["candidates"]:
            title = f"{answer['function']} from {where} at ({s['x']:.2f}, {s['y']:.2f}), paths over {answer['via']}"
            console.print(candidates_table(title, answer["candidates"]))
            for c in answer["candidates"]:
                console.print(f"  {c['id']}: {c['explanation']}")
        else:
            console.print(f"nothing that affords {answer['function']} is shown in map {map_id}")
            if answer["places"]:
                console.print(places_table(f"likely places for what affords {answer['function']}, nearest first", answer["places"]))
        for run in answer.get("explain") or []:
            console.print(f"[bold]{run['name']}[/bold] ({run['rows']} rows) bindings {run['bindings']}\n{run['query']}")
    if not answer["candidates"]:
        raise typer.Exit(1)
