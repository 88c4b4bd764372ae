"""Query answers as bytes, in the SPARQL 1.1 results formats and the RDF graph formats, within limits.

Solutions are written here, row by row, in SPARQL Results JSON, XML, CSV and TSV (W3C RECs 2013), because
pyoxigraph's `QuerySolutions.serialize` writes a whole result set and cannot be stopped after N rows or at a
deadline. Graphs (CONSTRUCT, DESCRIBE) go through `pyoxigraph.serialize`, fed by a generator that counts the
triples and checks the deadline: raising in the generator stops the serialiser (it propagates the exception),
so the row limit and the deadline hold there too.

A deadline here is checked between rows. It cannot interrupt a query that computes everything before its
first row (ORDER BY, aggregates); `kb.query_engine` runs client queries in worker processes it can kill.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from typing import Any
from xml.sax.saxutils import escape, quoteattr

from pyoxigraph import BlankNode, Literal, NamedNode, QuerySolutions, RdfFormat, Triple, serialize

from kb.errors import InvalidInput, QueryTimeout
from kb.vocabulary import PREFIXES

_XSD_STRING = "http://www.w3.org/2001/XMLSchema#string"
_RDF_LANG_STRING = "http://www.w3.org/1999/02/22-rdf-syntax-ns#langString"
_CHECK_EVERY = 64


@dataclass(frozen=True)
class Format:
    """An answer format: its short name (the `format` of the HTTP API and the CLI) and media type."""

    name: str
    media_type: str
    rdf: RdfFormat | None = None


RESULT_FORMATS: dict[str, Format] = {
    "json": Format("json", "application/sparql-results+json"),
    "xml": Format("xml", "application/sparql-results+xml"),
    "csv": Format("csv", "text/csv"),
    "tsv": Format("tsv", "text/tab-separated-values"),
}
"""Formats of SELECT and ASK answers (ASK only in json and xml: CSV and TSV define no boolean)."""

GRAPH_FORMATS: dict[str, Format] = {
    "turtle": Format("turtle", "text/turtle", RdfFormat.TURTLE),
    "ntriples": Format("ntriples", "application/n-triples", RdfFormat.N_TRIPLES),
    "rdfxml": Format("rdfxml", "application/rdf+xml", RdfFormat.RDF_XML),
    "jsonld": Format("jsonld", "application/ld+json", RdfFormat.JSON_LD),
}
"""Formats of CONSTRUCT and DESCRIBE answers and of graphs."""

BOOLEAN_FORMATS = ("json", "xml")


def too_many(limit: int, what: str = "rows") -> InvalidInput:
    return InvalidInput(f"the query returns more than the limit of {limit} {what}; add a LIMIT")


def timed_out() -> QueryTimeout:
    return QueryTimeout("the query ran past its deadline and was stopped")


def limited(items: Iterable[Any], *, row_limit: int, deadline: float, what: str = "rows") -> Iterator[Any]:
    """`items`, raising InvalidInput after `row_limit` of them and QueryTimeout once `deadline` (monotonic) passed."""
    for count, item in enumerate(items, start=1):
        if count > row_limit:
            raise too_many(row_limit, what)
        if count % _CHECK_EVERY == 0 and time.monotonic() > deadline:
            raise timed_out()
        yield item
    if time.monotonic() > deadline:
        raise timed_out()


# ----------------------------------------------------------------------------------------------- JSON
def term_json(term: Any) -> dict[str, Any]:
    """One RDF term in the results JSON format (§3.2.2)."""
    if isinstance(term, NamedNode):
        return {"type": "uri", "value": term.value}
    if isinstance(term, BlankNode):
        return {"type": "bnode", "value": term.value}
    if isinstance(term, Literal):
        out: dict[str, Any] = {"type": "literal", "value": term.value}
        if term.language:
            out["xml:lang"] = term.language
        elif term.datatype.value not in (_XSD_STRING, _RDF_LANG_STRING):
            out["datatype"] = term.datatype.value
        return out
    if isinstance(term, Triple):
        return {"type": "triple", "value": {k: term_json(getattr(term, k)) for k in ("subject", "predicate", "object")}}
    raise TypeError(f"not an RDF term: {term!r}")


def _json(names: list[str], rows: Iterable[Any]) -> bytes:
    bindings = [{name: term_json(row[name]) for name in names if row[name] is not None} for row in rows]
    return json.dumps({"head": {"vars": names}, "results": {"bindings": bindings}}).encode()


# ------------------------------------------------------------------------------------------------ XML
def _term_xml(term: Any) -> str:
    if isinstance(term, NamedNode):
        return f"<uri>{escape(term.value)}</uri>"
    if isinstance(term, BlankNode):
        return f"<bnode>{escape(term.value)}</bnode>"
    if isinstance(term, Literal):
        if term.language:
            return f"<literal xml:lang={quoteattr(term.language)}>{escape(term.value)}</literal>"
        if term.datatype.value in (_XSD_STRING, _RDF_LANG_STRING):
            return f"<literal>{escape(term.value)}</literal>"
        return f"<literal datatype={quoteattr(term.datatype.value)}>{escape(term.value)}</literal>"
    if isinstance(term, Triple):
        parts = "".join(f"<{k}>{_term_xml(getattr(term, k))}</{k}>" for k in ("subject", "predicate", "object"))
        return f"<triple>{parts}</triple>"
    raise TypeError(f"not an RDF term: {term!r}")


_XML_HEAD = '<?xml version="1.0" encoding="UTF-8"?>\n<sparql xmlns="http://www.w3.org/2005/sparql-results#">\n'


def _xml(names: list[str], rows: Iterable[Any]) -> bytes:
    out = [_XML_HEAD, "<head>", *(f"<variable name={quoteattr(n)}/>" for n in names), "</head>\n<results>\n"]
    for row in rows:
        out.append("<result>")
        for name in names:
            value = row[name]
            if value is not None:
                out.append(f"<binding name={quoteattr(name)}>{_term_xml(value)}</binding>")
        out.append("</result>\n")
    out.append("</results>\n</sparql>\n")
    return "".join(out).encode()


# ------------------------------------------------------------------------------------------- CSV, TSV
def _csv_field(term: Any) -> str:
    # SPARQL 1.1 CSV (§2): IRIs and literals by their string alone, blank nodes as _:label; RFC 4180 quoting.
    if term is None:
        return ""
    if isinstance(term, BlankNode):
        text = f"_:{term.value}"
    elif isinstance(term, (NamedNode, Literal)):
        text = term.value
    else:
        text = str(term)
    if any(c in text for c in '",\r\n'):
        return '"' + text.replace('"', '""') + '"'
    return text


def _csv(names: list[str], rows: Iterable[Any]) -> bytes:
    lines = [",".join(names)]
    lines.extend(",".join(_csv_field(row[name]) for name in names) for row in rows)
    return ("\r\n".join(lines) + "\r\n").encode()


def _tsv_field(term: Any) -> str:
    # SPARQL 1.1 TSV (§3): terms in SPARQL/Turtle syntax; pyoxigraph writes them as N-Triples, which leaves
    # tabs in literals as they are, so they are escaped here.
    return "" if term is None else str(term).replace("\t", "\\t")


def _tsv(names: list[str], rows: Iterable[Any]) -> bytes:
    lines = ["\t".join(f"?{n}" for n in names)]
    lines.extend("\t".join(_tsv_field(row[name]) for name in names) for row in rows)
    return ("\n".join(lines) + "\n").encode()


_WRITERS: dict[str, Callable[[list[str], Iterable[Any]], bytes]] = {"json": _json, "xml": _xml, "csv": _csv, "tsv": _tsv}


def solutions_bytes(solutions: QuerySolutions, format: str = "json", *, row_limit: int, deadline: float) -> bytes:
    """Serialise SELECT solutions in `format`, refusing more than `row_limit` rows or going past `deadline`.

    Raises:
        InvalidInput: more rows than the limit (ask for fewer with LIMIT).
        QueryTimeout: the deadline passed while rows were still coming.
    """
    names = [v.value for v in solutions.variables]
    return _WRITERS[format](names, limited(solutions, row_limit=row_limit, deadline=deadline))


def boolean_bytes(value: bool, format: str = "json") -> bytes:
    """An ASK answer in `format` ("json" or "xml")."""
    if format == "xml":
        return f"{_XML_HEAD}<head/>\n<boolean>{'true' if value else 'false'}</boolean>\n</sparql>\n".encode()
    if format != "json":
        raise InvalidInput(f"an ASK answer can be JSON or XML, not {format}")
    return json.dumps({"head": {}, "boolean": bool(value)}).encode()


def graph_bytes(triples: Iterable[Any], format: str = "turtle", *, row_limit: int, deadline: float) -> bytes:
    """Serialise triples (or quads for "nquads") with pyoxigraph, within the row limit and the deadline."""
    rdf = GRAPH_FORMATS[format].rdf if format in GRAPH_FORMATS else RdfFormat.N_QUADS
    prefixes = PREFIXES if rdf in (RdfFormat.TURTLE, RdfFormat.RDF_XML) else None
    return serialize(limited(triples, row_limit=row_limit, deadline=deadline, what="triples"), format=rdf, prefixes=prefixes) or b""


# The first version's names, used by the CLI's embedded backend.
def select_json(solutions: QuerySolutions, *, row_limit: int, deadline: float) -> bytes:
    return solutions_bytes(solutions, "json", row_limit=row_limit, deadline=deadline)


def ask_json(value: bool) -> bytes:
    return boolean_bytes(value, "json")
