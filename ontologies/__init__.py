"""The ontologies shipped with vimantic, as package data: the T-box, the priors, the shapes."""

from importlib.resources import files
from importlib.resources.abc import Traversable


TBOX_FILES: tuple[str, ...] = ("vimantic.ttl", "rooms.ttl", "priors.ttl", "tasks.ttl", "functions.ttl", "confusions.ttl")
"""The Turtle files loaded into the ontology graph of every store, in order."""


def ontology_file(name: str) -> Traversable:
    """The packaged file `name` (for example "vimantic.ttl")."""
    return files(__name__).joinpath(name)


__all__ = ["TBOX_FILES", "ontology_file"]
