"""Triples as the reasoner holds them: three N-Triples terms, exactly as Oxigraph serialises them.

Oxigraph stores literal values, not their lexical forms ("1.0"^^xsd:double comes back as "1"^^xsd:double), so every
statement the reasoner compares with the store goes through pyoxigraph once: terms read from the store already are
in that form, and statements built elsewhere (ingest change sets, the room model's results) are parsed and
re-serialised by `canonical`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Iterator

import rdflib
from pyoxigraph import BlankNode, Literal, NamedNode, Quad, RdfFormat, Store, Triple, parse

from kb import vocabulary as v

Triple3 = tuple[str, str, str]
"""(subject, predicate, object) as N-Triples terms: "<iri>", "_:id" or a literal."""

TYPE = f"<{v.TYPE}>"


def term(node: NamedNode | BlankNode | Literal) -> str:
    """The N-Triples form of a pyoxigraph term."""
    return str(node)


def is_literal(text: str) -> bool:
    return text.startswith('"')


def line(t: Triple3) -> str:
    """One N-Triples statement."""
    return f"{t[0]} {t[1]} {t[2]} ."


def from_pyoxigraph(triples: Iterable[Triple | Quad]) -> Iterator[Triple3]:
    for t in triples:
        yield str(t.subject), str(t.predicate), str(t.object)


_C1 = re.compile("[\x7f-\x9f]")
_DOUBLE_SUFFIX = f'"^^<{v.XSD_DOUBLE}>'
_INTEGER_SUFFIX = f'"^^<{v.XSD_INTEGER}>'
_BOOLEANS = {f'"true"^^<{v.XSD_BOOLEAN}>', f'"false"^^<{v.XSD_BOOLEAN}>'}
_DATETIME = re.compile(
    rf'"([1-9][0-9]{{3}}-[0-9]{{2}}-[0-9]{{2}}T[0-9]{{2}}:[0-9]{{2}}:[0-9]{{2}})(?:\.([0-9]+))?Z"\^\^<{re.escape(v.XSD_DATETIME)}>'
)


def _canonical_form(o: str) -> str | None:
    """How Oxigraph serialises an object term that `kb.ntriples` wrote, when that is known without parsing it (else
    None): an IRI or a boolean as it is; a plain string whose only escapes are \\" and \\\\ (pyoxigraph wrote it); an
    integer without leading zeros; a double as Python's repr writes it in plain notation (Rust and Python print the same
    shortest round-trip digits, except that Rust drops a trailing ".0", and at an exact tie between two shortest forms,
    where Python rounds half to even and Rust up: 562949953421312.25 is "….2" in Python, "….3" in Oxigraph; ties are left
    to the parser); a UTC dateTime without trailing zeros in its fraction of a second."""
    first = o[0]
    if first == "<":
        return o
    if first != '"':
        return None  # a blank node: Oxigraph gives it a fresh label
    if o[-1] == '"':
        body = o[1:-1]
        if "\\" in body:
            body = body.replace("\\\\", "").replace('\\"', "")
            if "\\" in body:
                return None
        if '"' in body or not body.isprintable() or not (body.isascii() or _C1.search(body) is None):
            return None
        return o
    if o in _BOOLEANS:
        return o
    if o.endswith(_DOUBLE_SUFFIX):
        lexical = o[1 : -len(_DOUBLE_SUFFIX)]
        if "." not in lexical or "e" in lexical or "n" in lexical or repr(float(lexical)) != lexical or _tie(lexical):
            return None
        return f'"{lexical[:-2]}{_DOUBLE_SUFFIX}' if lexical.endswith(".0") else o
    if o.endswith(_INTEGER_SUFFIX):
        lexical = o[1 : -len(_INTEGER_SUFFIX)]
        digits = lexical[1:] if lexical[:1] == "-" else lexical
        return o if digits.isascii() and digits.isdigit() and (digits[0] != "0" or lexical == "0") else None
    stamp = _DATETIME.fullmatch(o)
    if stamp is not None:
        fraction = (stamp[2] or "").rstrip("0")
        return f'"{stamp[1]}{"." + fraction if fraction else ""}Z"^^<{v.XSD_DATETIME}>'
    return None


def _tie(lexical: str) -> bool:
    """Whether the double `lexical` (Python's repr, plain notation) lies exactly halfway between two shortest decimal
    forms: its exact binary value then has one more fractional decimal digit (a 5) than the repr shows."""
    value = abs(float(lexical))
    if value == 0.0:
        return False
    mantissa, exponent = math.frexp(value)
    bits = int(mantissa * (1 << 53))
    fractional_bits = 53 - exponent - ((bits & -bits).bit_length() - 1)  # 2**-b has b fractional decimal digits
    return fractional_bits == len(lexical) - lexical.index(".")  # the repr's fractional digits + 1


def canonical(lines: Iterable[str]) -> list[Triple3]:
    """Parse N-Triples lines written by `kb.ntriples` and return their triples in Oxigraph's serialisation (each
    once).

    Statements whose object's canonical form is known (`_canonical_form`: most of what ingest writes) are split as
    they are: subjects and predicates are IRIs that `kb.ntriples.iri` checked, with no spaces. The others go through
    a scratch store once, because Oxigraph canonicalises values when it stores them.

    >>> canonical(['<http://a> <http://p> "1.0"^^<http://www.w3.org/2001/XMLSchema#double> .'])
    [('<http://a>', '<http://p>', '"1"^^<http://www.w3.org/2001/XMLSchema#double>')]
    >>> canonical(['<http://a> <http://p> <http://b> .', '<http://a> <http://p> "0.25"^^<http://www.w3.org/2001/XMLSchema#double> .'])
    [('<http://a>', '<http://p>', '<http://b>'), ('<http://a>', '<http://p>', '"0.25"^^<http://www.w3.org/2001/XMLSchema#double>')]
    """
    found: dict[Triple3, None] = {}
    rest: list[str] = []
    for text in lines:
        t = _split(text)
        if t is None:
            rest.append(text)
        else:
            found[t] = None
    if rest:
        scratch = Store()
        scratch.load("\n".join(rest), format=RdfFormat.N_TRIPLES)
        found.update(dict.fromkeys(from_pyoxigraph(scratch)))
    return list(found)


def canonical_each(lines: Iterable[str]) -> dict[str, Triple3]:
    """Each line's triple in Oxigraph's serialisation (as `canonical`, but by line: lines whose object has no known
    canonical form go through a scratch store one by one, which the service's own writes seldom need).

    >>> canonical_each(['<http://a> <http://p> "1.0"^^<http://www.w3.org/2001/XMLSchema#double> .'])
    {'<http://a> <http://p> "1.0"^^<http://www.w3.org/2001/XMLSchema#double> .': ('<http://a>', '<http://p>', '"1"^^<http://www.w3.org/2001/XMLSchema#double>')}
    """
    return {text: _split(text) or canonical([text])[0] for text in lines}


def _split(text: str) -> Triple3 | None:
    """The triple of a line whose object's canonical form is known (`_canonical_form`), split as it is; else None."""
    s, p, o = text[:-2].split(" ", 2)
    form = _canonical_form(o) if s[0] == "<" else None
    return None if form is None else (s, p, form)


def graph_triples(store: Store, graph: str) -> list[Triple3]:
    """Every statement of a named graph, as N-Triples terms."""
    return parse_dump(graph_dump(store, graph))


def graph_dump(store: Store, graph: str) -> bytes:
    """A named graph as Oxigraph writes it in N-Triples (see `parse_dump`)."""
    return store.dump(format=RdfFormat.N_TRIPLES, from_graph=NamedNode(graph)) or b""


def parse_dump(data: bytes) -> list[Triple3]:
    """The triples of an N-Triples document written by Oxigraph (one statement a line, single spaces)."""
    triples: list[Triple3] = []
    append = triples.append
    for text in data.decode("utf-8").splitlines():
        if text:
            s, p, o = text[:-2].split(" ", 2)
            append((s, p, o))
    return triples


# ------------------------------------------------------------------------------------------- rdflib bridge
def to_rdflib(text: str) -> rdflib.term.Node:
    """An rdflib term from its N-Triples form (blank nodes keep their labels)."""
    if text.startswith("<"):
        return rdflib.URIRef(text[1:-1])
    if text.startswith("_:"):
        return rdflib.BNode(text[2:])
    parsed = next(parse(f"<urn:x:s> <urn:x:p> {text} .", format=RdfFormat.N_TRIPLES)).object
    assert isinstance(parsed, Literal)
    if parsed.language:
        return rdflib.Literal(parsed.value, lang=parsed.language)
    return rdflib.Literal(parsed.value, datatype=rdflib.URIRef(parsed.datatype.value))


def from_rdflib(node: rdflib.term.Node) -> str:
    """The N-Triples form, in Oxigraph's serialisation, of an rdflib term."""
    if isinstance(node, rdflib.URIRef):
        return str(NamedNode(str(node)))
    if isinstance(node, rdflib.BNode):
        return f"_:{node}"
    assert isinstance(node, rdflib.Literal)
    if node.language:
        literal = Literal(str(node), language=node.language)
    else:
        literal = Literal(str(node), datatype=NamedNode(str(node.datatype or v.XSD_STRING)))
    scratch = Store()
    scratch.add(Quad(NamedNode("urn:x:s"), NamedNode("urn:x:p"), literal))
    return str(next(iter(scratch)).object)


def rdflib_graph(triples: Iterable[Triple3]) -> rdflib.Graph:
    """An rdflib graph holding `triples` (literals converted once each)."""
    graph = rdflib.Graph()
    cache: dict[str, rdflib.term.Node] = {}

    def node(text: str) -> rdflib.term.Node:
        found = cache.get(text)
        if found is None:
            found = cache[text] = to_rdflib(text)
        return found

    for s, p, o in triples:
        graph.add((node(s), node(p), node(o)))  # type: ignore[arg-type]
    return graph
