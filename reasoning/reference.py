"""owlrl as the reference semantics: the A-box entailments it finds, in the form the inferred graph holds them.

Slow (seconds for a few thousand statements): for tests that check the fast path against it, the benchmark, and
`vimantic reason --full --reference` style checks; never on the live path.
"""

from __future__ import annotations

from collections.abc import Iterable

import owlrl

from reasoning.tbox import TBox, split_owlrl_output
from reasoning.terms import Triple3, rdflib_graph

# owlrl's datatype rules (dt-type1, and owl:disjointWith between the datatypes a graph uses) state facts about
# datatypes, not about the map: they are outside the rule families the fast path covers, and left out here.
_XSD = "<http://www.w3.org/2001/XMLSchema#"


def publishable(t: Triple3) -> bool:
    """Whether a statement can be in an inferred graph: a named subject, and no blank node (see `Materialization.output`)."""
    return t[0].startswith("<") and not t[1].startswith("_:") and not t[2].startswith("_:")


def owlrl_entailments(tbox: TBox, abox: Iterable[Triple3]) -> tuple[set[Triple3], list[str]]:
    """owlrl's closure of T-box + A-box, minus the T-box's own closure and the A-box itself.

    Returns the entailments an inferred graph can hold (no `x owl:sameAs x`, no literal subjects, no blank
    nodes, no error nodes) and owlrl's inconsistency messages.
    """
    abox = set(abox)
    graph = rdflib_graph([*tbox.triples, *abox])
    owlrl.DeductiveClosure(owlrl.OWLRL_Semantics).expand(graph)
    closure, errors = split_owlrl_output(graph)
    entailments = {t for t in closure - tbox.closure - tbox.triples - abox if publishable(t) and not t[0].startswith(_XSD)}
    # owlrl's literal check rejects some canonical doubles ("0"); it says nothing about the ontology or the map.
    return entailments, [e for e in errors if not e.startswith("Lexical value of the literal")]
