"""Content negotiation for SPARQL answers: which results format or RDF format an `Accept` header asks for.

The writers themselves are in `kb.results` (row by row for solutions, pyoxigraph's serialisers for graphs,
both within the row limit and the deadline); this module only maps media types to them (RFC 9110 §12.5.1:
q-values, `type/*` and `*/*`), so that a 406 can be answered before a query runs.
"""

from __future__ import annotations

from dataclasses import dataclass

from kb.results import BOOLEAN_FORMATS, GRAPH_FORMATS, RESULT_FORMATS, ask_json, select_json

__all__ = ["Negotiated", "accepts_html", "ask_json", "graph_format", "negotiate", "results_format", "select_json"]

RESULTS_BY_MEDIA_TYPE = {
    "application/sparql-results+json": "json",
    "application/json": "json",
    "application/sparql-results+xml": "xml",
    "application/xml": "xml",
    "text/xml": "xml",
    "text/csv": "csv",
    "text/tab-separated-values": "tsv",
}
GRAPHS_BY_MEDIA_TYPE = {
    "text/turtle": "turtle",
    "application/turtle": "turtle",
    "application/x-turtle": "turtle",
    "application/n-triples": "ntriples",
    "text/plain": "ntriples",
    "application/rdf+xml": "rdfxml",
    "application/xml": "rdfxml",
    "text/xml": "rdfxml",
    "application/ld+json": "jsonld",
    "application/json": "jsonld",
}


def _ranges(accept: str | None) -> list[tuple[str, float]]:
    """The media ranges of an Accept header, best first (ties keep their order); none means anything."""
    if not accept or not accept.strip():
        return [("*/*", 1.0)]
    ranges = []
    for index, part in enumerate(accept.split(",")):
        fields = [f.strip() for f in part.split(";")]
        media = fields[0].lower()
        if not media:
            continue
        q = 1.0
        for parameter in fields[1:]:
            name, _, value = parameter.partition("=")
            if name.strip().lower() == "q":
                try:
                    q = float(value)
                except ValueError:
                    q = 0.0
        ranges.append((media, q, index))
    ranges.sort(key=lambda r: (-r[1], r[2]))
    return [(media, q) for media, q, _ in ranges]


def _choose(accept: str | None, offers: dict[str, str], allowed: tuple[str, ...] | None = None) -> str | None:
    """The format name of the best offer the header accepts (the first offer for a wildcard), or None."""
    candidates = {media: name for media, name in offers.items() if allowed is None or name in allowed}
    for media, q in _ranges(accept):
        if q <= 0:
            continue
        if media == "*/*":
            return next(iter(candidates.values()), None)
        if media.endswith("/*"):
            prefix = media[:-1]
            for offered, name in candidates.items():
                if offered.startswith(prefix):
                    return name
            continue
        if media in candidates:
            return candidates[media]
    return None


def results_format(accept: str | None, *, boolean: bool = False) -> str | None:
    """The results format (json, xml, csv, tsv) for SELECT, or (json, xml) for ASK; None: 406."""
    return _choose(accept, RESULTS_BY_MEDIA_TYPE, BOOLEAN_FORMATS if boolean else None)


def graph_format(accept: str | None) -> str | None:
    """The RDF format (turtle, ntriples, rdfxml, jsonld) for CONSTRUCT and DESCRIBE; None: 406."""
    return _choose(accept, GRAPHS_BY_MEDIA_TYPE)


def accepts_html(accept: str | None) -> bool:
    """Whether a browser asks for a page: text/html is accepted and preferred to every RDF format."""
    best = _choose(accept, {"text/html": "html", **{m: "rdf" for m in GRAPHS_BY_MEDIA_TYPE}})
    return best == "html" and bool(accept) and "text/html" in accept.lower()


@dataclass(frozen=True)
class Negotiated:
    results: str
    graph: str


def negotiate(accept: str | None, form: str | None) -> Negotiated | None:
    """Formats for a query of `form` (SELECT, ASK, CONSTRUCT, DESCRIBE, or None when unknown); None: 406."""
    if form in ("CONSTRUCT", "DESCRIBE"):
        graph = graph_format(accept)
        return None if graph is None else Negotiated("json", graph)
    results = results_format(accept, boolean=form == "ASK")
    if results is None:
        return None
    return Negotiated(results, "turtle")


def media_types(kind: str) -> list[str]:
    """The media types answers of a kind ("solutions", "boolean", "graph") can have, for a 406's message."""
    if kind == "graph":
        return [f.media_type for f in GRAPH_FORMATS.values()]
    names = BOOLEAN_FORMATS if kind == "boolean" else tuple(RESULT_FORMATS)
    return [RESULT_FORMATS[n].media_type for n in names]
