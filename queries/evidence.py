"""How much to believe a fused object: the chance that it is real, and the expected cost of going to it.

**The chance that an object is real.** Each detection fused into the object is evidence, and the detector's score
s̄ (the object's mean score) is read as the chance that one detection is right. If the n detections were independent,
the object would be a phantom only if all of them were wrong: P(real) = 1 − (1 − s̄)ⁿ. They are not independent — a
robot that sees a phantom once tends to see it again from the next frame — so repeated detections count at a rate
ρ (the `independence`, default 0.5): the effective number of detections is n_eff = 1 + ρ·(n − 1), and

    P(real) = 1 − (1 − s̄) ^ (1 + ρ·(n − 1))

With s̄ = 0.9: one detection 0.90, two 0.968, ten 0.9997; with s̄ = 0.6: one 0.60, two 0.747, ten 0.994. ρ = 1 is the
independent noisy-OR, ρ = 0 ignores the count. That is for objects of the paper's fusion; the default fusion
(`ingest.fusion`) estimates each object's existence itself, from its detections and the looks that missed it, and its
score is the posterior of its class, so `belief` takes their product instead.

**Expected cost.** Going to a candidate costs its path length L (metres) if the object is there; if it is not
(probability 1 − P), the trip is wasted and the search goes on elsewhere, which costs `miss_penalty` metres more (default
10 m, about a room's round trip). The expected cost is

    E[cost] = L + (1 − P(real)) · miss_penalty

so a slightly farther object that is surely real beats a nearer doubtful one, and between equally credible objects
the nearer one wins. Both are increasing in L, so a straight-line distance (never longer than a path) gives a lower
bound of the cost, which lets the finder measure paths only for the candidates that can still win.

>>> round(p_real(0.9, 2), 3), round(p_real(0.6, 1), 3)
(0.968, 0.6)
>>> round(expected_cost(4.0, 0.968), 2)
4.32
"""

from __future__ import annotations

DEFAULT_INDEPENDENCE = 0.5
DEFAULT_MISS_PENALTY = 10.0


def p_real(score: float, detections: int, independence: float = DEFAULT_INDEPENDENCE) -> float:
    """The chance that an object of mean score `score` fused from `detections` detections is real."""
    score = min(max(float(score), 0.0), 1.0)
    n_eff = 1.0 + independence * max(int(detections) - 1, 0)
    return 1.0 - (1.0 - score) ** n_eff


def belief(score: float, detections: int, existence: float | None, independence: float = DEFAULT_INDEPENDENCE) -> float:
    """The chance that an object is real and of its class: existence × class posterior when fusion estimated its
    existence (default mode), else `p_real` (paper mode).

    >>> belief(0.9, 2, None) == p_real(0.9, 2), belief(0.9, 2, 0.5)
    (True, 0.45)
    """
    if existence is None:
        return p_real(score, detections, independence)
    return min(max(float(existence), 0.0), 1.0) * min(max(float(score), 0.0), 1.0)


def expected_cost(path_length: float, p: float, miss_penalty: float = DEFAULT_MISS_PENALTY) -> float:
    """Metres of travel expected to reach the object: the path, plus the penalty when it is not there."""
    return path_length + (1.0 - p) * miss_penalty


def lower_bound(straight_distance: float, p: float, miss_penalty: float = DEFAULT_MISS_PENALTY) -> float:
    """The least the expected cost can be, from the straight-line distance."""
    return expected_cost(straight_distance, p, miss_penalty)

