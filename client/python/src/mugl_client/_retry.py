"""The opt-in retry policy: how long to wait before retry `attempt` (0, 1,
...) of a call that failed RESOURCE_EXHAUSTED or UNAVAILABLE. Exponential
backoff from 0.1 s, doubling, at most 2 s, with full jitter (a random wait
between half and all of it) so that many clients do not retry in step.
Stateless; thread-safe."""
from __future__ import annotations

import random
import time

import grpc

from .errors import RETRYABLE_CODES, error_from_rpc

INITIAL_BACKOFF_S = 0.1
MAX_BACKOFF_S = 2.0
MULTIPLIER = 2.0


def backoff_s(attempt: int, rng: random.Random | None = None) -> float:
    ceiling = min(MAX_BACKOFF_S, INITIAL_BACKOFF_S * MULTIPLIER ** attempt)
    return ceiling * (0.5 + 0.5 * (rng or random).random())


def call_with_retries(call, retries: int):
    """Returns call(); a grpc.RpcError becomes its MuglError (errors.py),
    after up to `retries` retries with backoff when its code is retryable.
    For unary calls of the synchronous clients."""
    for attempt in range(retries + 1):
        try:
            return call()
        except grpc.RpcError as e:
            error = error_from_rpc(e)
            if error.code not in RETRYABLE_CODES or attempt == retries:
                raise error from None
        time.sleep(backoff_s(attempt))
    raise AssertionError("unreachable")
