"""Reconnection delays: exponential, capped, with jitter so that a fleet does not reconnect in lockstep."""

from __future__ import annotations

import random
from collections.abc import Iterator
from dataclasses import dataclass


@dataclass(frozen=True)
class Backoff:
    """Delays of `initial`, ×`factor` each time, at most `maximum` seconds, each scaled by a random 0.5–1.0.

    >>> delays = Backoff(initial=0.1, factor=2.0, maximum=0.3, jitter=False).delays()
    >>> [next(delays) for _ in range(4)]
    [0.1, 0.2, 0.3, 0.3]
    """

    initial: float = 0.1
    factor: float = 2.0
    maximum: float = 5.0
    jitter: bool = True

    def delays(self) -> Iterator[float]:
        delay = self.initial
        while True:
            yield delay * random.uniform(0.5, 1.0) if self.jitter else delay
            delay = min(self.maximum, delay * self.factor)
