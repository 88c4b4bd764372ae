"""`vimantic export MAP [--format] [--out FILE]` and `vimantic import MAP FILE [--format] [--replace]`.

The export is the map as a self-contained OWL ontology (T-box + A-box, see `kb.export`); import writes a map
back from one (renaming its IRIs when MAP differs from the map in the file). Both work on the embedded
store (`--data DIR`) or against a running service (`--server URL`).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import httpx
import typer

from kb.export import FORMATS, export_map, import_map
from kb.errors import VimanticError
from vimantic.cli.backend import CommandError
from vimantic.cli.output import console, reporting
from vimantic.config import default_data_dir
from vimantic.service import Service

SUFFIXES = {".ttl": "turtle", ".owl": "rdfxml", ".rdf": "rdfxml", ".xml": "rdfxml", ".nq": "nquads", ".nt": "ntriples"}


def _format(name: str) -> str:
    if name not in FORMATS:
        raise CommandError(f"--format must be one of {', '.join(FORMATS)}; got {name!r}")
    return name


def _remote(server: str, token: str | None) -> httpx.Client:
    headers = {"Authorization": f"Bearer {token}"} if token else {}
    return httpx.Client(base_url=server.rstrip("/"), headers=headers, timeout=300.0)


def _check(response: httpx.Response, server: str) -> httpx.Response:
    if response.status_code >= 400:
        try:
            message = response.json().get("error") or response.text
        except ValueError:
            message = response.text
        raise CommandError(f"{server} answered {response.status_code}: {message}")
    return response


def export(
    map_id: str = typer.Argument(..., metavar="MAP"),
    format: str = typer.Option("turtle", "--format", help="turtle, rdfxml (owlready2, Protégé), nquads (keeps the graphs), ntriples."),
    out: Path | None = typer.Option(None, "--out", help="Write to FILE instead of stdout."),
    inferred: bool = typer.Option(False, "--inferred", help="Include the map's inferred graph."),
    data: Path | None = typer.Option(None, "--data"),
    server: str | None = typer.Option(None, "--server"),
    token: str | None = typer.Option(None, "--token", envvar="VIMANTIC_TOKEN"),
) -> None:
    """Export a map as an OWL ontology (T-box + A-box)."""
    with reporting():
        fmt = _format(format)
        if server is not None:
            with _remote(server, token) as client:
                try:
                    response = client.get(f"/maps/{map_id}/export", params={"format": fmt, "inferred": str(inferred).lower()})
                except httpx.TransportError as error:
                    raise CommandError(f"cannot reach the vimantic service at {server}: {error}") from error
                body = _check(response, server).content
        else:
            with Service.open(data or default_data_dir()) as service:
                try:
                    body = export_map(service.kb, map_id, fmt, inferred=inferred)
                except VimanticError as error:
                    raise CommandError(str(error)) from error
    if out is None:
        sys.stdout.buffer.write(body)
        sys.stdout.buffer.flush()
    else:
        out.write_bytes(body)
        console.print(f"exported map {map_id} to {out} ({len(body)} bytes, {fmt})", highlight=False)


def import_(
    map_id: str = typer.Argument(..., metavar="MAP"),
    file: Path = typer.Argument(..., metavar="FILE", exists=True, dir_okay=False),
    format: str | None = typer.Option(None, "--format", help="turtle, rdfxml, nquads, ntriples (default: from the file's suffix)."),
    replace: bool = typer.Option(False, "--replace", help="Replace the map when it exists."),
    data: Path | None = typer.Option(None, "--data"),
    server: str | None = typer.Option(None, "--server"),
    token: str | None = typer.Option(None, "--token", envvar="VIMANTIC_TOKEN"),
) -> None:
    """Import a map from an export (or any file describing one map) as MAP."""
    with reporting():
        fmt = _format(format or SUFFIXES.get(file.suffix.lower(), "turtle"))
        body = file.read_bytes()
        if server is not None:
            with _remote(server, token) as client:
                try:
                    response = client.post(f"/maps/{map_id}/import", params={"format": fmt, "replace": str(replace).lower()}, content=body)
                except httpx.TransportError as error:
                    raise CommandError(f"cannot reach the vimantic service at {server}: {error}") from error
                report = _check(response, server).json()
        else:
            with Service.open(data or default_data_dir()) as service:
                try:
                    future = import_map(service.kb, map_id, body, fmt, replace=replace, invalidate=service.ingestion.invalidate)
                    result = future.result()
                except VimanticError as error:
                    raise CommandError(str(error)) from error
            report = {
                "map": result.map,
                "source_map": result.source_map,
                "statements": result.statements,
                "inferred": result.inferred,
                "skipped": result.skipped,
                "replaced": result.replaced,
            }
    console.print_json(json.dumps(report))
