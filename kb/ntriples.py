"""Serialising typed values to N-Triples terms, for the writer's SPARQL UPDATE data blocks.

Writes go to the store as `DELETE DATA`/`INSERT DATA` text because it is the only atomic remove-and-add
that pyoxigraph offers, and building the text is ~10x cheaper than building `Quad` objects in Python (see
DESIGN.md's performance facts). No client string is ever pasted in here: every term is produced by one of
these functions from a typed value — IRIs are checked against the N-Triples IRIREF grammar, numbers must
be finite, and strings are escaped by pyoxigraph's own serialiser.
"""

from __future__ import annotations

import math
import re
from datetime import UTC, datetime
from functools import lru_cache

from pyoxigraph import Literal

from kb.errors import InvalidInput
from kb.vocabulary import XSD_BOOLEAN, XSD_DATETIME, XSD_DOUBLE, XSD_INTEGER

# N-Triples IRIREF excludes these characters (RDF 1.1 N-Triples §6.4).
_IRI_FORBIDDEN = re.compile(r'[\x00-\x20<>"{}|^`\\]')
_DOUBLE = f"^^<{XSD_DOUBLE}>"
_INTEGER = f"^^<{XSD_INTEGER}>"
_DATETIME = f"^^<{XSD_DATETIME}>"
_TRUE = f'"true"^^<{XSD_BOOLEAN}>'
_FALSE = f'"false"^^<{XSD_BOOLEAN}>'


@lru_cache(maxsize=65536)
def iri(value: str) -> str:
    """`<value>`, after checking that `value` is a valid IRIREF.

    >>> iri("https://w3id.org/vimantic/ontology#Bottle")
    '<https://w3id.org/vimantic/ontology#Bottle>'
    """
    if not value or _IRI_FORBIDDEN.search(value) or ":" not in value:
        raise InvalidInput(f"not an absolute IRI: {value!r}")
    return f"<{value}>"


def double(value: float) -> str:
    """An xsd:double literal; NaN and infinities are refused.

    >>> double(0.25)
    '"0.25"^^<http://www.w3.org/2001/XMLSchema#double>'
    """
    value = float(value)
    if not math.isfinite(value):
        raise InvalidInput(f"expected a finite number, got {value!r}")
    return f'"{value!r}"{_DOUBLE}'


def boolean(value: bool) -> str:
    """An xsd:boolean literal.

    >>> boolean(True)
    '"true"^^<http://www.w3.org/2001/XMLSchema#boolean>'
    """
    return _TRUE if value else _FALSE


def integer(value: int) -> str:
    """An xsd:integer literal."""
    return f'"{int(value)}"{_INTEGER}'


@lru_cache(maxsize=65536)
def string(value: str) -> str:
    """An xsd:string literal, escaped by pyoxigraph.

    >>> string('say "hi"')
    '"say \\\\"hi\\\\""'
    """
    return str(Literal(value))


def typed(value: str, datatype: str) -> str:
    """A literal of another datatype (for example a geo:wktLiteral)."""
    return f"{string(value)}^^{iri(datatype)}"


def datetime_from_stamp(stamp: float) -> str:
    """An xsd:dateTime literal in UTC from a Unix time stamp in seconds."""
    if not math.isfinite(stamp):
        raise InvalidInput(f"expected a finite time stamp, got {stamp!r}")
    text = datetime.fromtimestamp(stamp, tz=UTC).isoformat(timespec="microseconds").replace("+00:00", "Z")
    return f'"{text}"{_DATETIME}'


def stamp_from_datetime(text: str) -> float:
    """The Unix time stamp of an xsd:dateTime lexical form written by `datetime_from_stamp`."""
    return datetime.fromisoformat(text.replace("Z", "+00:00")).timestamp()


def triple(subject: str, predicate: str, obj: str) -> str:
    """One N-Triples statement from three serialised terms."""
    return f"{subject} {predicate} {obj} ."
