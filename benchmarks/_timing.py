"""Timing helpers: the first call (trace + compile + run) apart from warm runs; every timed
call ends in block_until_ready (or device_get)."""

import statistics
import time

import jax

from scene._io import provenance as provenance
from scene._io import write_json as write_json

from ._memory import Peak


def time_calls(fn, repeats: int = 3) -> dict:
    """fn() -> result (blocked). Returns first-call seconds and warm min/median/all, and the
    peak host (and device) memory over all the calls (`benchmarks._memory`)."""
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
        "warm_runs_s": runs,
        "result": out,
    }


def time_frame(s, cfg, repeats: int = 5) -> dict:
    """A fast-path frame of scene s timed in its two parts, each a warm median with its first
    call (trace + compile + run) apart: the table build for (r_obs, r_sphere), and the
    per-pixel work, the RGBA8 shader `fastpath.frame` for sigma tables (what a real-time
    frame displays) or `fastpath.render` otherwise. frame_ms = table + per-pixel work (a
    moving observer rebuilds the table every frame)."""
    import fastpath

    obs = s.observer
    r_obs, r_sphere, R = float(obs.r), float(s.r_sphere), float(s.R)

    def build():
        t = fastpath.make_table(r_obs, r_sphere, R, cfg)
        return None if t is None else jax.tree.leaves(t)

    tb = time_calls(build, repeats) if cfg.table != "exact" else None
    table = fastpath.make_table(r_obs, r_sphere, R, cfg)
    if cfg.table == "sigma":
        tex = fastpath.pack_texture(s.sky.texture)
        ts = time_calls(lambda: fastpath.frame(s, cfg, table=table, texture=tex), repeats)
        kind = "frame (RGBA8 shader)"
    else:
        ts = time_calls(lambda: fastpath.render(s, cfg, table=table).colour, repeats)
        kind = "render (RenderResult)"
    t_build = 0.0 if tb is None else tb["warm_median_s"]
    frame_ms = 1e3 * (t_build + ts["warm_median_s"])
    return {
        "table_build_ms": 1e3 * t_build,
        "table_first_call_s": None if tb is None else tb["first_call_s"],
        "table_runs_ms": None if tb is None else [1e3 * x for x in tb["warm_runs_s"]],
        "per_pixel": kind,
        "shade_ms": 1e3 * ts["warm_median_s"],
        "shade_first_call_s": ts["first_call_s"],
        "shade_runs_ms": [1e3 * x for x in ts["warm_runs_s"]],
        "frame_ms": frame_ms,
        "fps": 1e3 / frame_ms,
        "repeats": repeats,
        "host_peak_mib": max(ts["host_peak_mib"], 0.0 if tb is None else tb["host_peak_mib"]),
        "host_peak_scope": ts["host_peak_scope"],
        "device_peak_mib": ts["device_peak_mib"],
    }
