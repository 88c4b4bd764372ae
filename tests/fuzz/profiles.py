"""Hypothesis profiles for the property and schema fuzz tests.

- `quick` (loaded unless another profile was asked for): a few dozen examples per property, so that `make test`
  stays fast.
- `fuzz` (`make fuzz`: `pytest tests/fuzz -m fuzz --hypothesis-profile=fuzz`): a thousand examples per property;
  the tests decorated `long_run` only run under it.

No deadline in either: the machine is shared, and timing belongs in `bench/`.
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, settings

QUICK = "quick"
FUZZ = "fuzz"

settings.register_profile(QUICK, max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile(
    FUZZ, max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large]
)


def fuzzing() -> bool:
    """Whether this run is the long one (`--hypothesis-profile=fuzz`)."""
    return settings.get_current_profile_name() == FUZZ


def long_run() -> pytest.MarkDecorator:
    """Skip a test unless this is the long run (evaluated at collection, after pytest loaded the profile)."""
    return pytest.mark.skipif(not fuzzing(), reason="a long run: `make fuzz` (--hypothesis-profile=fuzz) runs it")
