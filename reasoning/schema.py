"""Rule tables compiled from a closed T-box: what each OWL 2 RL rule family needs to know, indexed both ways.

The closure (owlrl's, see `reasoning.tbox`) already holds the schema consequences (scm-* rules: subclass and
subproperty transitivity, equivalences, domain and range propagation, intersection and union bounds), so each
A-box rule reduces to a table lookup. The families covered, by their names in OWL 2 Profiles §4.3:
cax-sco/cax-eqc (types through subclasses), prp-dom/prp-rng, prp-spo1/prp-eqp (subproperties), prp-inv,
prp-symp, prp-trp, prp-spo2 (property chains), cls-svf1/2, cls-int1 (cls-int2 and cls-uni are subclass
bounds), cls-hv1/2 and cls-avf. Equality (eq-*, prp-fp, prp-ifp, cls-maxc2, prp-key) is not derived: a map's
IRIs are minted unique, and a functional property with two values is reported by `reasoning.consistency`.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass, field

from kb import vocabulary as v
from reasoning.terms import TYPE, Triple3

_R, _RS, _O = f"<{v.RDF}", f"<{v.RDFS}", f"<{v.OWL}"
SUB_CLASS_OF = _RS + "subClassOf>"
SUB_PROPERTY_OF = _RS + "subPropertyOf>"
DOMAIN, RANGE = _RS + "domain>", _RS + "range>"
FIRST, REST, NIL = _R + "first>", _R + "rest>", _R + "nil>"
THING, NOTHING = _O + "Thing>", _O + "Nothing>"
INVERSE_OF = _O + "inverseOf>"
ON_PROPERTY = _O + "onProperty>"
SOME_VALUES_FROM, ALL_VALUES_FROM, HAS_VALUE = _O + "someValuesFrom>", _O + "allValuesFrom>", _O + "hasValue>"
INTERSECTION_OF = _O + "intersectionOf>"
PROPERTY_CHAIN = _O + "propertyChainAxiom>"
DISJOINT_WITH, ALL_DISJOINT, MEMBERS = _O + "disjointWith>", _O + "AllDisjointClasses>", _O + "members>"
COMPLEMENT_OF = _O + "complementOf>"
PROPERTY_DISJOINT_WITH = _O + "propertyDisjointWith>"
SYMMETRIC, TRANSITIVE = _O + "SymmetricProperty>", _O + "TransitiveProperty>"
FUNCTIONAL, INVERSE_FUNCTIONAL = _O + "FunctionalProperty>", _O + "InverseFunctionalProperty>"
IRREFLEXIVE, ASYMMETRIC = _O + "IrreflexiveProperty>", _O + "AsymmetricProperty>"
DATATYPE_PROPERTY = _O + "DatatypeProperty>"
UNSUPPORTED = {
    _O + "maxCardinality>": "cls-maxc2 (owl:maxCardinality 1 derives owl:sameAs)",
    _O + "maxQualifiedCardinality>": "cls-maxqc3/4 (owl:maxQualifiedCardinality 1 derives owl:sameAs)",
    _O + "hasKey>": "prp-key (owl:hasKey derives owl:sameAs)",
}


class UnsupportedOntology(ValueError):
    """The ontology uses a construct whose A-box consequences the compiled rules do not derive."""


def _index(pairs: Iterable[tuple[str, str]]) -> dict[str, frozenset[str]]:
    found: dict[str, set[str]] = defaultdict(set)
    for key, value in pairs:
        found[key].add(value)
    return {k: frozenset(vs) for k, vs in found.items()}


@dataclass(frozen=True)
class Schema:
    """The rule tables of one closed T-box (all terms in N-Triples form)."""

    sup: dict[str, frozenset[str]]
    sub: dict[str, frozenset[str]]
    domain: dict[str, frozenset[str]]
    range: dict[str, frozenset[str]]
    domain_of: dict[str, frozenset[str]]
    range_of: dict[str, frozenset[str]]
    sup_property: dict[str, frozenset[str]]
    sub_property: dict[str, frozenset[str]]
    inverse: dict[str, frozenset[str]]
    symmetric: frozenset[str]
    transitive: frozenset[str]
    chains: tuple[tuple[str, tuple[str, ...]], ...]
    svf: tuple[tuple[str, str, str], ...]
    """(restriction, property, filler); the filler is owl:Thing for cls-svf2."""
    avf: tuple[tuple[str, str, str], ...]
    hv: tuple[tuple[str, str, str], ...]
    intersections: dict[str, tuple[str, ...]]
    disjoint: tuple[tuple[str, str], ...]
    complement: tuple[tuple[str, str], ...]
    property_disjoint: tuple[tuple[str, str], ...]
    irreflexive: frozenset[str]
    asymmetric: frozenset[str]
    functional: frozenset[str]
    inverse_functional: frozenset[str]
    datatype_properties: frozenset[str]
    # Derived indexes
    svf_by_property: dict[str, tuple[tuple[str, str], ...]] = field(default_factory=dict)
    svf_by_filler: dict[str, tuple[tuple[str, str], ...]] = field(default_factory=dict)
    svf_by_restriction: dict[str, tuple[tuple[str, str], ...]] = field(default_factory=dict)
    avf_by_property: dict[str, tuple[tuple[str, str], ...]] = field(default_factory=dict)
    avf_by_restriction: dict[str, tuple[tuple[str, str], ...]] = field(default_factory=dict)
    avf_by_filler: dict[str, tuple[tuple[str, str], ...]] = field(default_factory=dict)
    hv_by_property: dict[str, tuple[tuple[str, str], ...]] = field(default_factory=dict)
    hv_by_restriction: dict[str, tuple[tuple[str, str], ...]] = field(default_factory=dict)
    intersections_with: dict[str, tuple[str, ...]] = field(default_factory=dict)
    chain_steps: dict[str, tuple[tuple[int, int], ...]] = field(default_factory=dict)
    """For a property, the (chain index, position) pairs where it occurs in a chain."""
    chains_into: dict[str, tuple[int, ...]] = field(default_factory=dict)

    @property
    def literal_subject_predicates(self) -> frozenset[str]:
        """Properties whose statements with a literal subject can still lead to a statement without one.

        owlrl derives `"1.5" vm:q ?x` from `?x vm:p "1.5"` when vm:q is vm:p's inverse; such a statement reaches the
        inferred graph only through a range, an inverse, a chain or transitivity. For every other property the
        reasoner drops statements with literal subjects as soon as they are derived (they are never output).
        """
        relevant = set(self.range) | set(self.inverse) | set(self.symmetric) | set(self.transitive) | set(self.chain_steps)
        changed = True
        while changed:
            more = {p for p, qs in self.sup_property.items() if qs & relevant} - relevant
            changed = bool(more)
            relevant |= more
        return frozenset(relevant)

    @property
    def literal_subject_classes(self) -> frozenset[str]:
        """Classes whose literal members can still lead to a statement without a literal subject (cls-svf1 fillers)."""
        relevant = set(self.svf_by_filler)
        return frozenset(c for c in set(self.sup) | relevant if c in relevant or self.sup.get(c, frozenset()) & relevant)

    @property
    def property_rules_on_type(self) -> bool:
        """Whether rdf:type itself has a domain, range, superproperty or inverse (unusual, but followed)."""
        return any(TYPE in table for table in (self.domain, self.range, self.sup_property, self.inverse)) or TYPE in self.symmetric


def rdf_list(head: str, first: dict[str, str], rest: dict[str, str]) -> list[str]:
    """The members of an rdf:List."""
    items: list[str] = []
    node, seen = head, set()
    while node != NIL and node in first and node not in seen:
        seen.add(node)
        items.append(first[node])
        node = rest.get(node, NIL)
    return items


def compile_schema(closure: Iterable[Triple3]) -> Schema:
    """The rule tables of a closed T-box.

    Raises:
        UnsupportedOntology: the T-box uses owl:maxCardinality 1, owl:maxQualifiedCardinality 1 or owl:hasKey,
            whose A-box consequences are equalities the compiled rules do not derive.
    """
    by_predicate: dict[str, list[tuple[str, str]]] = defaultdict(list)
    for s, p, o in closure:
        by_predicate[p].append((s, o))
    for predicate, rule in UNSUPPORTED.items():
        if by_predicate.get(predicate):
            raise UnsupportedOntology(f"the ontology uses {predicate}, rule {rule}, which the compiled rules do not follow")
    first = dict(by_predicate[FIRST])
    rest = dict(by_predicate[REST])
    types = _index((o, s) for s, o in by_predicate[TYPE])  # class -> instances declared in the T-box

    sup = _index((s, o) for s, o in by_predicate[SUB_CLASS_OF] if s != o)
    sup_property = _index((s, o) for s, o in by_predicate[SUB_PROPERTY_OF] if s != o)
    inverse = _index([*by_predicate[INVERSE_OF], *((o, s) for s, o in by_predicate[INVERSE_OF])])
    on_property = _index(by_predicate[ON_PROPERTY])

    def restrictions(predicate: str) -> tuple[tuple[str, str, str], ...]:
        return tuple(sorted((r, p, value) for r, value in by_predicate[predicate] for p in on_property.get(r, ())))

    svf, avf, hv = restrictions(SOME_VALUES_FROM), restrictions(ALL_VALUES_FROM), restrictions(HAS_VALUE)
    intersections = {c: tuple(rdf_list(head, first, rest)) for c, head in by_predicate[INTERSECTION_OF]}
    intersections = {c: members for c, members in intersections.items() if members}
    chains = tuple(sorted((q, tuple(rdf_list(head, first, rest))) for q, head in by_predicate[PROPERTY_CHAIN]))
    chains = tuple((q, steps) for q, steps in chains if steps)
    disjoint = {tuple(sorted(pair)) for pair in by_predicate[DISJOINT_WITH] if pair[0] != pair[1]}
    for node in types.get(ALL_DISJOINT, ()):
        for head in (o for s, o in by_predicate[MEMBERS] if s == node):
            members = rdf_list(head, first, rest)
            disjoint.update(tuple(sorted((a, b))) for i, a in enumerate(members) for b in members[i + 1 :] if a != b)

    def grouped(rows: Iterable[tuple[str, str, str]], key: int, a: int, b: int) -> dict[str, tuple[tuple[str, str], ...]]:
        found: dict[str, list[tuple[str, str]]] = defaultdict(list)
        for row in rows:
            found[row[key]].append((row[a], row[b]))
        return {k: tuple(vs) for k, vs in found.items()}

    intersections_with: dict[str, list[str]] = defaultdict(list)
    for c, members in intersections.items():
        for member in set(members):
            intersections_with[member].append(c)
    chain_steps: dict[str, list[tuple[int, int]]] = defaultdict(list)
    chains_into: dict[str, list[int]] = defaultdict(list)
    for index, (q, steps) in enumerate(chains):
        chains_into[q].append(index)
        for position, p in enumerate(steps):
            chain_steps[p].append((index, position))
    domain = _index(by_predicate[DOMAIN])
    range_ = _index(by_predicate[RANGE])
    return Schema(
        sup=sup,
        sub=_index((d, c) for c, ds in sup.items() for d in ds),
        domain=domain,
        range=range_,
        domain_of=_index((c, p) for p, cs in domain.items() for c in cs),
        range_of=_index((c, p) for p, cs in range_.items() for c in cs),
        sup_property=sup_property,
        sub_property=_index((q, p) for p, qs in sup_property.items() for q in qs),
        inverse=inverse,
        symmetric=types.get(SYMMETRIC, frozenset()),
        transitive=types.get(TRANSITIVE, frozenset()),
        chains=chains,
        svf=svf,
        avf=avf,
        hv=hv,
        intersections=intersections,
        disjoint=tuple(sorted(disjoint)),  # type: ignore[arg-type]
        complement=tuple(sorted(by_predicate[COMPLEMENT_OF])),
        property_disjoint=tuple(sorted(by_predicate[PROPERTY_DISJOINT_WITH])),
        irreflexive=types.get(IRREFLEXIVE, frozenset()),
        asymmetric=types.get(ASYMMETRIC, frozenset()),
        functional=types.get(FUNCTIONAL, frozenset()),
        inverse_functional=types.get(INVERSE_FUNCTIONAL, frozenset()),
        datatype_properties=types.get(DATATYPE_PROPERTY, frozenset()),
        svf_by_property=grouped(svf, 1, 2, 0),
        svf_by_filler=grouped(svf, 2, 1, 0),
        svf_by_restriction=grouped(svf, 0, 1, 2),
        avf_by_property=grouped(avf, 1, 0, 2),
        avf_by_restriction=grouped(avf, 0, 1, 2),
        avf_by_filler=grouped(avf, 2, 0, 1),
        hv_by_property=grouped(hv, 1, 2, 0),
        hv_by_restriction=grouped(hv, 0, 1, 2),
        intersections_with={k: tuple(vs) for k, vs in intersections_with.items()},
        chain_steps={k: tuple(vs) for k, vs in chain_steps.items()},
        chains_into={k: tuple(vs) for k, vs in chains_into.items()},
    )
