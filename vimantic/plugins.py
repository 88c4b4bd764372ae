"""Task plugins: task queries registered by entry point, each with its HTTP routes, CLI commands and `.rq` queries.

A plugin is a `Plugin` object that a distribution names in the entry-point group `vimantic.plugins`::

    [project.entry-points."vimantic.plugins"]
    count-rooms = "my_package.plugin:PLUGIN"

    # my_package/plugin.py
    PLUGIN = Plugin(
        name="count-rooms",
        summary="How many rooms a map has",
        routers=("my_package.routes:router",),          # fastapi.APIRouter objects, "module:attribute"
        commands=(("count-rooms", "my_package.cli:count_rooms"),),   # typer command functions
        queries=("my_package/count_rooms",),            # the .rq files it owns: <package>/sparql/<name>.rq
    )

The service includes every plugin's routers in its app (`vimantic.api.app.create_app`) and the CLI registers every
plugin's commands (`vimantic.cli.commands`); `GET /plugins` lists what is loaded. References are strings, resolved
when the app or the CLI is built, so that the server never imports CLI code and the CLI never builds routes it does
not serve. A CLI command reaches its routes through `vimantic.cli.backend` (`backend.request(...)`), which runs them
on the embedded store (`--data`) or against a service (`--server`) with the same JSON answers.

A plugin that cannot be loaded (an import error, a missing `.rq`, a duplicate name) is logged and left out; the
others still load, so one broken plugin never takes the service down. vimantic's own tasks are plugins declared in
its `pyproject.toml`; if its installed metadata is stale and lacks them, they are loaded from `BUILTIN` with a warning.
"""

from __future__ import annotations

import importlib
import logging
from collections.abc import Callable
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any

from kb.queryfiles import load_query

log = logging.getLogger(__name__)

GROUP = "vimantic.plugins"
BUILTIN: dict[str, str] = {
    "find-object": "vimantic.api.tasks:PLUGIN",
    "navigation": "vimantic.api.navigation:PLUGIN",
    "choose-robot": "vimantic.api.choose_robot:PLUGIN",
    "review": "vimantic.api.review:PLUGIN",
    "report": "vimantic.api.report:PLUGIN",
    "find-for": "vimantic.api.find_for:PLUGIN",
    "ask": "vimantic.api.ask:PLUGIN",
}
"""vimantic's own plugins, as its pyproject.toml declares them."""


class PluginError(Exception):
    """A plugin that cannot be loaded: what was expected and what was found."""


@dataclass(frozen=True)
class Plugin:
    """What a task plugin provides. Every reference is `"module:attribute"`, resolved on demand."""

    name: str
    summary: str
    routers: tuple[str, ...] = ()
    """`fastapi.APIRouter` objects holding its HTTP routes."""
    commands: tuple[tuple[str, str], ...] = ()
    """(command name, typer command function) pairs for the `vimantic` CLI."""
    queries: tuple[str, ...] = ()
    """The `.rq` files it owns, as `<package>/<name>` (file `<package>/sparql/<name>.rq`)."""

    def load_routers(self) -> list[Any]:
        return [resolve(ref) for ref in self.routers]

    def load_commands(self) -> list[tuple[str, Callable[..., Any]]]:
        return [(name, resolve(ref)) for name, ref in self.commands]

    def check(self) -> None:
        """Resolve every reference and read every query, so that a broken plugin fails when it is loaded.

        Raises:
            PluginError: naming the reference that failed.
        """
        if not self.name or not isinstance(self.name, str):
            raise PluginError(f"a plugin needs a name, got {self.name!r}")
        for ref in (*self.routers, *(ref for _, ref in self.commands)):
            resolve(ref)
        for query in self.queries:
            package, _, name = query.rpartition("/")
            try:
                load_query(package, name)
            except (FileNotFoundError, ModuleNotFoundError) as error:
                raise PluginError(f"plugin {self.name!r} owns query {query!r}, which cannot be read: {error}") from error


def resolve(reference: str) -> Any:
    """The object a `"module:attribute"` reference names.

    >>> resolve("vimantic.plugins:GROUP")
    'vimantic.plugins'
    """
    module_name, _, attribute = reference.partition(":")
    if not module_name or not attribute:
        raise PluginError(f"a reference must be 'module:attribute', got {reference!r}")
    try:
        target: Any = importlib.import_module(module_name)
        for part in attribute.split("."):
            target = getattr(target, part)
    except (ImportError, AttributeError) as error:
        raise PluginError(f"cannot resolve {reference!r}: {error}") from error
    return target


def _as_plugin(loaded: Any, origin: str) -> Plugin:
    if callable(loaded) and not isinstance(loaded, Plugin):
        loaded = loaded()
    if not isinstance(loaded, Plugin):
        raise PluginError(f"{origin} must name a vimantic.plugins.Plugin, got {type(loaded).__name__}")
    loaded.check()
    return loaded


def discover() -> list[Plugin]:
    """Every loadable plugin: the entry points of group `vimantic.plugins`, then any missing built-in one."""
    found: dict[str, Plugin] = {}
    for point in sorted(entry_points(group=GROUP), key=lambda p: p.name):
        origin = f"entry point {point.name!r} ({point.value})"
        try:
            plugin = _as_plugin(point.load(), origin)
        except Exception as error:  # noqa: BLE001 - a third-party plugin may fail in any way; it must not stop the service
            log.error("plugin %s is left out: %s", origin, error)
            continue
        if plugin.name in found:
            log.error("plugin %s is left out: the name %r is already taken", origin, plugin.name)
            continue
        found[plugin.name] = plugin
    for name, reference in BUILTIN.items():
        if name not in found:
            log.warning("vimantic's own plugin %r has no entry point (stale install? run pip install -e .); loading it directly", name)
            try:
                found[name] = _as_plugin(resolve(reference), f"built-in plugin {name!r}")
            except PluginError as error:
                log.error("built-in plugin %r is left out: %s", name, error)
    return list(found.values())
