"""`sweep [--scene S] [--factors ...] [--timing-size WxH]`: work-precision. One factor at a
time around "thesis" and "sigma" (table_size, step, scheme, root, interp, grading, dtype),
"exact", and the reference's Kerr-Schild formulation against rtol; each point's frame time
(median of --repeats warm runs; fast-path points timed at --timing-size, errors measured at
--size) and error statistics; the Pareto fronts in (time, p99) and (time, max). On a disk
scene (--scene disk/<name>) each point also carries the disk's summary by crossing order
(`harness._disk_metrics.disk_compare`) and the front in (time, |dr|/r p99 at k = 0); a
point whose renderer declines the scene (the thesis's table has no radius along the ray) is
recorded with its reason, off every front.
sweep.json, sweep.csv."""

import contextlib
import math
import os
import typing

import jax
import numpy as np

import fastpath
import reference
from reference import ReferenceConfig

from .. import renderers
from ..harness import _core as hz
from ..harness import _metrics as metrics
from ..harness._args import SWEEP_FACTORS
from ..harness._compare import fmt
from ..harness._disk_metrics import disk_compare
from ..harness._output import write_results
from ..harness._timing import time_calls, time_frame, time_renderer


class SweepPoint(typing.NamedTuple):
    """One point of the sweep: its label (unique, names its stored unit), the family it
    varies around ("thesis", "sigma", "exact" or "reference"), the factor varied ("base",
    "exact", "rtol" or a FastConfig field), the factor's value, and the configuration (a
    FastConfig, or a ReferenceConfig for the reference family)."""

    label: str
    family: str
    factor: str
    value: object
    config: object  # a FastConfig, a ReferenceConfig, or a renderer (`benchmarks.renderers`)


def sweep_points(factors, extra=()):
    """The work-precision points: one factor at a time around "thesis" and around "sigma",
    the per-pixel "exact" variant, the reference's ODE formulation against rtol, and for
    each renderer in `extra` its base point and one point per value of each of its `knobs`
    ({config field: [values]}, set through `with_config`). Returns a list of `SweepPoint`."""
    th = fastpath.configurations()["thesis"]
    sg = fastpath.configurations()["sigma"]
    pts = [
        SweepPoint("thesis", "thesis", "base", "", th),
        SweepPoint("sigma", "sigma", "base", "", sg),
    ]
    grid = {
        "table_size": [
            ("thesis", th, [250, 500, 1000, 4000, 8000]),
            ("sigma", sg, [256, 512, 1024, 4096, 8192]),
        ],
        "step": [("thesis", th, [math.pi / k for k in (25, 50, 200, 400)])],
        "scheme": [("thesis", th, ["rk2", "verlet"])],
        "root": [("thesis", th, ["linear"])],
        "interp": [("sigma", sg, ["cubic"])],
        "grading": [("sigma", sg, [1, 2])],
        "dtype": [("thesis", th, ["float16", "float64"]), ("sigma", sg, ["float16", "float64"])],
    }
    for rend in extra:
        cfg = renderers.config_of(rend)
        pts.append(SweepPoint(rend.name, rend.name, "base", "", rend))
        for f, values in (getattr(rend, "knobs", None) or {}).items():
            if cfg is None or f not in cfg or not callable(getattr(rend, "with_config", None)):
                raise ValueError(
                    f"renderer {rend.name!r}: knob {f!r} must be a field of its config, which "
                    "with_config(**fields) changes."
                )
            for v in values:
                shown = f"{v:.4g}" if isinstance(v, float) else f"{v}"
                label = f"{rend.name}-{f}={shown}"
                pts.append(SweepPoint(label, rend.name, f, v, rend.with_config(**{f: v})))
    for f in factors:
        if f == "exact":
            pts.append(
                SweepPoint("exact", "exact", "exact", "", fastpath.configurations()["exact"])
            )
        elif f == "rtol":
            for rt in (1e-4, 1e-6, 1e-8, 1e-10):
                cfg = ReferenceConfig(formulation="kerr_schild", rtol=rt, atol=rt)
                label = f"reference-kerr_schild-rtol{rt:.0e}"
                pts.append(SweepPoint(label, "reference", "rtol", rt, cfg))
        else:
            for fam, base, values in grid[f]:
                for v in values:
                    label = f"{fam}-{f}={v:.4g}" if isinstance(v, float) else f"{fam}-{f}={v}"
                    pts.append(SweepPoint(label, fam, f, v, base.replace(**{f: v})))
    return pts


def _describe(cfg, unit=False) -> dict:
    """A point's configuration as recorded: a dataclass's fields, or a renderer's identity
    (unit: as a stored unit's key has it, with its source's digest)."""
    if hasattr(cfg, "name") and hasattr(cfg, "version"):
        return hz.unit_identity(cfg) if unit else renderers.identity(cfg)
    return hz.config_dict(cfg)


def _sweep_key(hsh, cfg, args) -> dict:
    return {
        "cmd": "sweep",
        "scene_hash": hsh,
        "config": _describe(cfg, unit=True),
        "repeats": args.repeats,
        "timing_size": args.timing_size,
    }


def _sweep_point(store, key, point: SweepPoint, s, s_t, hsh, args) -> dict:
    """One sweep point measured (timing and errors against the reference) and stored."""
    cfg = point.config
    record = {"label": point.label, "family": point.family, "factor": point.factor,
              "value": point.value, "config": _describe(cfg)}  # fmt: skip
    why = fastpath.supports(s, cfg) if isinstance(cfg, fastpath.FastConfig) else True
    if why is not True:  # declined: recorded, off every front
        return store.put(f"sweep-{point.label}", key,
                         dict(record, refused=why, timing=None, summary=None))  # fmt: skip
    truth = hz.reference_result(s, hsh, cache_dir=os.path.join(args.out, "reference-cache"))
    if point.family == "reference":
        t = time_calls(lambda cfg=cfg: reference.render(s, cfg), max(1, args.repeats // 2))
        res = t["result"]
        timing = {
            "frame_ms": 1e3 * t["warm_median_s"],
            "first_call_s": t["first_call_s"],
            "size": [s.camera.width, s.camera.height],
        }
    elif not isinstance(cfg, fastpath.FastConfig):  # a renderer of the interface
        ok = cfg.supports(s) if callable(getattr(cfg, "supports", None)) else True
        if ok is not True:
            raise ValueError(f"sweep: renderer {cfg.name!r} declines scene {s.name!r}: {ok}")
        res, refused, error = renderers.render_frame(cfg, s)
        if res is None:  # a knob value the renderer cannot take: name the point
            raise ValueError(f"sweep point {point.label!r} on {s.name!r}: {refused or error}")
        timing = time_renderer(cfg, s_t, args.repeats)
        timing["size"] = [s_t.camera.width, s_t.camera.height]
    else:
        # the per-pixel analytic variant (no table) takes seconds a 1080p frame: one run
        reps = args.repeats if fastpath.reads_table(cfg) else 1
        timing = time_frame(s_t, cfg, reps)
        timing["size"] = [s_t.camera.width, s_t.camera.height]
        res, _ = hz.fast_result(s, cfg)
    summary, _ = metrics.compare(truth, res, band=args.band)
    if getattr(s, "disk", None) is not None:  # by crossing order
        summary["disk"] = disk_compare(s, truth, res, args.band)[0]
    return store.put(f"sweep-{point.label}", key,
                     dict(record, refused=None, timing=timing, summary=summary))  # fmt: skip


def _disk_p99(r):
    """A point's |dr|/r p99 at k = 0 (NaN where it has none: declined, no crossings)."""
    o = (((r.get("summary") or {}).get("disk") or {}).get("orders") or {}).get("0")
    v = o["radius_rel"]["all"]["p99"] if o else None
    return np.nan if v is None else v


def run(args) -> int:
    factors = args.factors.split(",") if args.factors else list(SWEEP_FACTORS)
    bad = [f for f in factors if f not in SWEEP_FACTORS]
    if bad:
        raise ValueError(f"unknown sweep factor(s) {bad}; known: {list(SWEEP_FACTORS)}.")
    (entry,) = hz.catalogue_entries([args.scene], args.size, disk=True)
    if entry.is_sequence:
        raise ValueError(f"sweep needs a single-frame scene; {entry.name!r} is a sequence.")
    s, hsh = entry.frames[0], entry.hashes[0]
    s_t = s
    if args.timing_size:  # fast-path frames timed at this size (the budget's 1920x1080)
        (te,) = hz.catalogue_entries([args.scene], args.timing_size, disk=True)
        s_t = te.frames[0]
    store = hz.Store(args.out, fresh=args.fresh)
    extra = renderers.resolve(args.renderer or []).values()
    points = sweep_points(factors, extra)
    # Over processes (jax.distributed): point i is computed by process i mod P, each render
    # kept in its process; the units meet in the store (a shared folder), and process 0
    # writes the outputs once every process has passed the barrier.
    me, n_proc = jax.process_index(), jax.process_count()
    mine = [p for i, p in enumerate(points) if i % n_proc == me]
    results = []
    for point in hz.progress(mine, args.progress, "sweep", len(mine)):
        key = _sweep_key(hsh, point.config, args)
        got = store.get(f"sweep-{point.label}", key)
        if got is None:
            with reference.process_local() if n_proc > 1 else contextlib.nullcontext():
                got = _sweep_point(store, key, point, s, s_t, hsh, args)
        results.append(got)
    if n_proc > 1:
        reference.barrier("sweep")
        results = [store.get(f"sweep-{p.label}", _sweep_key(hsh, p.config, args)) for p in points]
        if me != 0:
            return 0
    # Fronts only among points timed at the same size (with --timing-size the reference's
    # points are timed at --size, so their times are not comparable and stay off the front).
    size_t = [s_t.camera.width, s_t.camera.height]
    t = [
        r["timing"]["frame_ms"]
        if r.get("timing") and r["timing"].get("size", size_t) == size_t
        else np.nan
        for r in results
    ]
    disk = getattr(s, "disk", None) is not None
    for stat in ("p99", "max", "disk_p99") if disk else ("p99", "max"):
        if stat == "disk_p99":
            e = [_disk_p99(r) for r in results]
        else:
            e = [(r["summary"] or {}).get("error_rad", {}).get("all", {}).get(stat)
                 if r.get("summary") else None for r in results]  # fmt: skip
            e = [np.nan if v is None else v for v in e]
        front = metrics.pareto_front(t, e)
        for r, f in zip(results, front, strict=True):
            r[f"pareto_{stat}"] = bool(f)
    rows = [
        hz.flat_row(
            {
                "label": r["label"],
                "family": r["family"],
                "factor": r["factor"],
                "value": r["value"],
                "frame_ms": (r.get("timing") or {}).get("frame_ms"),
                "pareto_p99": r["pareto_p99"],
                "pareto_max": r["pareto_max"],
                "refused": r.get("refused") or "",
            },
            r["summary"],
        )
        for r in results
    ]
    out = {
        "format_version": hz.FORMAT_VERSION,
        "scene": entry.name,
        "scene_hash": hsh,
        "width": s.camera.width,
        "height": s.camera.height,
        "timing_width": s_t.camera.width,
        "timing_height": s_t.camera.height,
        "points": results,
        "pareto_p99": [r["label"] for r in results if r["pareto_p99"]],
        "pareto_max": [r["label"] for r in results if r["pareto_max"]],
    }
    if disk:
        out["pareto_disk_p99"] = [r["label"] for r in results if r["pareto_disk_p99"]]
    write_results(args.out, "sweep", out, rows, say=False)
    for r, res in zip(rows, results, strict=True):
        mark = "*" if r["pareto_p99"] else " "
        if r["refused"]:
            print(f"  {r['label']:34s} not supported: {r['refused']}")
            continue
        dk = f"  disk k=0 |dr|/r p99 {fmt(_disk_p99(res))}" if disk else ""
        print(
            f"{mark} {r['label']:34s} {r['frame_ms']:9.2f} ms  p99 {fmt(r['err_all_p99'])}"
            f"  max {fmt(r['err_all_max'])}  misclassified {r['misclassified']}{dk}"
        )
    print(
        f"* = on the (time, p99) Pareto front. {store.computed} computed, {store.reused} "
        f"reused; wrote {args.out}/sweep.json, sweep.csv"
    )
    return 0
