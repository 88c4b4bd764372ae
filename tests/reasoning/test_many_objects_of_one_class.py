"""Regression: many well-seen objects of one class in a room made vimantic's room model raise `math domain error`.

The trust in a class, w_c = 1 − Π (1 − w_i), rounds to exactly 1 once the product is below 1e-16 (a few dozen chairs
seen many times each), and for a category the class is never found in (P(k | c) = 0) the mixture
w_c·P(k | c) + (1 − w_c)·π(k) was computed as 0 and its logarithm raised. Live reasoning then failed on every job and
reloaded the whole map each time (seen with 50 robots in `bench/bench_robots.py`).
"""

from __future__ import annotations

import math

from reasoning.evidence import ObjectEvidence, RoomEvidence
from reasoning.model import posterior
from reasoning.priors import Priors

CATEGORIES = ("urn:Bath", "urn:Living", "urn:Kitchen")


def test_dozens_of_well_seen_objects_of_one_class_give_a_finite_posterior() -> None:
    priors = Priors({"urn:Chair": {"urn:Living": 0.7, "urn:Kitchen": 0.3}}, categories=CATEGORIES)
    chairs = tuple(ObjectEvidence(i, f"urn:o{i}", "urn:Chair", 0.9, 90, True) for i in range(60))
    result = posterior(RoomEvidence("r", "urn:r", None, chairs), priors, {})
    distribution = dict(result.distribution)
    assert result.best is not None and result.best[0] == "urn:Living"
    assert distribution["urn:Bath"] < 1e-9  # chairs are never in a bath: that category is all but ruled out
    assert all(math.isfinite(p) for p in distribution.values()) and math.isclose(sum(distribution.values()), 1.0)


def test_a_few_objects_keep_the_posterior_they_had() -> None:
    priors = Priors({"urn:Chair": {"urn:Living": 0.7, "urn:Kitchen": 0.3}}, categories=CATEGORIES)
    chairs = tuple(ObjectEvidence(i, f"urn:o{i}", "urn:Chair", 0.9, 5, True) for i in range(2))
    result = posterior(RoomEvidence("r", "urn:r", None, chairs), priors, {})
    # w_c from the module's formula, and the mixture it gives (the fix only changes a mixture that rounded to 0)
    w = 1.0 - (1.0 - (1.0 - 0.1**5) * 5 / (5 + 2)) ** 2
    prior = 1.0 / 3
    scores = {k: math.log(prior) + math.log((w * p + (1 - w) * prior) / prior) for k, p in (("urn:Bath", 0.0), ("urn:Living", 0.7), ("urn:Kitchen", 0.3))}
    top = max(scores.values())
    total = sum(math.exp(s - top) for s in scores.values())
    expected = {k: math.exp(s - top) / total for k, s in scores.items()}
    assert dict(result.distribution) == expected
