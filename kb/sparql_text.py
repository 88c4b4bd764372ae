"""A small lexer for SPARQL 1.1 text: what kind of request it is, what it may not do, and bound terms.

It does not parse SPARQL (the store's parser does that, and its message is the one clients see); it only
splits the text into the tokens of the SPARQL 1.1 grammar's terminals (§19.8: strings, IRIREFs, variables,
names, comments), which is enough to
- tell a query's form (SELECT, ASK, CONSTRUCT, DESCRIBE) before it runs, to negotiate the answer's format;
- refuse `SERVICE` and `LOAD`, with which a client would make the service fetch URLs of its choosing;
- substitute bound terms for variables in the text sent to a remote store that has no `substitutions=`
  (see `substitute`).
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass

from pyoxigraph import Literal, NamedNode

from kb.errors import InvalidInput

_TOKEN = re.compile(
    r"""
      (?P<space>\s+)
    | (?P<comment>\#[^\n\r]*)
    | (?P<string>\"\"\"(?:[^"\\]|\\.|"(?!""))*\"\"\"|'''(?:[^'\\]|\\.|'(?!''))*'''|"(?:[^"\\\n\r]|\\.)*"|'(?:[^'\\\n\r]|\\.)*')
    | (?P<iri><[^<>"{}|^`\\\x00-\x20]*>)
    | (?P<var>[?$][\w\u00B7\u0300-\u036F\u203F\u2040]+)
    | (?P<bnode>_:[\w\-.]*)
    | (?P<name>(?:[^\W\d][\w\-.]*)?:(?:[\w\-.:%]|\\.)*|[^\W\d_][\w]*)
    | (?P<other>.)
    """,
    re.VERBOSE | re.DOTALL,
)
_UCHAR = re.compile(r"\\u([0-9A-Fa-f]{4})|\\U([0-9A-Fa-f]{8})")

QUERY_FORMS = frozenset({"SELECT", "ASK", "CONSTRUCT", "DESCRIBE"})
UPDATE_WORDS = frozenset({"INSERT", "DELETE", "LOAD", "CLEAR", "CREATE", "DROP", "COPY", "MOVE", "ADD", "WITH"})
FORBIDDEN = {
    "SERVICE": "federated queries (SERVICE) are disabled: this service fetches no URL on a client's behalf",
    "LOAD": "LOAD is disabled: this service fetches no URL on a client's behalf; send the data to /store instead",
}


@dataclass(frozen=True)
class Token:
    kind: str
    text: str

    @property
    def word(self) -> str | None:
        """The upper-cased keyword, for a name without a colon (SELECT, a, GRAPH, ...), else None."""
        return self.text.upper() if self.kind == "name" and ":" not in self.text else None


def tokens(text: str) -> Iterator[Token]:
    """The tokens of `text`, whitespace and comments included, so that joining them gives `text` back."""
    for match in _TOKEN.finditer(text):
        kind = match.lastgroup
        assert kind is not None
        yield Token(kind, match.group())


def _unescaped(text: str) -> str:
    # Codepoint escapes may stand for keyword letters in stores that expand them before parsing (SPARQL 1.1 §19.2).
    return _UCHAR.sub(lambda m: chr(int(m.group(1) or m.group(2), 16)), text)


def query_form(text: str) -> str | None:
    """SELECT, ASK, CONSTRUCT or DESCRIBE: the form of the query `text`, or None when it has none of them.

    >>> query_form("PREFIX ex: <http://example.org/select#> ASK { ?s ex:select ?o }")
    'ASK'
    """
    for token in tokens(text):
        if token.word in QUERY_FORMS:
            return token.word
    return None


def names_dataset(text: str) -> bool:
    """Whether the query `text` names its own dataset with FROM or FROM NAMED (SPARQL 1.1 Query §13.2).

    >>> names_dataset("SELECT * FROM <http://example.org/g> WHERE { ?s ?p ?o }"), names_dataset("SELECT * { ?s ?p 'FROM' }")
    (True, False)
    """
    return any(token.word == "FROM" for token in tokens(text))


def is_update(text: str) -> bool:
    """Whether `text` looks like a SPARQL Update request rather than a query (its first keyword decides)."""
    for token in tokens(text):
        word = token.word
        if word in QUERY_FORMS:
            return False
        if word in UPDATE_WORDS:
            return True
    return False


def refuse_forbidden(text: str) -> None:
    """Raise InvalidInput when `text` uses SERVICE or LOAD (as keywords, not inside strings, IRIs or names).

    >>> refuse_forbidden('SELECT * WHERE { ?s ?p "SERVICE" }')
    >>> refuse_forbidden('SELECT * WHERE { service <http://example.org/sparql> { ?s ?p ?o } }')
    Traceback (most recent call last):
    ...
    kb.errors.InvalidInput: federated queries (SERVICE) are disabled: this service fetches no URL on a client's behalf
    """
    for token in tokens(_unescaped(text)):
        word = token.word
        if word in FORBIDDEN:
            raise InvalidInput(FORBIDDEN[word])


def term_text(term: NamedNode | Literal) -> str:
    """A bound term in SPARQL syntax, written by pyoxigraph (IRIs validated, strings escaped)."""
    if not isinstance(term, (NamedNode, Literal)):
        raise InvalidInput(f"only IRIs and literals can be bound into a query sent to a remote store, got {term!r}")
    return str(term)


_END_OF_MODIFIER = frozenset({"LIMIT", "OFFSET", "HAVING", "VALUES", "ORDER", "GROUP", "SELECT", "WHERE"})


def substitute(text: str, bindings: Mapping[str, NamedNode | Literal]) -> str:
    """The query `text` with each bound variable replaced by its term, for stores without `substitutions=`.

    This approximates RDF-dev SEP-0007 (what pyoxigraph's `substitutions=` implements) for the queries of
    this project: a bound variable keeps its name in the results because, in a SELECT clause, `?v` becomes
    `(term AS ?v)`; in GROUP BY and ORDER BY it becomes `(term)`; elsewhere the term itself. The terms are
    typed RDF terms serialised by pyoxigraph, never client text. Limits (each refused with InvalidInput
    where it can be seen): a bound variable may not be the target of `AS` or appear in `VALUES`; with
    `SELECT *` it is no longer in the results; and unlike SEP-0007 it is replaced inside sub-SELECTs too
    (which then no longer project it), so a query must not reuse a bound variable's name for another
    value inside a sub-SELECT.

    >>> substitute("SELECT ?g ?s WHERE { GRAPH ?g { ?s ?p ?o } } GROUP BY ?g", {"g": NamedNode("http://example.org/g")})
    'SELECT (<http://example.org/g> AS ?g) ?s WHERE { GRAPH <http://example.org/g> { ?s ?p ?o } } GROUP BY (<http://example.org/g>)'
    """
    if not bindings:
        return text
    values = {name: term_text(term) for name, term in bindings.items()}
    out: list[str] = []
    clause = None  # "select" in a SELECT clause, "modifier" in GROUP BY / ORDER BY, "values" in a VALUES header
    top = True  # whether the SELECT clause being read is the query's own (not a sub-SELECT)
    depth = parens = items = 0
    previous: Token | None = None
    for token in tokens(text):
        word = token.word
        if word == "SELECT":
            clause, top, parens, items = "select", depth == 0, 0, 0
        elif clause == "select" and (word in ("WHERE", "FROM") or token.text == "{"):
            if items == 0:
                raise InvalidInput("a sub-SELECT must project at least one variable that is not bound")
            clause = None
        elif word == "BY" and previous is not None and previous.word in ("GROUP", "ORDER"):
            clause, parens = "modifier", 0
        elif clause == "modifier" and (word in _END_OF_MODIFIER or token.text in ("{", "}")):
            clause = None
        if word == "VALUES":
            clause = "values"
        elif clause == "values" and token.text == "{":
            clause = None
        if token.kind == "other":
            if token.text == "(":
                if clause == "select" and parens == 0:
                    items += 1
                parens += 1
            elif token.text == ")":
                parens -= 1
            elif token.text == "{":
                depth += 1
            elif token.text == "}":
                depth -= 1
            elif token.text == "*" and clause == "select":
                items += 1
        if token.kind == "var" and token.text[1:] in values:
            name = token.text[1:]
            if clause == "values" or (previous is not None and previous.word == "AS"):
                raise InvalidInput(f"?{name} is bound, so it cannot be assigned with AS or listed in VALUES")
            value = values[name]
            if clause == "select" and parens == 0:
                if top:
                    # The query's own projection keeps the name, so that results carry the bound value.
                    out.append(f"({value} AS ?{name})")
                    items += 1
                # A sub-SELECT drops it: the term replaces it everywhere, and projecting it would clash with
                # the enclosing query's `(term AS ?name)`.
            elif clause == "modifier" and parens == 0:
                out.append(f"({value})")
            else:
                out.append(value)
        else:
            if token.kind == "var" and clause == "select" and parens == 0:
                items += 1
            out.append(token.text)
        if token.kind not in ("space", "comment"):
            previous = token
    return "".join(out)
