"""Geometric and label association of a detection with an object, weighed by the expected position noise.

Geometry. Along each of the object's axes (u, v in the plane, z), a detection's box and the object's estimate are two
intervals. If the detection is the object seen whole, their centres differ by noise; if it is a part of the object
(seen at the border of the image, or up close), its interval lies inside the object's; if it bled into the
background, the object's lies inside its. So the offset the noise must explain is only the *excess* of the centres'
distance over the difference of the half-lengths, max(0, |Δ| − |h_object − h_detection|), and the association cost is
the squared excess normalised by the position noise σ(range) (`FusionParameters.position_sigma`, which grows with the
detection's range and includes the object's own uncertainty): a χ² gate, not the paper's fixed 0.1 m.

Labels. `label_cost` is −2 ln of how well the object's class distribution explains the detection's class scores,
relative to the best any class could (`labels.LabelBelief.compatibility`): about 0 for the same class, a few units
for a look-alike (so a confusable detection must be close in place as well), beyond the label gate for the rest.

>>> excess([0.0, 1.0, 0.0, 1.0, 0.0, 1.0], (0.6, 0.9, 0.2, 0.8, 0.0, 1.0))  # a part inside the object: no excess
(0.0, 0.0, 0.0)
>>> tuple(round(e, 2) for e in excess([0.0, 0.4, 0.0, 0.4, 0.0, 1.0], (0.6, 1.0, 0.0, 0.4, 0.0, 1.0)))  # beside it
(0.6, 0.0, 0.0)
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ingest.fusion.labels import ConfusionModel, Evidence, LabelBelief


def excess(edges: Sequence[float], projected: Sequence[float]) -> tuple[float, float, float]:
    """The excess offsets (u, v, z) of a detection's `projected` interval over an object's `edges` (see above)."""
    out = [0.0, 0.0, 0.0]
    for axis in range(3):
        o_low, o_high = edges[2 * axis], edges[2 * axis + 1]
        d_low, d_high = projected[2 * axis], projected[2 * axis + 1]
        offset = abs(d_low + d_high - o_low - o_high) * 0.5
        slack = abs((o_high - o_low) - (d_high - d_low)) * 0.5
        out[axis] = max(0.0, offset - slack)
    return out[0], out[1], out[2]


def label_cost(belief: LabelBelief, model: ConfusionModel, evidence: Evidence, remainder: float, best: float) -> float:
    """−2 ln(compatibility) of a detection's class scores with an object's class belief (0 when fully compatible)."""
    compatibility = belief.compatibility(model, evidence, remainder, best)
    return -2.0 * math.log(max(compatibility, 1e-12))


def overlap_share(edges: Sequence[float], projected: Sequence[float]) -> float:
    """How much of the smaller of two boxes the other covers (plane × height, on `edges`' axes), in [0, 1]."""
    share = 1.0
    for axis in range(3):
        o_low, o_high = edges[2 * axis], edges[2 * axis + 1]
        d_low, d_high = projected[2 * axis], projected[2 * axis + 1]
        shorter = min(o_high - o_low, d_high - d_low)
        if shorter <= 0.0:
            return 0.0
        share *= max(0.0, min(o_high, d_high) - max(o_low, d_low)) / shorter
    return share


def label_agreement(a: dict[str, float], b: dict[str, float], related: dict[str, tuple[str, ...]] | None = None) -> float:
    """The chance that two objects with these class posteriors are of the same class, Σ_c P_a(c) P_b(c); with
    `related` (the confusion model's look-alikes of each label), of the same class or of classes mistaken for one
    another."""
    if related is None:
        if len(a) > len(b):
            a, b = b, a
        return sum(p * b.get(c, 0.0) for c, p in a.items())
    total = 0.0
    for c, p in a.items():
        alike = related.get(c, (c,))
        for d, q in b.items():
            if d == c or d in alike or c in related.get(d, ()):
                total += p * q
    return total
