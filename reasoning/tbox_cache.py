"""owlrl's closure of an ontology, kept in a file beside the store so that the next process need not compute it.

Closing vimantic's ontology with owlrl takes 3-4 s of one core: half of the start-up of `vimantic serve` (and of its
restart after a crash, while the robots wait) and of every CLI command that reasons. The closure depends only on the
ontology, on owlrl and rdflib, and on `reasoning.tbox`'s own code, so a file named by a digest of all four holds it
for any later process: a change in any of them names another file, and the old ones are deleted when it is written.

The file is a cache, never the truth: one that cannot be read, or does not hold a closure, is ignored (with a
warning) and written anew, and a directory that cannot be written leaves the closure to be computed every time, as
before. It is written whole to a temporary name and renamed, so a process killed half-way leaves no partial file.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import tempfile
from importlib import metadata
from pathlib import Path

from reasoning.terms import Triple3

log = logging.getLogger(__name__)

PREFIX = "tbox-closure-"
_CODE = Path(__file__).with_name("tbox.py")


def cache_key(ontology_digest: str) -> str:
    """The file name's digest: the ontology's (blank-node independent) digest, the versions of owlrl and rdflib, and
    the code that closes it."""
    parts = [ontology_digest, metadata.version("owlrl"), metadata.version("rdflib"), _code_digest()]
    return hashlib.sha256("\0".join(parts).encode()).hexdigest()[:32]


def _code_digest() -> str:
    try:
        return hashlib.sha256(_CODE.read_bytes()).hexdigest()
    except OSError:  # installed without its sources: the package's version stands for its code
        return "vimantic " + metadata.version("vimantic")


def read(directory: Path, key: str) -> tuple[frozenset[Triple3], tuple[str, ...]] | None:
    """The closure and owlrl's error messages stored under `key`, or None when there is no usable file."""
    path = directory / f"{PREFIX}{key}.json"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as error:
        log.warning("ignoring the T-box closure cache %s, which cannot be read: %s", path, error)
        return None
    parsed = _parse(data)
    if parsed is None:
        log.warning("ignoring the T-box closure cache %s, which does not hold a closure", path)
    return parsed


def write(directory: Path, key: str, closure: frozenset[Triple3], errors: tuple[str, ...]) -> None:
    """Store a closure under `key` and delete the files of other keys; a failure is logged, never raised."""
    path = directory / f"{PREFIX}{key}.json"
    text = json.dumps({"closure": sorted(closure), "errors": list(errors)}, separators=(",", ":"))
    try:
        directory.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(prefix=f".{PREFIX}", suffix=".tmp", dir=directory)
        try:
            with os.fdopen(handle, "w", encoding="utf-8") as file:
                file.write(text)
            os.replace(temporary, path)
        except BaseException:
            os.unlink(temporary)
            raise
        for old in directory.glob(f"{PREFIX}*.json"):
            if old != path:
                old.unlink(missing_ok=True)
    except OSError as error:
        log.warning("cannot keep the T-box closure in %s (it will be computed again next time): %s", directory, error)
        return
    log.info("kept the T-box closure in %s", path)


def _parse(data: object) -> tuple[frozenset[Triple3], tuple[str, ...]] | None:
    if not isinstance(data, dict):
        return None
    closure, errors = data.get("closure"), data.get("errors")
    if not isinstance(closure, list) or not closure or not isinstance(errors, list):
        return None
    if not all(isinstance(e, str) for e in errors):
        return None
    if not all(isinstance(t, list) and len(t) == 3 and all(isinstance(term, str) and term for term in t) for t in closure):
        return None
    return frozenset((s, p, o) for s, p, o in closure), tuple(errors)
