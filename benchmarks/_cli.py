"""`python -m benchmarks <command>`: the harness (README, "Benchmark harness").

Commands: scenes, render, compare, sweep, horizon, geodesics, timing, regress. Every command writes
JSON (with provenance) and CSV under --out; every finished unit of work is stored atomically
under <out>/results/ and reused by a rerun (resume; --fresh recomputes). Ctrl-C keeps what
is finished. Exit codes: 0 done, 1 regression found, 2 bad input, 130 interrupted."""

import argparse
import contextlib
import dataclasses
import math
import os
import sys
import time

BUDGET_MS = 16.0  # the thesis's real-time frame budget (60 fps)
DEFAULT_CONFIGS = ("thesis", "sigma")


def _size(text):
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"size must be WIDTHxHEIGHT with positive integers, e.g. 640x360; got {text!r}."
        ) from None
    if w < 1 or h < 1:
        raise argparse.ArgumentTypeError(f"size must be positive, got {text!r}.")
    return w, h


def _positive_int(text):
    try:
        v = int(text)
    except ValueError:
        v = 0
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}.")
    return v


def _progress(it, enabled, desc, total=None):
    if not enabled:
        return it
    from tqdm.auto import tqdm

    return tqdm(it, desc=desc, total=total, unit="unit", leave=False)


def _configs(names, overrides):
    """Resolve configuration names (checked before any work) and apply --set overrides."""
    import fastpath

    known = fastpath.configurations()
    out = {}
    for n in names:
        if n not in known:
            raise ValueError(f"unknown fast-path configuration {n!r}; known: {sorted(known)}.")
        out[n] = known[n]
    for item in overrides or ():
        name, _, rest = item.partition(".")
        field, eq, value = rest.partition("=")
        if not eq or name not in out:
            raise ValueError(
                f"--set takes CONFIG.FIELD=VALUE for a configuration being run "
                f"({sorted(out)}), got {item!r}."
            )
        fields = {f.name: f for f in dataclasses.fields(fastpath.FastConfig)}
        if field not in fields:
            raise ValueError(
                f"--set {item!r}: FastConfig has no field {field!r}; {sorted(fields)}."
            )
        cur = getattr(out[name], field)
        out[name] = dataclasses.replace(out[name], **{field: _parse_value(item, value, cur)})
    return out


def _parse_value(item, value, current):
    try:
        if isinstance(current, bool):
            raise ValueError
        if isinstance(current, int):
            return int(value)
        if isinstance(current, float):
            v = value.replace(" ", "")
            if v.startswith("pi/"):
                return math.pi / float(v[3:])
            return float(v)
        return value
    except ValueError:
        raise ValueError(
            f"--set {item!r}: {value!r} is not a valid {type(current).__name__}."
        ) from None


def _entries(scene_args, size):
    from . import _catalogue as cat

    names = scene_args or cat.names()
    w, h = size if size else (None, None)
    return [cat.load(n, width=w, height=h) for n in names]


def _frames(entries):
    for e in entries:
        for i, s in enumerate(e.frames):
            yield e, i, s, e.hashes[i]


# ---------------------------------------------------------------------------------------
def cmd_scenes(args):
    from . import _catalogue as cat

    for n in cat.names():
        e = cat.load(n)
        seq = f" ({len(e.frames)} frames over {e.field})" if e.is_sequence else ""
        print(f"{n:18s}{seq}\n    {e.description}")
    return 0


def file_stem(frame_name: str) -> str:
    """A frame's name as a file stem: "fall-crossing[4]" -> "fall-crossing-4"."""
    return frame_name.replace("[", "-").replace("]", "")


def cmd_render(args):
    import numpy as np

    import reference
    from scene._io import status_image, write_image

    from . import _harness as hz

    entries = _entries([args.scene], args.size)
    cfgs = None if args.renderer == "reference" else _configs([args.config], args.set)
    prov = hz_provenance()
    for e, _i, s, hsh in _frames(entries):
        t0 = time.perf_counter()
        if cfgs is None:
            res = reference.render(s, progress=args.progress)
            label, refused = "reference", None
        else:
            label, cfg = next(iter(cfgs.items()))
            res, refused = hz.fast_result(s, cfg)
        dt = time.perf_counter() - t0
        d = os.path.join(args.out, file_stem(s.name))
        info = {
            "scene": e.name,
            "frame": s.name,
            "scene_hash": hsh,
            "renderer": args.renderer,
            "config_name": label,
            "seconds_including_compile": dt,
            "refused": refused,
            "provenance": prov,
            "format_version": hz.FORMAT_VERSION,
        }
        if res is not None:
            write_image(os.path.join(d, "image.exr"), np.asarray(res.colour))
            write_image(os.path.join(d, "image.png"), np.asarray(res.colour))
            write_image(os.path.join(d, "status.png"), status_image(np.asarray(res.status)))
            info["status_counts"] = res.counts()
        hz.write_json(os.path.join(d, "render.json"), info)
        print(f"{s.name}: {label} {refused or res.counts()} ({dt:.1f} s) -> {d}")
    return 0


def hz_provenance():
    from ._timing import provenance

    return provenance()


def _write_render(d, fn, res):
    """A render's linear colour (EXR) and status codes (EXR, float) under d."""
    import numpy as np

    from scene._io import write_image

    write_image(os.path.join(d, f"{fn}.exr"), np.asarray(res.colour))
    write_image(os.path.join(d, f"{fn}.png"), np.asarray(res.colour))  # sRGB by colour-science
    write_image(
        os.path.join(d, f"{fn}.status.exr"),
        np.asarray(res.status, np.float32),
        channels=("status",),
    )


def compare_frame(store, s, hsh, name, cfg, band, cache, maps_dir=None, images_dir=None):
    """One (frame, configuration) comparison against the reference, stored (or reused).
    maps_dir: write the EXR error map; images_dir: also both renders (linear EXR) and their
    status maps, for figures."""
    from . import _harness as hz
    from . import _metrics as metrics

    key = {
        "cmd": "compare",
        "scene_hash": hsh,
        "frame": s.name,
        "config": hz.config_dict(cfg),
        "band": band,
    }
    fn = file_stem(s.name)
    got = store.get(f"{name}-{s.name}", key)
    want = images_dir and not os.path.isfile(os.path.join(images_dir, "reference", f"{fn}.exr"))
    if got is not None and not want:
        return got
    ref = hz.reference_result(s, hsh, cache_dir=cache)
    fast, refused = hz.fast_result(s, cfg)
    if images_dir:
        _write_render(os.path.join(images_dir, "reference"), fn, ref)
        if fast is not None:
            _write_render(os.path.join(images_dir, name), fn, fast)
    if got is not None:
        return got
    summary = None
    if fast is not None:
        summary, maps = metrics.compare(ref, fast, band=band)
        if maps_dir:
            from scene._io import write_image

            img, chans = metrics.error_image(maps)
            write_image(
                os.path.join(maps_dir, name, f"{fn}.exr"),
                img,
                channels=chans,
                metadata={"scene": s.name, "scene_hash": hsh, "config": name},
            )
    obj = {
        "frame": s.name,
        "scene_hash": hsh,
        "config_name": name,
        "config": hz.config_dict(cfg),
        "refused": refused,
        "summary": summary,
        "file_stem": fn,
        # angle per pixel at the image centre (vertical): converts rad to pixels in figures
        "pixel_rad": 2 * math.tan(math.radians(float(s.camera.fov_deg)) / 2) / s.camera.height,
    }
    return store.put(f"{name}-{s.name}", key, obj)


def cmd_compare(args):
    from . import _harness as hz

    cfgs = _configs(args.config or DEFAULT_CONFIGS, args.set)
    entries = _entries(args.scene, args.size)
    store = hz.Store(args.out, fresh=args.fresh)
    cache = os.path.join(args.out, "reference-cache")
    units = [(e, s, h, n, c) for e, _, s, h in _frames(entries) for n, c in cfgs.items()]
    results = []
    for e, s, h, n, c in _progress(units, args.progress, "compare", len(units)):
        r = compare_frame(
            store,
            s,
            h,
            n,
            c,
            args.band,
            cache,
            os.path.join(args.out, "maps"),
            os.path.join(args.out, "images") if args.images else None,
        )
        results.append(dict(r, scene=e.name))
    rows = [
        hz.flat_row(
            {
                "scene": r["scene"],
                "frame": r["frame"],
                "config": r["config_name"],
                "refused": r["refused"],
            },
            r["summary"],
        )
        for r in results
    ]
    out = {"provenance": hz_provenance(), "format_version": hz.FORMAT_VERSION, "results": results}
    hz.write_json(os.path.join(args.out, "compare.json"), out)
    hz.write_csv(os.path.join(args.out, "compare.csv"), rows)
    _print_table(rows)
    print(
        f"{store.computed} computed, {store.reused} reused; wrote {args.out}/compare.json, "
        "compare.csv, maps/"
    )
    return 0


def _fmt(v):
    if v is None or v == "":
        return "-"
    if isinstance(v, float):
        return f"{v:.1e}"
    return str(v)


def _print_table(rows):
    cols = (
        "frame",
        "config",
        "err_all_median",
        "err_all_p99",
        "err_all_max",
        "err_edge_p99",
        "misclassified",
        "dE2000_p99",
    )
    print("  ".join(f"{c:>14s}" for c in cols))
    for r in rows:
        if r.get("refused"):
            print(f"{r['frame']:>14s}  {r['config']:>14s}  refused: {r['refused'][:60]}")
            continue
        print("  ".join(f"{_fmt(r.get(c)):>14s}" for c in cols))


# ---------------------------------------------------------------------------------------
def sweep_points(factors):
    """The work-precision points: one factor at a time around "thesis" and around "sigma",
    the per-pixel "exact" variant, and the reference's ODE formulation against rtol.
    Returns [(label, family, factor, value, config)]."""
    import fastpath
    from reference import ReferenceConfig

    th = fastpath.configurations()["thesis"]
    sg = fastpath.configurations()["sigma"]
    R = dataclasses.replace
    pts = [("thesis", "thesis", "base", "", th), ("sigma", "sigma", "base", "", sg)]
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
    for f in factors:
        if f == "exact":
            pts.append(("exact", "exact", "exact", "", fastpath.configurations()["exact"]))
        elif f == "rtol":
            for rt in (1e-4, 1e-6, 1e-8, 1e-10):
                cfg = ReferenceConfig(formulation="kerr_schild", rtol=rt, atol=rt)
                pts.append((f"reference-kerr_schild-rtol{rt:.0e}", "reference", "rtol", rt, cfg))
        else:
            for fam, base, values in grid[f]:
                for v in values:
                    label = f"{fam}-{f}={v:.4g}" if isinstance(v, float) else f"{fam}-{f}={v}"
                    pts.append((label, fam, f, v, R(base, **{f: v})))
    return pts


SWEEP_FACTORS = (
    "table_size",
    "step",
    "scheme",
    "root",
    "interp",
    "grading",
    "dtype",
    "exact",
    "rtol",
)


def _sweep_key(hsh, cfg, args) -> dict:
    from . import _harness as hz

    return {
        "cmd": "sweep",
        "scene_hash": hsh,
        "config": hz.config_dict(cfg),
        "repeats": args.repeats,
        "timing_size": args.timing_size,
    }


def _sweep_point(store, key, point, s, s_t, hsh, args) -> dict:
    """One sweep point measured (timing and errors against the reference) and stored."""
    import reference

    from . import _harness as hz
    from . import _metrics as metrics
    from ._timing import time_calls, time_frame

    label, fam, factor, value, cfg = point
    truth = hz.reference_result(s, hsh, cache_dir=os.path.join(args.out, "reference-cache"))
    if fam == "reference":
        t = time_calls(lambda cfg=cfg: reference.render(s, cfg), max(1, args.repeats // 2))
        res = t["result"]
        timing = {
            "frame_ms": 1e3 * t["warm_median_s"],
            "first_call_s": t["first_call_s"],
            "size": [s.camera.width, s.camera.height],
        }
    else:
        reps = 1 if cfg.table == "exact" else args.repeats  # 23 s a 1080p frame
        timing = time_frame(s_t, cfg, reps)
        timing["size"] = [s_t.camera.width, s_t.camera.height]
        res, _ = hz.fast_result(s, cfg)
    summary, _ = metrics.compare(truth, res, band=args.band)
    return store.put(
        f"sweep-{label}",
        key,
        {
            "label": label,
            "family": fam,
            "factor": factor,
            "value": value,
            "config": hz.config_dict(cfg),
            "timing": timing,
            "summary": summary,
        },
    )


def cmd_sweep(args):
    import jax
    import numpy as np

    from reference import _shard

    from . import _harness as hz
    from . import _metrics as metrics

    factors = args.factors.split(",") if args.factors else list(SWEEP_FACTORS)
    bad = [f for f in factors if f not in SWEEP_FACTORS]
    if bad:
        raise ValueError(f"unknown sweep factor(s) {bad}; known: {list(SWEEP_FACTORS)}.")
    (entry,) = _entries([args.scene], args.size)
    if entry.is_sequence:
        raise ValueError(f"sweep needs a single-frame scene; {entry.name!r} is a sequence.")
    s, hsh = entry.frames[0], entry.hashes[0]
    s_t = s
    if args.timing_size:  # fast-path frames timed at this size (the budget's 1920x1080)
        (te,) = _entries([args.scene], args.timing_size)
        s_t = te.frames[0]
    store = hz.Store(args.out, fresh=args.fresh)
    points = sweep_points(factors)
    # Over processes (jax.distributed): point i is computed by process i mod P, each render
    # kept in its process; the units meet in the store (a shared folder), and process 0
    # writes the outputs once every process has passed the barrier.
    me, n_proc = jax.process_index(), jax.process_count()
    mine = [p for i, p in enumerate(points) if i % n_proc == me]
    results = []
    for label, fam, factor, value, cfg in _progress(mine, args.progress, "sweep", len(mine)):
        key = _sweep_key(hsh, cfg, args)
        got = store.get(f"sweep-{label}", key)
        if got is None:
            with _shard.process_local() if n_proc > 1 else contextlib.nullcontext():
                got = _sweep_point(store, key, (label, fam, factor, value, cfg), s, s_t, hsh, args)
        results.append(got)
    if n_proc > 1:
        _shard.barrier("sweep")
        results = [store.get(f"sweep-{p[0]}", _sweep_key(hsh, p[4], args)) for p in points]
        if me != 0:
            return 0
    # Fronts only among points timed at the same size (with --timing-size the reference's
    # points are timed at --size, so their times are not comparable and stay off the front).
    size_t = [s_t.camera.width, s_t.camera.height]
    t = [
        r["timing"]["frame_ms"] if r["timing"].get("size", size_t) == size_t else np.nan
        for r in results
    ]
    for stat in ("p99", "max"):
        e = [r["summary"]["error_rad"]["all"][stat] for r in results]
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
                "frame_ms": r["timing"]["frame_ms"],
                "pareto_p99": r["pareto_p99"],
                "pareto_max": r["pareto_max"],
            },
            r["summary"],
        )
        for r in results
    ]
    out = {
        "provenance": hz_provenance(),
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
    hz.write_json(os.path.join(args.out, "sweep.json"), out)
    hz.write_csv(os.path.join(args.out, "sweep.csv"), rows)
    for r in rows:
        mark = "*" if r["pareto_p99"] else " "
        print(
            f"{mark} {r['label']:34s} {r['frame_ms']:9.2f} ms  p99 {_fmt(r['err_all_p99'])}"
            f"  max {_fmt(r['err_all_max'])}  misclassified {r['misclassified']}"
        )
    print(
        f"* = on the (time, p99) Pareto front. {store.computed} computed, {store.reused} "
        f"reused; wrote {args.out}/sweep.json, sweep.csv"
    )
    return 0


# ---------------------------------------------------------------------------------------
def horizon_scene(kind, r, size, R=1.0):
    """The horizon sweep's scene for an observer kind at r: canonic observers look straight
    out at the sky's cap, of half-angle asin(b_c sqrt|h|/r) (the field fits it to 1.2 cap
    diameters); rain observers keep the default scene's view."""
    import scene as sc

    w, h = size
    if kind == "canonic":
        hr = abs(1.0 - R / r)
        cap = math.asin(min(1.0, sc.critical_impact(R) * math.sqrt(hr) / r))
        fov = min(120.0, max(1e-3, math.degrees(2.4 * cap)))
        cam = {"width": w, "height": h, "fov_deg": fov, "yaw_deg": 180.0}
    else:
        cam = {"width": w, "height": h, "fov_deg": 90.0, "yaw_deg": 20.0, "pitch_deg": 5.0}
    data = {
        "spacetime": {"R": R},
        "sky": {"r_sphere": 50.0},
        "observer": {"kind": kind, "r": r},
        "camera": cam,
    }
    return data, sc.from_dict(data, name=f"{kind}-r{r!r}")


def cmd_horizon(args):
    import numpy as np

    import fastpath

    from . import _catalogue as cat
    from . import _harness as hz
    from . import _metrics as metrics

    cfgs = _configs(args.config or DEFAULT_CONFIGS, args.set)
    eps = [10.0**-k for k in range(1, args.max_k + 1)]
    store = hz.Store(args.out, fresh=args.fresh)
    cache = os.path.join(args.out, "reference-cache")
    units = []
    for kind in ("canonic", "rain"):
        for side in (+1, -1):
            for e in eps:
                units.append((kind, side * e))
    units.append(("rain", 0.0))  # r = R exactly: regular for the falling observer
    results = []
    for kind, x in _progress(units, args.progress, "horizon", len(units)):
        data, s = horizon_scene(kind, 1.0 + x, args.size)
        hsh = cat.scene_hash(data, s.sky.texture)
        for name, cfg in cfgs.items():
            r = compare_frame(store, s, hsh, name, cfg, args.band, cache)
            blk_key = {"cmd": "blockiness", "scene_hash": hsh, "config": hz.config_dict(cfg)}
            blk = store.get(f"blockiness-{name}-{s.name}", blk_key)
            if blk is None:
                try:
                    coord = np.asarray(fastpath.table_coordinate(s, cfg))
                    fast, _ = hz.fast_result(s, cfg)
                    b = metrics.blockiness(coord, np.asarray(fast.status) == 0)
                except ValueError as err:
                    b = {"refused": str(err)}
                blk = store.put(f"blockiness-{name}-{s.name}", blk_key, {"blockiness": b})
            results.append(dict(r, observer=kind, r_over_R_minus_1=x, blockiness=blk["blockiness"]))
    traj = _shadow_trajectory(cfgs, args, store, cache)
    rows = []
    for r in results:
        summ = r["summary"]
        row = hz.flat_row(
            {
                "observer": r["observer"],
                "r_over_R_minus_1": r["r_over_R_minus_1"],
                "config": r["config_name"],
                "refused": r["refused"],
            },
            summ,
        )
        if summ:
            row["misclassified_fraction"] = summ["misclassified"] / summ["pixels"]
        for k, v in r["blockiness"].items():
            row[f"block_{k}"] = v
        rows.append(row)
    out = {
        "provenance": hz_provenance(),
        "format_version": hz.FORMAT_VERSION,
        "width": args.size[0],
        "height": args.size[1],
        "points": results,
        "shadow_trajectory": traj,
    }
    hz.write_json(os.path.join(args.out, "horizon.json"), out)
    hz.write_csv(os.path.join(args.out, "horizon.csv"), rows)
    hz.write_csv(os.path.join(args.out, "shadow.csv"), traj["frames"])
    for row in rows:
        print(
            f"{row['observer']:8s} r/R-1 = {row['r_over_R_minus_1']:+.0e} {row['config']:8s} "
            + (
                f"refused: {row['refused'][:50]}"
                if row.get("refused")
                else f"median {_fmt(row.get('err_all_median'))} p99 {_fmt(row.get('err_all_p99'))} "
                f"misclassified {row.get('misclassified')}  blockiness "
                f"{_fmt(row.get('block_pixels_per_sample_p99'))} px/sample"
            )
        )
    for name, j in traj["jitter"].items():
        print(f"shadow jitter {name}: {j}")
    print(f"wrote {args.out}/horizon.json, horizon.csv, shadow.csv")
    return 0


def _shadow_trajectory(cfgs, args, store, cache):
    """The apparent shadow along a smooth radial free fall from rest at r = 6 R (exact
    cycloid, equal proper-time steps until r = 1.6 R), camera toward the centre: its
    radius per frame for the reference and each configuration, and the jitter."""
    import numpy as np

    import fastpath
    import scene as sc

    from . import _catalogue as cat
    from . import _harness as hz
    from . import _metrics as metrics

    r0, r1, n = 6.0, 1.6, args.frames
    eta = np.linspace(0.0, np.arccos(2 * r1 / r0 - 1), n)  # r = r0 (1 + cos eta) / 2
    rs = r0 * (1 + np.cos(eta)) / 2
    w, h = args.trajectory_size or args.size
    frames = []
    series = {"reference": []} | {k: [] for k in cfgs}
    for i, r in enumerate(rs):
        data = {
            "sky": {"r_sphere": 50.0},
            "observer": {"kind": "fall", "r": float(r), "r_start": r0},
            "camera": {"width": w, "height": h, "fov_deg": 120.0},
        }
        s = sc.from_dict(data, name=f"fall-{i}")
        hsh = cat.scene_hash(data, s.sky.texture)
        row = {"frame": i, "r": float(r)}
        key = {
            "cmd": "shadow",
            "scene_hash": hsh,
            "configs": {k: hz.config_dict(c) for k, c in cfgs.items()},
        }
        got = store.get(f"shadow-{i}", key)
        if got is None:
            vals = {
                "reference": metrics.shadow_radius_px(
                    hz.reference_result(s, hsh, cache_dir=cache).status
                )
            }
            for name, cfg in cfgs.items():
                vals[name] = metrics.shadow_radius_px(np.asarray(fastpath.render(s, cfg).status))
            got = store.put(f"shadow-{i}", key, {"radius_px": vals})
        for k, v in got["radius_px"].items():
            series[k].append(v)
            row[f"shadow_radius_px_{k}"] = v
        frames.append(row)
    jit = {k: metrics.jitter(series[k], series["reference"]) for k in cfgs}
    return {
        "r_start": r0,
        "r_end": r1,
        "width": w,
        "height": h,
        "fov_deg": 120.0,
        "frames": frames,
        "jitter": jit,
    }


# ---------------------------------------------------------------------------------------
GEODESIC_SCHEMES = (  # (label, scheme, steps per pi): the thesis's three at pi/100, and finer
    ("verlet pi/100", "verlet", 100),
    ("rk2 pi/100", "rk2", 100),
    ("rk4 pi/100", "rk4", 100),
    ("rk4 pi/400", "rk4", 400),
)


def cmd_geodesics(args):
    """The thesis's Fig. 4.2: |u_scheme - u_exact| along typical geodesics of the canonic
    observer at r_obs, from phi = 0 until the exact ray leaves [1/r_sphere, 1/R]."""
    import jax.numpy as jnp
    import numpy as np

    import fastpath
    import reference
    from fastpath._table import initial_data

    from . import _harness as hz

    if not args.r_obs > 1.0:
        raise ValueError(
            f"--r-obs must be > R = 1 (the canonic table's observer), got {args.r_obs}."
        )
    try:
        psis = [float(x) for x in args.psi_deg.split(",")]
    except ValueError:
        raise ValueError(
            f"--psi-deg must be comma-separated degrees, got {args.psi_deg!r}."
        ) from None
    if any(not 0 < p < 180 for p in psis):
        raise ValueError(f"--psi-deg values must lie in (0, 180), got {psis}.")
    if not (args.r_sphere > 1.0 and args.r_sphere != args.r_obs):
        raise ValueError(
            f"--r-sphere must be > R = 1 and differ from --r-obs, got {args.r_sphere}."
        )
    if not (math.isfinite(args.max_phi_pi) and 0 < args.max_phi_pi <= 100):
        raise ValueError(f"--max-phi-pi must lie in (0, 100], got {args.max_phi_pi}.")
    u0, u_lo = 1.0 / args.r_obs, 1.0 / args.r_sphere
    fine = 400  # common grid: pi/400 (every scheme's nodes are a subset)
    rays, rows = [], []
    for psi in psis:
        _, v0, _, _ = initial_data(jnp.asarray(math.radians(psi)), args.r_obs, 1.0, False)
        n = int(args.max_phi_pi * fine)
        phi = np.arange(n + 1) * math.pi / fine
        truth = reference.orbit_u(phi, u0, float(v0), u_min=u_lo, u_max=1.0)
        ray = {"psi_deg": psi, "du0": float(v0), "phi": [], "u_exact": [], "error": {}}
        end = int(np.argmax(np.isnan(truth))) if np.isnan(truth).any() else n + 1
        for label, scheme, per_pi in GEODESIC_SCHEMES:
            stride = fine // per_pi
            m = (end - 1) // stride
            u = np.asarray(fastpath.orbit_path(u0, float(v0), math.pi / per_pi, m, scheme))
            err = np.abs(u - truth[: m * stride + 1 : stride])
            ray["error"][label] = {
                "phi": phi[: m * stride + 1 : stride].tolist(),
                "abs_error_u": err.tolist(),
                "max": float(err.max()),
            }
            rows.append(
                {
                    "psi_deg": psi,
                    "scheme": label,
                    "steps": m,
                    "max_abs_error_u": float(err.max()),
                    "final_abs_error_u": float(err[-1]),
                }
            )
        ray["phi"] = phi[:end].tolist()
        ray["u_exact"] = truth[:end].tolist()
        ray["ends"] = (
            "horizon" if end <= n and truth[end - 1] > 0.5 else "sphere" if end <= n else "max_phi"
        )
        rays.append(ray)
        print(
            f"psi {psi:6.2f} deg ({ray['ends']}): "
            + ", ".join(f"{k} max |du| {v['max']:.1e}" for k, v in ray["error"].items())
        )
    out = {
        "provenance": hz_provenance(),
        "format_version": hz.FORMAT_VERSION,
        "r_obs": args.r_obs,
        "r_sphere": args.r_sphere,
        "R": 1.0,
        "truth": "reference.orbit_u (diffrax Dopri8, rtol 1e-13)",
        "rays": rays,
    }
    hz.write_json(os.path.join(args.out, "geodesics.json"), out)
    hz.write_csv(os.path.join(args.out, "geodesics.csv"), rows)
    print(f"wrote {args.out}/geodesics.json, geodesics.csv")
    return 0


# ---------------------------------------------------------------------------------------
def cmd_timing(args):
    import fastpath

    from . import _harness as hz
    from ._timing import time_frame

    names = args.config or list(fastpath.configurations())
    cfgs = _configs(names, args.set)
    (entry,) = _entries([args.scene], args.size)
    s = entry.frames[0]
    prov = hz_provenance()
    rows, results = [], {}
    for name, cfg in _progress(list(cfgs.items()), args.progress, "timing", len(cfgs)):
        if cfg.table == "psi" and float(s.observer.r) == float(s.R):
            continue
        t = time_frame(s, cfg, args.repeats)
        t["within_budget"] = t["frame_ms"] <= BUDGET_MS
        results[name] = t
        rows.append({"config": name, **{k: v for k, v in t.items() if not k.endswith("runs_ms")}})
        print(
            f"{name:18s} table {t['table_build_ms']:7.2f} ms  per-pixel {t['shade_ms']:8.2f} ms"
            f"  frame {t['frame_ms']:8.2f} ms [p10 {t['frame_p10_ms']:.1f}, p90 "
            f"{t['frame_p90_ms']:.1f}] = {t['fps']:6.1f} fps "
            f"{'within' if t['within_budget'] else 'over'} {BUDGET_MS:g} ms "
            f"(first calls {t['shade_first_call_s']:.1f} s)"
        )
    out = {
        "provenance": prov,
        "format_version": hz.FORMAT_VERSION,
        "scene": entry.name,
        "scene_hash": entry.hashes[0],
        "width": s.camera.width,
        "height": s.camera.height,
        "budget_ms": BUDGET_MS,
        "configs": results,
    }
    hz.write_json(os.path.join(args.out, "timing.json"), out)
    hz.write_csv(os.path.join(args.out, "timing.csv"), rows)
    print(
        f"device {prov['device']} ({prov['device_kind']}, {prov['local_devices']} local "
        f"device(s)); wrote {args.out}/timing.json, timing.csv"
    )
    return 0


# ---------------------------------------------------------------------------------------
def cmd_regress(args):
    from . import _regress

    cfgs = _configs(args.config or DEFAULT_CONFIGS, args.set)
    failures, report = _regress.regress(
        cfgs,
        baselines=args.baselines,
        size=args.size,
        update=args.update,
        out=args.out,
        scenes=args.scene or None,
        progress=args.progress,
    )
    if args.update:
        print(f"baselines written to {args.baselines} ({len(report['frames'])} frames)")
        return 0
    for f in failures:
        print(f"REGRESSION {f}", file=sys.stderr)
    print(
        f"regress: {report['checked']} checks on {len(report['frames'])} frame x config; "
        f"{len(failures)} failure(s); report {args.out}/regress.json"
    )
    return 1 if failures else 0


# ---------------------------------------------------------------------------------------
def parser():
    ap = argparse.ArgumentParser(
        prog="python -m benchmarks",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = ap.add_subparsers(dest="cmd", required=True)

    def common(p, out, size=None, configs=True):
        p.add_argument("--out", default=f"reports/out/{out}", help="output folder")
        p.add_argument(
            "--size", type=_size, default=size, help="WIDTHxHEIGHT, overrides the scenes' own size"
        )
        p.add_argument("--no-progress", dest="progress", action="store_false")
        if configs:
            p.add_argument("--config", action="append", help="fast-path configuration (repeatable)")
            p.add_argument(
                "--set",
                action="append",
                metavar="CONFIG.FIELD=VALUE",
                help="override one field of a configuration (repeatable)",
            )

    p = sub.add_parser("scenes", help="list the scene catalogue")
    p.set_defaults(fn=cmd_scenes)

    p = sub.add_parser("render", help="render one scene (catalogue name or TOML file)")
    p.add_argument("scene")
    p.add_argument("--renderer", choices=("reference", "fast"), default="reference")
    common(p, "render", configs=False)
    p.add_argument("--config", default="sigma", help="fast-path configuration")
    p.add_argument("--set", action="append", metavar="CONFIG.FIELD=VALUE")
    p.set_defaults(fn=cmd_render)

    p = sub.add_parser("compare", help="fast path against the reference, per pixel")
    p.add_argument("scene", nargs="*", help="catalogue names or TOML files (default: all)")
    common(p, "compare")
    p.add_argument("--band", type=int, default=2, help="edge band width, pixels")
    p.add_argument("--fresh", action="store_true", help="recompute stored results")
    p.add_argument(
        "--images",
        action="store_true",
        help="also write both renders and status maps (EXR) under images/",
    )
    p.set_defaults(fn=cmd_compare)

    p = sub.add_parser("sweep", help="work-precision sweep and its Pareto front")
    p.add_argument("--scene", default="typical")
    common(p, "sweep", size=(320, 180), configs=False)
    p.add_argument("--factors", help=f"comma-separated subset of {','.join(SWEEP_FACTORS)}")
    p.add_argument(
        "--timing-size",
        type=_size,
        help="WxH at which fast-path frames are timed (default --size); the "
        "reference's points are timed at --size",
    )
    p.add_argument("--repeats", type=_positive_int, default=3)
    p.add_argument("--band", type=int, default=2)
    p.add_argument("--fresh", action="store_true")
    p.set_defaults(fn=cmd_sweep)

    p = sub.add_parser("horizon", help="errors against r/R - 1, blockiness, shadow jitter")
    common(p, "horizon", size=(160, 90))
    p.add_argument("--max-k", type=_positive_int, default=6, help="eps = 10^-1 .. 10^-k")
    p.add_argument("--frames", type=_positive_int, default=41, help="trajectory frames")
    p.add_argument("--trajectory-size", type=_size, help="WxH of the trajectory (default --size)")
    p.add_argument("--band", type=int, default=2)
    p.add_argument("--fresh", action="store_true")
    p.set_defaults(fn=cmd_horizon)

    p = sub.add_parser("geodesics", help="scheme errors along typical geodesics (Fig. 4.2)")
    p.add_argument("--out", default="reports/out/geodesics")
    p.add_argument("--r-obs", type=float, default=4.0)
    p.add_argument("--r-sphere", type=float, default=50.0)
    p.add_argument(
        "--psi-deg",
        default="30,34.5,60,120",
        help="angles to the direction of centre (deg); 34.5 winds near the edge",
    )
    p.add_argument("--max-phi-pi", type=float, default=6.0, help="phi range in units of pi")
    p.add_argument("--no-progress", dest="progress", action="store_false")
    p.set_defaults(fn=cmd_geodesics)

    p = sub.add_parser("timing", help="ms and fps per frame against the 16 ms budget")
    p.add_argument("--scene", default="typical")
    common(p, "timing", size=(1920, 1080))
    p.add_argument("--repeats", type=_positive_int, default=15)
    p.add_argument(
        "--cpu-devices",
        type=_positive_int,
        default=1,
        help="XLA CPU devices over which fastpath.frame splits a sigma frame's rows "
        "(default 1: XLA already spreads one device's loops over the cores, and a program "
        "that is not split, such as the thesis's frame, ran 25%% slower with 2 devices on "
        "the 2-core CPU; applies when this command starts JAX)",
    )
    p.set_defaults(fn=cmd_timing)

    p = sub.add_parser("regress", help="CI gate: recompute the baselines, fail on regressions")
    p.add_argument("scene", nargs="*", help="subset of the catalogue (default: all)")
    common(p, "regress")
    p.add_argument("--baselines", default=os.path.join(os.path.dirname(__file__), "baselines"))
    p.add_argument("--update", action="store_true", help="rewrite the baselines")
    p.set_defaults(fn=cmd_regress)
    return ap


def _cpu_devices(n):
    """Ask XLA CPU for n devices (it runs one device's program on one core; fastpath.frame
    splits its rows over the local devices). XLA reads the flag when JAX starts, so it is
    set only in a process that has not imported JAX yet (`python -m benchmarks timing`; not
    a caller's process); XLA_FLAGS already naming a count wins."""
    flags = os.environ.get("XLA_FLAGS", "")
    if n > 1 and "jax" not in sys.modules and "xla_force_host_platform_device_count" not in flags:
        os.environ["XLA_FLAGS"] = f"{flags} --xla_force_host_platform_device_count={n}".strip()


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    if getattr(args, "cpu_devices", None):
        _cpu_devices(args.cpu_devices)
    import jax

    jax.config.update("jax_enable_x64", True)  # program entry: before any array exists
    try:
        from reference import _shard

        _shard.initialize_from_env()  # jax.distributed when BH_COORDINATOR etc. are set
        return args.fn(args)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            f"\ninterrupted: finished results are kept under {getattr(args, 'out', '.')}; "
            "rerun the same command to resume.",
            file=sys.stderr,
        )
        return 130
