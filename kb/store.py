"""The knowledge base: one pyoxigraph store (on disk, or in memory for tests), its writer and its reads.

One process owns a store directory (RocksDB takes a lock); all writes go through `KnowledgeBase.writer`;
reads run on any thread, since pyoxigraph releases the GIL while it evaluates a query.
"""

from __future__ import annotations

import hashlib
import logging
from collections.abc import Callable, Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any

from pyoxigraph import (
    Literal,
    NamedNode,
    QueryBoolean,
    Quad,
    QuerySolutions,
    QueryTriples,
    RdfFormat,
    Store,
    Variable,
    serialize,
)

from kb import vocabulary
from kb.compaction import QuietCompaction
from kb.errors import QuerySyntaxError, StoreUnavailable
from kb.queryfiles import load_query
from kb.revisions import Revisions
from kb.vocabulary import ONTOLOGY_IRI, SUBCLASSES_IRI, VM
from kb.writer import Writer
from ontologies import TBOX_FILES, ontology_file

log = logging.getLogger(__name__)

Term = NamedNode | Literal
_SOURCE_HASH = NamedNode(VM + "sourceSha256")


class KnowledgeBase:
    """A vimantic store: the T-box in its own graph, one named graph per map, a single writer.

    >>> kb = KnowledgeBase.open(None)          # in memory
    >>> kb.ask("ASK { GRAPH ?g { ?c a <http://www.w3.org/2002/07/owl#Class> } }")
    True
    >>> kb.close()
    """

    def __init__(self, store: Store, path: Path | None, remote_url: str | None = None) -> None:
        self.store = store
        self.path = path
        self.remote_url = remote_url
        """The query endpoint of a remote store (`KnowledgeBase.remote`), None for an embedded one."""
        self.revisions = Revisions() if remote_url is None else None
        """The writer's change clock (`kb.revisions`), for readers that keep what they read; None for a remote store,
        which others may write."""
        self.writer = Writer(store, revisions=self.revisions)
        self.compaction = None if path is None else QuietCompaction(store, lambda: self.writer.bulk_loaded, lambda: self.writer.commits)
        """Compacts an on-disk store once writes pause after large bulk loads (`kb.compaction`)."""
        self._closed = False

    @property
    def cache_dir(self) -> Path | None:
        """A directory beside an on-disk store for what can be computed again from it (the T-box's closure), so that
        the next process need not; None for an in-memory or remote store."""
        return None if self.path is None else cache_dir_of(self.path)

    @classmethod
    def open(cls, path: Path | str | None) -> KnowledgeBase:
        """Open (or create) the store at `path`, or an in-memory store when `path` is None.

        Raises:
            StoreUnavailable: the directory is locked by another process or cannot be created.
        """
        if path is None:
            store = Store()
        else:
            path = Path(path)
            try:
                path.mkdir(parents=True, exist_ok=True)
                store = Store(str(path))
            except OSError as error:
                if "lock" in str(error).lower():
                    raise StoreUnavailable(
                        f"the store at {path} is in use by another process (a running `vimantic serve`?); "
                        "stop it, or talk to it with --server URL"
                    ) from error
                raise StoreUnavailable(f"cannot open the store at {path}: {error}") from error
        _load_tbox(store)
        return cls(store, path)

    @classmethod
    def remote(cls, url: str, *, update_url: str | None = None, graph_store_url: str | None = None, timeout: float = 60.0) -> KnowledgeBase:
        """Keep the maps in a remote SPARQL 1.1 store (see `kb.remote`) instead of an embedded one.

        `url` is an Oxigraph server's base URL (its /query, /update and /store endpoints), or, with
        `update_url`, any store's query endpoint.

        Raises:
            StoreUnavailable: the store cannot be reached or refuses the T-box.
        """
        from kb.remote import RemoteStore

        if update_url is None:
            remote = RemoteStore.oxigraph(url, timeout=timeout)
        else:
            remote = RemoteStore(url, update_url, graph_store_url, timeout=timeout)
        try:
            _load_tbox(remote)  # type: ignore[arg-type]
        except SyntaxError as error:
            remote.close()
            raise StoreUnavailable(f"the remote store at {url} refused the T-box: {error}") from error
        except StoreUnavailable:
            remote.close()
            raise
        return cls(remote, None, remote.query_url)  # type: ignore[arg-type]

    # ------------------------------------------------------------------ reads
    def query(
        self,
        sparql: str,
        bindings: Mapping[str, Term] | None = None,
        *,
        union: bool = True,
        default_graph: list[NamedNode] | None = None,
    ) -> QuerySolutions | QueryBoolean | QueryTriples:
        """Run a SPARQL query with `bindings` substituted for its variables (never formatted into it).

        The default graph is the union of all graphs unless `default_graph` names the graphs to use.

        Raises:
            QuerySyntaxError: the parser's message, when the query is not valid SPARQL 1.1.
        """
        substitutions = {Variable(name): term for name, term in (bindings or {}).items()}
        try:
            if default_graph is not None:
                return self.store.query(sparql, default_graph=default_graph, substitutions=substitutions)
            return self.store.query(sparql, use_default_graph_as_union=union, substitutions=substitutions)
        except SyntaxError as error:
            raise QuerySyntaxError(str(error)) from error

    def select(self, sparql: str, bindings: Mapping[str, Term] | None = None, **options: Any) -> list[dict[str, Any]]:
        """Run a SELECT and return its rows as dicts of Python values (IRIs as str, literals converted)."""
        solutions = self.query(sparql, bindings, **options)
        if not isinstance(solutions, QuerySolutions):
            raise QuerySyntaxError("expected a SELECT query")
        names = [v.value for v in solutions.variables]
        # A solution iterates over its values in the order of `variables` (unbound ones as None).
        return [dict(zip(names, map(python_value, row), strict=True)) for row in solutions]

    def select_named(self, package: str, name: str, bindings: Mapping[str, Term] | None = None) -> list[dict[str, Any]]:
        """Run the packaged query `<package>/sparql/<name>.rq`."""
        return self.select(load_query(package, name), bindings)

    def ask(self, sparql: str, bindings: Mapping[str, Term] | None = None) -> bool:
        return bool(self.query(sparql, bindings))

    def graph_names(self) -> list[str]:
        return sorted(g.value for g in self.store.named_graphs() if isinstance(g, NamedNode))

    # ------------------------------------------------------------------ lifecycle
    def close(self) -> None:
        """Commit queued writes, flush to disk and release the directory."""
        if self._closed:
            return
        self._closed = True
        if self.compaction is not None:
            self.compaction.close()
        self.writer.close()
        if self.path is not None:
            self.store.flush()
        if self.remote_url is not None:
            self.store.close()  # type: ignore[attr-defined]
        del self.store


def python_value(term: Any) -> Any:
    """A query result term as a Python value: IRIs as str, numbers as int/float, others as their lexical form."""
    if term is None:
        return None
    if isinstance(term, NamedNode):
        return term.value
    if isinstance(term, Literal):
        convert = _converter(term.datatype.value)
        return term.value if convert is None else convert(term.value)
    return str(term)


def cache_dir_of(store_path: Path) -> Path:
    """`KnowledgeBase.cache_dir` of the store at `store_path`: its sibling `<name>.cache`."""
    return store_path.parent / f"{store_path.name}.cache"


def _boolean(text: str) -> bool:
    return text in ("true", "1")


@lru_cache(maxsize=256)
def _converter(datatype: str) -> Callable[[str], Any] | None:
    """How a literal of `datatype` becomes a Python value (None: its lexical form); by datatype, once each."""
    if datatype.endswith(("#double", "#float", "#decimal")):
        return float
    if datatype.endswith(("#integer", "#int", "#long", "#nonNegativeInteger")):
        return int
    if datatype.endswith("#boolean"):
        return _boolean
    return None


_TBOX_LAYOUT = b"ontology+subclasses v1"
"""Part of the T-box digest: a change in what `_load_tbox` writes reloads stores made before it."""


def _write_subclasses(store: Store, tbox: NamedNode) -> None:
    """Fill `SUBCLASSES_IRI` with the reflexive, transitive closure of `rdfs:subClassOf` between the T-box's named
    classes (what RDFS entails: rdfs10, rdfs11)."""
    sub_class_of = NamedNode(vocabulary.SUBCLASS_OF)
    parents: dict[NamedNode, set[NamedNode]] = {}
    for quad in store.quads_for_pattern(None, sub_class_of, None, tbox):
        if isinstance(quad.subject, NamedNode) and isinstance(quad.object, NamedNode):
            parents.setdefault(quad.subject, set()).add(quad.object)
            parents.setdefault(quad.object, set())
    for quad in store.quads_for_pattern(None, NamedNode(vocabulary.TYPE), NamedNode(vocabulary.OWL + "Class"), tbox):
        if isinstance(quad.subject, NamedNode):
            parents.setdefault(quad.subject, set())
    ancestors: dict[NamedNode, set[NamedNode]] = {}

    def above(cls: NamedNode, path: frozenset[NamedNode]) -> set[NamedNode]:
        if cls not in ancestors:
            found = {cls}
            for parent in parents[cls]:
                if parent not in path:  # a cycle (equivalent classes) ends here
                    found |= above(parent, path | {parent})
            ancestors[cls] = found
        return ancestors[cls]

    graph = NamedNode(SUBCLASSES_IRI)
    store.update(f"DROP SILENT GRAPH <{SUBCLASSES_IRI}>")
    quads = [Quad(cls, sub_class_of, ancestor, graph) for cls in sorted(parents, key=str) for ancestor in sorted(above(cls, frozenset({cls})), key=str)]
    store.load(serialize(quads, format=RdfFormat.N_QUADS), format=RdfFormat.N_QUADS)


def _load_tbox(store: Store) -> None:
    """Load the packaged T-box files into the ontology graph, replacing them when a packaged file changed."""
    sources = [ontology_file(name).read_bytes() for name in TBOX_FILES]
    digest = hashlib.sha256(b"\0".join([_TBOX_LAYOUT, *sources])).hexdigest()
    graph = NamedNode(ONTOLOGY_IRI)
    current = list(store.quads_for_pattern(graph, _SOURCE_HASH, None, graph))
    if current and current[0].object.value == digest:
        return
    log.info("loading the vimantic T-box into <%s>", ONTOLOGY_IRI)
    store.update(f"DROP SILENT GRAPH <{ONTOLOGY_IRI}>")
    for data in sources:
        store.load(data, format=RdfFormat.TURTLE, to_graph=graph)
    _write_subclasses(store, graph)
    # Written last: a crash half-way leaves no hash, and the next open loads the T-box again.
    store.add(Quad(graph, _SOURCE_HASH, Literal(digest), graph))
