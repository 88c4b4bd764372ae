"""`vimantic ask MAP "heat the meal"`: a task in words, its interpretation, a plan and the candidates."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import typer
from rich.table import Table

from vimantic.cli.backend import open_backend
from vimantic.cli.find import candidates_table, places_table, start_of
from vimantic.cli.output import console, reporting


def interpretation_table(matches: list[dict[str, Any]]) -> Table:
    table = Table(title="interpretation")
    for column in ("role", "kind", "label", "score", "how", "words", "matched"):
        table.add_column(column, justify="right" if column == "score" else "left")
    for m in matches:
        table.add_row(m["role"], m["kind"], m["label"], f"{m['score']:.2f}", m["how"], " ".join(m["words"]), m["matched"])
    return table


def ask(
    map_id: str = typer.Argument(..., metavar="MAP"),
    text: str = typer.Argument(..., help="The task in words, e.g. 'heat the meal', 'bring me something to drink from'."),
    robot: str | None = typer.Option(None, "--robot", help="Start from this robot's last pose."),
    start: str | None = typer.Option(None, "--from", help="Start from this point: X,Y in metres."),
    limit: int = typer.Option(5, "--limit", min=1, max=1000),
    semantic: bool = typer.Option(True, "--semantic/--no-semantic", help="Use the optional sentence-embedding model when installed."),
    explain: bool = typer.Option(False, "--explain", help="Print the SPARQL the answer ran."),
    as_json: bool = typer.Option(False, "--json", help="Print the API's JSON answer."),
    data: Path | None = typer.Option(None, "--data"),
    server: str | None = typer.Option(None, "--server"),
    token: str | None = typer.Option(None, "--token", envvar="VIMANTIC_TOKEN"),
) -> None:
    """What a task in words asks for, the plan (find X, go to Y) and the candidates.

    Exit 0 when a candidate is found (or, for "go to the kitchen", a room), 1 when none is (likely places are printed
    then), 2 when the words are not understood or the input is bad.
    """
    with reporting():
        body: dict[str, object] = {"text": text, "limit": limit, "semantic": semantic, "explain": explain, **start_of(robot, start)}
        backend = open_backend(data, server, token)
        try:
            answer = backend.request("POST", f"/maps/{map_id}/tasks/ask", json=body).json()
        finally:
            backend.close()
    if as_json:
        console.print_json(json.dumps(answer))
    else:
        console.print(interpretation_table(answer["interpretation"]))
        if answer["unmatched"]:
            console.print(f"not matched: {', '.join(answer['unmatched'])}")
        if answer["note"]:
            console.print(f"note: {answer['note']}", markup=False)  # it names the extra as vimantic[nlp]
        for number, step in enumerate(answer["plan"], 1):
            console.print(f"{number}. {step['action']}: {json.dumps(step['detail'])}")
        if answer["candidates"]:
            console.print(candidates_table(f"candidates, paths over {answer['via']}", answer["candidates"]))
        elif answer["places"]:
            console.print(places_table("likely places, nearest first", answer["places"]))
        for run in answer.get("explain") or []:
            console.print(f"[bold]{run['name']}[/bold] ({run['rows']} rows) bindings {run['bindings']}\n{run['query']}")
    rooms_only = all(m["kind"] == "room" for m in answer["interpretation"] if m["role"] == "target")
    if not answer["candidates"] and not (rooms_only and answer["places"]):
        raise typer.Exit(1)
