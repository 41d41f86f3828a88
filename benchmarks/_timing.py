"""Timing helpers: the first call (trace + compile + run) apart from warm runs; every timed
call ends in block_until_ready (or device_get)."""

import statistics
import time

import jax

from scene._io import provenance as provenance
from scene._io import write_json as write_json


def time_calls(fn, repeats: int = 3) -> dict:
    """fn() -> result (blocked). Returns first-call seconds and warm min/median/all."""
    t0 = time.perf_counter()
    out = jax.block_until_ready(fn())
    first = time.perf_counter() - t0
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = jax.block_until_ready(fn())
        runs.append(time.perf_counter() - t0)
    return {
        "first_call_s": first,
        "warm_median_s": statistics.median(runs),
        "warm_min_s": min(runs),
        "warm_runs_s": runs,
        "result": out,
    }
