"""Timing helpers: the first call (trace + compile + run) apart from warm runs; every timed
call ends in block_until_ready (or device_get)."""

import statistics
import time

import jax
import numpy as np

from scene._io import provenance as provenance
from scene._io import write_json as write_json

from ._memory import Peak


def time_calls(fn, repeats: int = 3) -> dict:
    """fn() -> result (blocked). Returns first-call seconds and warm min/p10/median/p90/all,
    and the peak host (and device) memory over all the calls (`benchmarks._memory`). The
    spread matters on a shared machine: on the 2-core CPU of 2026-12-16 warm runs of the same
    frame ranged over 26-44 ms, so a median of a few runs moves by 10-20%."""
    with Peak() as peak:
        t0 = time.perf_counter()
        out = jax.block_until_ready(fn())
        first = time.perf_counter() - t0
        runs = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            out = jax.block_until_ready(fn())
            runs.append(time.perf_counter() - t0)
    return {
        **peak.report(),
        "first_call_s": first,
        "warm_median_s": statistics.median(runs),
        "warm_min_s": min(runs),
        "warm_p10_s": float(np.percentile(runs, 10)),
        "warm_p90_s": float(np.percentile(runs, 90)),
        "warm_runs_s": runs,
        "result": out,
    }


def time_frame(s, cfg, repeats: int = 15) -> dict:
    """A fast-path frame of scene s, each timing a warm median with its first call (trace +
    compile + run) apart: the table build for (r_obs, r_sphere) alone, the per-pixel work
    alone (the RGBA8 shader `fastpath.frame` for table configurations, what a real-time
    frame displays, or `fastpath.render` for "exact"), and the whole frame as a moving observer's
    loop runs it, table build then per-pixel work, timed as one: frame_ms is that median
    (with p10, p90 and min), parts_ms the sum of the two parts' medians. Without a table
    ("exact") the frame is the per-pixel work."""
    import fastpath

    obs = s.observer
    r_obs, r_sphere, R = float(obs.r), float(s.r_sphere), float(s.R)

    def build():
        t = fastpath.make_table(r_obs, r_sphere, R, cfg)
        return None if t is None else jax.tree.leaves(t)

    tb = time_calls(build, repeats) if cfg.table != "exact" else None
    table = fastpath.make_table(r_obs, r_sphere, R, cfg)
    if cfg.table in ("sigma", "psi"):
        tex = fastpath.pack_texture(s.sky.texture)

        def shade(t):
            return fastpath.frame(s, cfg, table=t, texture=tex)

        kind = "frame (RGBA8 shader)"
    else:

        def shade(t):
            return fastpath.render(s, cfg, table=t).colour

        kind = "render (RenderResult)"
    ts = time_calls(lambda: shade(table), repeats)
    if tb is None:
        tf = ts
    else:
        tf = time_calls(lambda: shade(fastpath.make_table(r_obs, r_sphere, R, cfg)), repeats)
    t_build = 0.0 if tb is None else tb["warm_median_s"]
    frame_ms = 1e3 * tf["warm_median_s"]
    return {
        "table_build_ms": 1e3 * t_build,
        "table_first_call_s": None if tb is None else tb["first_call_s"],
        "table_runs_ms": None if tb is None else [1e3 * x for x in tb["warm_runs_s"]],
        "per_pixel": kind,
        "shade_ms": 1e3 * ts["warm_median_s"],
        "shade_first_call_s": ts["first_call_s"],
        "shade_runs_ms": [1e3 * x for x in ts["warm_runs_s"]],
        "frame_ms": frame_ms,
        "frame_p10_ms": 1e3 * tf["warm_p10_s"],
        "frame_p90_ms": 1e3 * tf["warm_p90_s"],
        "frame_min_ms": 1e3 * tf["warm_min_s"],
        "frame_runs_ms": [1e3 * x for x in tf["warm_runs_s"]],
        "parts_ms": 1e3 * (t_build + ts["warm_median_s"]),
        "fps": 1e3 / frame_ms,
        "repeats": repeats,
        "host_peak_mib": max(
            ts["host_peak_mib"], tf["host_peak_mib"], 0.0 if tb is None else tb["host_peak_mib"]
        ),
        "host_peak_scope": ts["host_peak_scope"],
        "device_peak_mib": ts["device_peak_mib"],
    }
