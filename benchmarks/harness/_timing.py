"""Timing: the helpers every benchmark and command times with (the first call, trace +
compile + run, apart from warm runs; every timed call ends in block_until_ready): a call, a
fast-path frame (table build and per-pixel work apart and the whole frame as one), any
renderer's frame, and the frequency shift's cost paired. The `timing` command is
`benchmarks.commands._budget`."""

import statistics
import time

import jax
import numpy as np

import fastpath

from .. import renderers
from ._memory import Peak

BUDGET_MS = 16.0  # the thesis's real-time frame budget (60 fps)


def time_calls(fn, repeats: int = 3) -> dict:
    """fn() -> result (blocked). Returns first-call seconds and warm min/p10/median/p90/all,
    and the peak host (and device) memory over all the calls (`benchmarks.harness._memory`). The
    spread matters on a shared machine (docs/performance.md: warm runs of one frame spread
    over +-15-30% there), hence the percentiles."""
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
    alone (the RGBA8 shader `fastpath.display` for table configurations, what a real-time
    frame displays, or `fastpath.render` for "exact"), and the whole frame as a moving observer's
    loop runs it, table build then per-pixel work, timed as one: frame_ms is that median
    (with p10, p90 and min), parts_ms the sum of the two parts' medians. Without a table
    ("exact") the frame is the per-pixel work. A disk scene's tables are the sky table and
    the disk's (`fastpath.disk_table_for`), both built per observer radius and timed together
    as the table build."""
    obs = s.observer
    r_obs, r_sphere, R = float(obs.r), float(s.r_sphere), float(s.R)
    disk = getattr(s, "disk", None) is not None and fastpath.has_display(cfg)

    def tables():
        t = fastpath.make_table(r_obs, r_sphere, R, cfg)
        return t, (fastpath.disk_table_for(s, cfg, table=t) if disk else None)

    def build():
        t, d = tables()
        return None if t is None else jax.tree.leaves((t, d))

    tb = time_calls(build, repeats) if fastpath.reads_table(cfg) else None
    table = tables()
    if fastpath.has_display(cfg):
        tex = fastpath.pack_texture(s.sky.texture)

        def shade(t):
            return fastpath.display(s, cfg, table=t[0], texture=tex, disk_table=t[1])

        kind = "frame (RGBA8 shader)"
    else:

        def shade(t):
            return fastpath.render(s, cfg, table=t[0]).colour

        kind = "render (RenderResult)"
    ts = time_calls(lambda: shade(table), repeats)
    if tb is None:
        tf = ts
    else:
        tf = time_calls(lambda: shade(tables()), repeats)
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


def time_renderer(renderer, s, repeats: int = 15) -> dict:
    """A renderer's frame of scene s: a built-in table configuration by `time_frame` (table
    build, the RGBA8 shader and the whole frame apart), any other renderer by its
    `render(scene)` (first call apart, warm median, p10, p90, min)."""
    if isinstance(renderer, renderers.FastRenderer):
        return time_frame(s, renderer.config, repeats)
    t = time_calls(lambda: _blocked(renderer.render(s)), repeats)
    ms = [1e3 * x for x in t["warm_runs_s"]]
    return {
        "table_build_ms": 0.0,
        "table_first_call_s": None,
        "table_runs_ms": None,
        "per_pixel": "render(scene)",
        "shade_ms": 1e3 * t["warm_median_s"],
        "shade_first_call_s": t["first_call_s"],
        "shade_runs_ms": ms,
        "frame_ms": 1e3 * t["warm_median_s"],
        "frame_p10_ms": 1e3 * t["warm_p10_s"],
        "frame_p90_ms": 1e3 * t["warm_p90_s"],
        "frame_min_ms": 1e3 * t["warm_min_s"],
        "frame_runs_ms": ms,
        "parts_ms": 1e3 * t["warm_median_s"],
        "fps": 1e3 / (1e3 * t["warm_median_s"]),
        "repeats": repeats,
        "host_peak_mib": t["host_peak_mib"],
        "host_peak_scope": t["host_peak_scope"],
        "device_peak_mib": t["device_peak_mib"],
    }


def _blocked(res):
    """A render's status and landing, finished (a JAX renderer's work is asynchronous)."""
    get = renderers.result_field
    return jax.block_until_ready([get(res, "status"), get(res, "landing")])


def time_shift_pair(s, cfg, repeats: int = 15) -> dict:
    """The cost of sky.shift = "doppler" on a fast-path frame, paired: the shader
    (`fastpath.display` for table configurations, else `fastpath.render`) of scene s with its
    sky's shift "none" and "doppler", the same table and texture, warm runs interleaved
    (none, doppler, none, ...) so that both see the same machine state; first calls apart.
    Returns both medians (ms), the median of the paired differences and their ratio."""
    import equinox as eqx

    import scene as sc

    def with_shift(shift):
        sky = sc.Sky(s.sky.r_sphere, s.sky.texture, shift=shift, spectrum=s.sky.spectrum)
        return eqx.tree_at(lambda x: x.sky, s, sky)

    scenes = {k: with_shift(k) for k in ("none", "doppler")}
    obs = s.observer
    table = fastpath.make_table(float(obs.r), float(s.r_sphere), float(s.R), cfg)
    tex = fastpath.pack_texture(s.sky.texture) if fastpath.has_display(cfg) else None

    def shade(k):
        if tex is not None:
            return fastpath.display(scenes[k], cfg, table=table, texture=tex)
        return fastpath.render(scenes[k], cfg, table=table).colour

    first = {}
    for k in scenes:
        t0 = time.perf_counter()
        jax.block_until_ready(shade(k))
        first[k] = time.perf_counter() - t0
    runs = {k: [] for k in scenes}
    for _ in range(repeats):
        for k in scenes:
            t0 = time.perf_counter()
            jax.block_until_ready(shade(k))
            runs[k].append(time.perf_counter() - t0)
    diff = [d - n for n, d in zip(runs["none"], runs["doppler"], strict=True)]
    none_ms = 1e3 * statistics.median(runs["none"])
    doppler_ms = 1e3 * statistics.median(runs["doppler"])
    return {
        "per_pixel": "frame (RGBA8 shader)" if tex is not None else "render (RenderResult)",
        "size": [s.camera.width, s.camera.height],
        "none_ms": none_ms,
        "doppler_ms": doppler_ms,
        "paired_extra_ms": 1e3 * statistics.median(diff),
        "ratio": doppler_ms / none_ms,
        "first_call_s": first,
        "none_runs_ms": [1e3 * x for x in runs["none"]],
        "doppler_runs_ms": [1e3 * x for x in runs["doppler"]],
        "repeats": repeats,
    }
