"""`vimantic reason MAP [--ontology FILE] [--full] [--explain ROOM]`: the rooms of a map, their categories and why.

On the embedded store (`--data DIR`) the map is reasoned from scratch (OWL 2 RL closure, room model, consistency)
and its inferred graph rewritten, unless `--ontology` adds another ontology (then nothing is written). Against a
service (`--server URL`) the live answer of `GET /maps/{map}/rooms` is printed, or `POST` with `--ontology`;
`--full` asks the service to rebuild the inferred graph first.

Exit codes: 0 consistent, 1 the map is inconsistent (the issues are printed), 2 bad input (no such map or room,
an unreadable ontology).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import httpx
import typer
from rich.table import Table

from reasoning import reason_map, replace_inferred, room_categories
from vimantic.api.rooms import rooms_out, rooms_with_ontology
from vimantic.cli.backend import CommandError, LocalBackend, RemoteBackend, open_backend
from vimantic.cli.output import console, reporting


def _local(backend: LocalBackend, map_id: str, ontology: Path | None, model: str) -> dict[str, Any]:
    kb = backend.service.kb
    try:
        if ontology is not None:
            return rooms_with_ontology(kb, map_id, _read(ontology), ontology.name, model).model_dump()
        reasoning = reason_map(kb, map_id, model=model)  # type: ignore[arg-type]
        if model == "bayes":
            replace_inferred(kb, map_id, reasoning.output()).result()
        rooms = room_categories(kb, map_id, model=model, reasoning=reasoning)  # type: ignore[arg-type]
        answer = rooms_out(map_id, rooms, reasoning.report, model).model_dump()
        answer["closure"] = {"asserted": reasoning.asserted, "inferred": len(reasoning.output()),
                             "seconds": {k: round(s, 4) for k, s in reasoning.seconds.items()}}
        return answer
    except (LookupError, ValueError) as error:  # NotFound, InvalidInput
        raise CommandError(str(error)) from error


def _remote(backend: RemoteBackend, map_id: str, ontology: Path | None, model: str, full: bool) -> dict[str, Any]:
    def send(method: str, path: str, **options: Any) -> dict[str, Any]:
        try:
            response = backend.client.request(method, path, **options)
        except httpx.TransportError as error:
            raise CommandError(f"cannot reach the vimantic service at {backend.url}: {error}") from error
        if response.status_code >= 400:
            try:
                message = response.json().get("error") or response.text
            except ValueError:
                message = response.text
            raise CommandError(f"{backend.url} answered {response.status_code}: {message}")
        return response.json()  # type: ignore[no-any-return]

    if ontology is not None:
        kind = "application/rdf+xml" if ontology.suffix.lower() in (".owl", ".rdf", ".xml") else "text/turtle"
        return send("POST", f"/maps/{map_id}/rooms", params={"model": model}, content=_read(ontology), headers={"Content-Type": kind})
    closure = send("POST", f"/maps/{map_id}/reason") if full else None
    answer = send("GET", f"/maps/{map_id}/rooms", params={"model": model})
    if closure is not None:
        answer["closure"] = {"asserted": closure["asserted"], "inferred": closure["inferred"], "seconds": closure["seconds"]}
    return answer


def _read(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except OSError as error:
        raise CommandError(f"cannot read the ontology {path}: {error.strerror}") from error


def rooms_table(answer: dict[str, Any], *, full: bool) -> Table:
    table = Table(title=f"rooms of {answer['map']} ({answer['model']} model" + (f", with {answer['ontology']}" if answer.get("ontology") else "") + ")")
    for column in ("room", "category", "asserted", "crisp (OWL)", "best", "p", "inferred", "issues"):
        table.add_column(column, justify="right" if column == "p" else "left")
    if full:
        table.add_column("distribution")
    for room in answer["rooms"]:
        best = room["best"] or {}
        row = [
            room["id"], room["category"] or "—", room["asserted"] or "", ", ".join(room["crisp"]), best.get("category", ""),
            f"{best['probability']:.2f}" if best else "", room["inferred"] or "", str(len(room["issues"])) if room["issues"] else "",
        ]
        if full:
            row.append(", ".join(f"{c['category']} {c['probability']:.2f}" for c in room["distribution"]))
        table.add_row(*row)
    return table


def explain(answer: dict[str, Any], room_id: str) -> None:
    rooms = {r["id"]: r for r in answer["rooms"]}
    if room_id not in rooms:
        raise CommandError(f"map {answer['map']!r} has no room {room_id!r}; its rooms are: {', '.join(rooms) or 'none'}")
    room = rooms[room_id]
    console.print(f"[bold]{room_id}[/bold]: {room['category'] or 'unknown'}" + (f" (asserted by the layout: {room['asserted']})" if room["asserted"] else ""))
    for reason in room["explanation"]["crisp"]:
        objects = ", ".join(f"{o['category']} #{o['id']} (score {o['score']:.2f}, {o['detections']} detections)" for o in reason["objects"])
        console.print(f"  crisp: {reason['category']} because it contains {objects} ({', '.join(v.rsplit('#', 1)[-1] for v in reason['via'])})")
    if not room["explanation"]["crisp"]:
        console.print("  crisp: no category (no confirmed object decides one)")
    for reason in room["explanation"]["probabilistic"]:
        console.print(f"  {answer['model']}: {reason['category']} {reason['probability']:.3f}")
        for o in reason["objects"]:
            console.print(f"    {o['category']} #{o['id']}: score {o['score']:.2f}, {o['detections']} detections, weight {o['weight']:.2f}, +{o['contribution']:.2f}")
    for issue in room["issues"]:
        console.print(f"  [red]inconsistent[/red] ({issue['rule']}): {issue['message']}")


def reason(
    map_id: str = typer.Argument(..., metavar="MAP"),
    ontology: Path | None = typer.Option(None, "--ontology", help="Add an ontology (e.g. ViMantic's SemanticMap.owl); nothing is written."),
    full: bool = typer.Option(False, "--full", help="Rebuild the closure from scratch and print every category's probability."),
    explain_room: str | None = typer.Option(None, "--explain", metavar="ROOM", help="Say why a room has its categories."),
    model: str = typer.Option("bayes", "--model", help="bayes (vimantic's room model) or paper (ViMantic's)."),
    as_json: bool = typer.Option(False, "--json", help="Print the API's JSON answer."),
    data: Path | None = typer.Option(None, "--data"),
    server: str | None = typer.Option(None, "--server"),
    token: str | None = typer.Option(None, "--token", envvar="VIMANTIC_TOKEN"),
) -> None:
    """Exit 0 when the map is consistent, 1 when it is not, 2 on bad input."""
    with reporting():
        if model not in ("bayes", "paper"):
            raise CommandError(f"--model is bayes or paper, not {model!r}")
        backend = open_backend(data, server, token)
        try:
            if isinstance(backend, LocalBackend):
                answer = _local(backend, map_id, ontology, model)
            else:
                answer = _remote(backend, map_id, ontology, model, full)  # type: ignore[arg-type]
        finally:
            backend.close()
        if as_json:
            console.print_json(json.dumps(answer))
        elif explain_room is not None:
            explain(answer, explain_room)
        else:
            console.print(rooms_table(answer, full=full))
            if full and "closure" in answer:
                c = answer["closure"]
                console.print(f"closure: {c['asserted']} asserted statements, {c['inferred']} inferred; seconds {c['seconds']}")
            for issue in answer["issues"]:
                console.print(f"[red]inconsistent[/red] ({issue['rule']}): {issue['message']}")
    if answer["consistent"] is False:
        raise typer.Exit(1)
