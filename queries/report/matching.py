"""One-to-one matching of map objects to reference objects under a criterion.

A pair (map object, reference object) is *eligible* when both are of the same class and the criterion holds:
- `distance`, the paper's: the nearest points of the two boxes are closer than `max_distance` (0.20 m);
- `iou`: the footprints' intersection over union is at least `min_iou`.
Each object is matched to at most one reference object and back. Of all such matchings, the one chosen has the
most pairs (so that a duplicate never steals the match of a better-placed object and leaves a reference undetected
that could have been detected), and among those the smallest total distance (or the largest total IoU). It is a
maximum-weight matching among maximum-cardinality matchings on the bipartite graph of eligible pairs (networkx's
blossom algorithm, with integer weights so that it is exact).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import networkx as nx

SCALE = 1_000_000


@dataclass(frozen=True)
class Pair:
    map_index: int
    reference_index: int
    value: float
    """The pair's distance (m) or IoU."""


def eligible_pairs(
    map_classes: Sequence[str],
    reference_classes: Sequence[str],
    measure: Callable[[int, int], float],
    accept: Callable[[float], bool],
) -> list[Pair]:
    """Every same-class pair whose measure the criterion accepts."""
    by_class: dict[str, list[int]] = {}
    for j, cls in enumerate(reference_classes):
        by_class.setdefault(cls, []).append(j)
    pairs = []
    for i, cls in enumerate(map_classes):
        for j in by_class.get(cls, []):
            value = measure(i, j)
            if accept(value):
                pairs.append(Pair(i, j, value))
    return pairs


def match(pairs: list[Pair], gain: Callable[[float], float]) -> dict[int, Pair]:
    """The one-to-one matching: map index -> its pair. `gain` (> 0) is what a pair adds to the total maximised."""
    graph = nx.Graph()
    for pair in pairs:
        graph.add_edge(("map", pair.map_index), ("ref", pair.reference_index), weight=1 + round(gain(pair.value) * SCALE), pair=pair)
    chosen: dict[int, Pair] = {}
    for a, b in nx.max_weight_matching(graph, maxcardinality=True):
        pair = graph.edges[a, b]["pair"]
        chosen[pair.map_index] = pair
    return chosen
