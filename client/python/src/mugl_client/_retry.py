"""The opt-in retry policy: how long to wait before retry `attempt` (0, 1,
...) of a call that failed RESOURCE_EXHAUSTED or UNAVAILABLE. Exponential
backoff from 0.1 s, doubling, at most 2 s, with full jitter (a random wait
between half and all of it) so that many clients do not retry in step.
Stateless; thread-safe."""
from __future__ import annotations

import random

INITIAL_BACKOFF_S = 0.1
MAX_BACKOFF_S = 2.0
MULTIPLIER = 2.0


def backoff_s(attempt: int, rng: random.Random | None = None) -> float:
    ceiling = min(MAX_BACKOFF_S, INITIAL_BACKOFF_S * MULTIPLIER ** attempt)
    return ceiling * (0.5 + 0.5 * (rng or random).random())
