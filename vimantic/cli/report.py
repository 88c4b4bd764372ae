"""`vimantic report MAP GT.json` (or `--against OTHER_MAP`): the map's quality and the causes of its errors, with an optional SVG plot."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import typer
from rich.table import Table
from rich.text import Text

from vimantic.cli.backend import CommandError, open_backend
from vimantic.cli.output import console, reporting


def report(
    map_id: str = typer.Argument(..., metavar="MAP"),
    ground_truth: Path | None = typer.Argument(None, metavar="GT.json", help="Ground truth (the simulator's ground_truth.json)."),
    against: str | None = typer.Option(None, "--against", help="Compare with another saved map instead."),
    max_distance: float = typer.Option(0.20, "--max-distance", min=0.001, max=100.0, help="Distance criterion, metres."),
    min_iou: float = typer.Option(0.25, "--min-iou", min=0.001, max=1.0, help="Footprint IoU criterion."),
    min_detections: int | None = typer.Option(None, "--min-detections", min=1, help="Objects counted (default: γ)."),
    svg: Path | None = typer.Option(None, "--svg", help="Write an SVG plot of map against reference here."),
    objects: bool = typer.Option(False, "--objects", help="Print every map object with its nearest reference."),
    as_json: bool = typer.Option(False, "--json"),
    data: Path | None = typer.Option(None, "--data"),
    server: str | None = typer.Option(None, "--server"),
    token: str | None = typer.Option(None, "--token", envvar="VIMANTIC_TOKEN"),
) -> None:
    """A map's quality against ground truth or another map: right, wrong, (un)detected, precision, recall, F1, and where
    the errors come from (a cause for each wrong object and each undetected reference object).

    Exit 0 on a report, 2 on bad input.
    """
    with reporting():
        if (ground_truth is None) == (against is None):
            raise CommandError("give the ground truth GT.json or --against OTHER_MAP, not both")
        params: dict[str, object] = {"max_distance": max_distance, "min_iou": min_iou, "plot": svg is not None}
        if min_detections is not None:
            params["min_detections"] = min_detections
        body = None
        if ground_truth is not None:
            try:
                body = json.loads(ground_truth.read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
                raise CommandError(f"cannot read the ground truth {ground_truth}: {error}") from error
        else:
            params["against"] = against
        backend = open_backend(data, server, token)
        try:
            if body is not None:
                answer = backend.request("POST", f"/maps/{map_id}/report", json=body, params=params).json()
            else:
                answer = backend.request("GET", f"/maps/{map_id}/report", params=params).json()
        finally:
            backend.close()
        if svg is not None:
            try:
                svg.write_text(answer["svg"], encoding="utf-8")
            except OSError as error:
                raise CommandError(f"cannot write {svg}: {error.strerror}") from error
    if as_json:
        console.print_json(json.dumps({k: v for k, v in answer.items() if k != "svg"}))
        return
    table = Table(title=f"map {answer['map']} against {answer['reference']}: {answer['detections']} detections, "
                        f"{answer['map_objects']} map objects (≥ {answer['min_detections']} detections), {answer['reference_objects']} reference objects")
    for column in ("criterion", "right", "wrong", "duplicates", "detected", "undetected", "precision", "recall", "F1"):
        table.add_column(column, justify="left" if column == "criterion" else "right")
    for key in ("distance", "iou"):
        s = answer[key]
        name = f"nearest points < {s['threshold']:g} m" if key == "distance" else f"footprint IoU ≥ {s['threshold']:g}"
        table.add_row(name, *(str(s[k]) for k in ("right", "wrong", "duplicates", "detected", "undetected")), *(_rate(s[k]) for k in ("precision", "recall", "f1")))
    console.print(table)
    if answer["rooms"] is not None:
        right = sum(r["right"] for r in answer["rooms"])
        console.print(f"rooms: {right} of {len(answer['rooms'])} categorised right ({_rate(answer['room_accuracy'])})")
    _print_causes(answer["errors"])
    if objects:
        detail = Table(title="map objects")
        for column in ("id", "category", "detections", "nearest reference", "distance (m)", "match"):
            detail.add_column(column)
        for o in answer["objects"]:
            distance = "—" if o["nearest_distance"] is None else f"{o['nearest_distance']:.3f}"
            detail.add_row(str(o["id"]), o["category"], str(o["detections"]), Text(o["nearest_reference"] or "—"), distance, Text(o["match_distance"] or "wrong"))
        console.print(detail)
    if svg is not None:
        console.print(f"plot written to {svg}")


def _print_causes(errors: dict[str, Any]) -> None:
    """The table of where the errors come from: each wrong object and each undetected reference object, with its cause."""
    wrong, missed = errors["false_positives"], errors["false_negatives"]
    if not wrong and not missed:
        return
    causes = errors["causes"]
    table = Table(title=f"where the errors come from ({errors['criterion']} criterion)")
    for column in ("error", "object", "cause", "detections", "robots", "why"):
        table.add_column(column, justify="right" if column == "detections" else "left")
    for e in wrong:  # names come from robots and ground truths: shown as text, never read as rich markup
        table.add_row("wrong", Text(f"#{e['object']} {e['category']}"), e["cause"], str(e["detections"]), Text(_sources(e["robots"])), Text(e["explanation"]))
    for e in missed:
        table.add_row("undetected", Text(f"{e['reference']} ({e['category']})"), e["cause"], str(e["detections"]), Text(_sources(e["robots"])), Text(e["explanation"]))
    console.print(table)
    console.print(f"{len(wrong)} wrong by cause: {_counts(causes['false_positives'])}")
    console.print(f"{len(missed)} undetected by cause: {_counts(causes['false_negatives'])}")


def _counts(counts: dict[str, int]) -> str:
    return ", ".join(f"{cause} {n}" for cause, n in counts.items()) or "none"


def _sources(sources: list[dict[str, Any]]) -> str:
    return ", ".join(f"{s['name']} {s['detections']}" for s in sources) or "—"


def _rate(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.1%}"
