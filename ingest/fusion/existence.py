"""Existence: the log-odds that an object is real, from the detections that hit it and the looks that missed it.

Two hypotheses compete for every place an object was detected: it is real (a detector fires on it in a frame that
looks at it with the probability `expected` of `visibility.CameraView.expected_detection`), or it is not (something
there fools the detector now and then, at `false_rate`, as repeating phantoms do, or nothing does and it was a one-off
hallucination). A detection adds `hit_weight + score_weight · (min(score, score_ceiling) - score_pivot)`: a linear
approximation of log P(score | real) / P(score | false), since detectors score real objects higher than the things
that fool them; a look that expected the object and did not see it adds log((1 - expected) / (1 - false_rate)),
never more than zero. Frames closer together than `evidence_interval` count partly (they are not independent
looks). The log-odds stay within [`log_odds_min`, `log_odds_max`], so that an object once certain can still fade
when it is moved or removed, and an object shows once its probability reaches the map's threshold (with the
defaults, one detection, however well scored, never reaches it: P = 0.77 < 0.8).

>>> from ingest.fusion.parameters import DEFAULT_PARAMETERS as P
>>> one_off = P.prior_log_odds + hit(P, 0.99)
>>> round(probability(one_off), 2), round(probability(one_off + hit(P, 0.9)), 2)  # seen once; seen twice
(0.77, 0.97)
>>> round(miss(P, 0.9), 2), miss(P, 0.2)  # a clear look that missed it; a look that could easily miss it
(-1.95, 0.0)
"""

from __future__ import annotations

import math

from ingest.fusion.parameters import FusionParameters


def hit(params: FusionParameters, score: float) -> float:
    """Log-odds added by one detection with `score`."""
    return params.hit_weight + params.score_weight * (min(score, params.score_ceiling) - params.score_pivot)


def miss(params: FusionParameters, expected: float) -> float:
    """Log-odds added by a look that expected the object with probability `expected` and did not see it (≤ 0)."""
    if expected < params.min_expected:
        return 0.0
    return min(0.0, math.log(max(1e-6, 1.0 - expected) / (1.0 - params.false_rate)))


def clamp(params: FusionParameters, log_odds: float) -> float:
    return min(params.log_odds_max, max(params.log_odds_min, log_odds))


def probability(log_odds: float) -> float:
    """The probability of log-odds."""
    return 1.0 / (1.0 + math.exp(-log_odds))


def frame_weight(params: FusionParameters, previous: float | None, stamp: float) -> float:
    """How much a robot's look at `stamp` counts, its previous look being at `previous` (None: its first); a look
    that arrives out of order counts by its distance in time from the previous one."""
    if previous is None:
        return 1.0
    return min(1.0, abs(stamp - previous) / params.evidence_interval)
