"""`vimantic grid MAP map.yaml` attaches a ROS map_server occupancy grid; `vimantic path MAP` measures a path."""

from __future__ import annotations

import base64
import json
from pathlib import Path

import typer

from vimantic.cli.backend import CommandError, open_backend
from vimantic.cli.find import parse_point, start_of
from vimantic.cli.output import console, reporting


def grid(
    map_id: str = typer.Argument(..., metavar="MAP"),
    yaml_file: Path | None = typer.Argument(None, metavar="MAP_YAML", help="The map_server YAML; its `image:` is read beside it."),
    robot_radius: float = typer.Option(0.2, "--robot-radius", min=0.0, max=5.0, help="Default inflation radius, metres."),
    delete: bool = typer.Option(False, "--delete", help="Detach the map's grid instead."),
    as_json: bool = typer.Option(False, "--json"),
    data: Path | None = typer.Option(None, "--data"),
    server: str | None = typer.Option(None, "--server"),
    token: str | None = typer.Option(None, "--token", envvar="VIMANTIC_TOKEN"),
) -> None:
    """Attach (or replace, or with --delete detach) a map's occupancy grid; without MAP_YAML, show the attached one."""
    with reporting():
        body = None
        if yaml_file is not None:
            try:
                text = yaml_file.read_text(encoding="utf-8")
            except (OSError, UnicodeDecodeError) as error:
                raise CommandError(f"cannot read {yaml_file}: {error}") from error
            image = _image_name(text)
            pgm_path = (yaml_file.parent / image) if not Path(image).is_absolute() else Path(image)
            try:
                pgm = pgm_path.read_bytes()
            except OSError as error:
                raise CommandError(f"the YAML names image {image!r}, which cannot be read at {pgm_path}: {error.strerror}") from error
            body = {"yaml": text, "pgm_base64": base64.b64encode(pgm).decode("ascii"), "robot_radius": robot_radius}
        backend = open_backend(data, server, token)
        try:
            if delete:
                answer = backend.request("DELETE", f"/maps/{map_id}/grid").json()
            elif body is not None:
                answer = backend.request("PUT", f"/maps/{map_id}/grid", json=body).json()
            else:
                answer = backend.request("GET", f"/maps/{map_id}/grid").json()
        finally:
            backend.close()
    if as_json or delete:
        console.print_json(json.dumps(answer))
    else:
        console.print(
            f"map {answer['map']}: grid {answer['image']} {answer['width']}×{answer['height']} at {answer['resolution']} m/cell, "
            f"origin {tuple(answer['origin'])}, {answer['free_cells']} free cells, robot radius {answer['robot_radius']} m"
        )


def _image_name(text: str) -> str:
    import yaml

    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise CommandError(f"the map YAML does not parse: {error}") from error
    image = data.get("image") if isinstance(data, dict) else None
    if not isinstance(image, str) or not image:
        raise CommandError("the map YAML needs 'image', the PGM file's name")
    return image


def path(
    map_id: str = typer.Argument(..., metavar="MAP"),
    to: str = typer.Option(..., "--to", help="The goal: X,Y in metres."),
    start: str | None = typer.Option(None, "--from", help="The start: X,Y in metres."),
    robot: str | None = typer.Option(None, "--robot", help="Start from this robot's last pose."),
    robot_radius: float | None = typer.Option(None, "--robot-radius", min=0.0, max=5.0),
    as_json: bool = typer.Option(False, "--json"),
    data: Path | None = typer.Option(None, "--data"),
    server: str | None = typer.Option(None, "--server"),
    token: str | None = typer.Option(None, "--token", envvar="VIMANTIC_TOKEN"),
) -> None:
    """The shortest path and its length (grid, else rooms and doors). Exit 1 when the goal cannot be reached."""
    with reporting():
        body: dict[str, object] = {**start_of(robot, start), "to": parse_point(to, "--to")}
        if robot_radius is not None:
            body["robot_radius"] = robot_radius
        backend = open_backend(data, server, token)
        try:
            answer = backend.request("POST", f"/maps/{map_id}/tasks/path", json=body).json()
        finally:
            backend.close()
    if as_json:
        console.print_json(json.dumps(answer))
    elif answer["reachable"]:
        corners = " → ".join(f"({p['x']:.2f}, {p['y']:.2f})" for p in answer["waypoints"])
        console.print(f"{answer['length']:.2f} m over {answer['via']}: {corners}")
    else:
        console.print(f"unreachable over {answer['via']}")
    if not answer["reachable"]:
        raise typer.Exit(1)
