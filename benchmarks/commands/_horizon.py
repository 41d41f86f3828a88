"""`horizon [--max-k K] [--frames F] [--disk]`: error, misclassification and blockiness at
r = R(1 +- 10^-k), k = 1..K, for canonic and rain observers (and rain at r = R exactly); the
apparent shadow radius along a radial free fall from 6 R to 1.6 R and its jitter against the
reference. horizon.json, horizon.csv, shadow.csv.

With --disk (issue 34), the same points with a thin disk in every frame (`HORIZON_DISK`, the
observer `DISK_LATITUDE_DEG` above its plane), each judged by crossing order as compare
judges disk scenes (`harness._disk_metrics`: |dr|/r, azimuth and g by band, the visible
order's confusion, flux per order, the disk image's CIEDE2000): horizon-disk.json and
horizon-disk.csv; no trajectory (the shadow is the sky's)."""

import itertools
import math
import os

import numpy as np

import scene as sc

from .. import renderers
from ..harness import _catalogue as cat
from ..harness import _core as hz
from ..harness import _metrics as metrics
from ..harness._compare import fmt
from ..harness._output import write_results

# --disk: the disk of the catalogue's views near the hole (3-20 R, opaque, crossings k <= 2),
# seen from 10 deg above its plane: near r = R a static observer's whole exterior, the disk
# with it, lies in the cap it looks at; a raindrop's wide field holds the disk's near side
HORIZON_DISK = {"r_inner": 3.0, "r_outer": 20.0}
DISK_LATITUDE_DEG = 10.0


def horizon_scene(kind, r, size, R=1.0, disk=False):
    """The horizon sweep's scene for an observer kind at r: canonic observers look straight
    out at the sky's cap, of half-angle asin(b_c sqrt|h|/r) (the field fits it to 1.2 cap
    diameters); rain observers keep the default scene's view. disk: with `HORIZON_DISK`, the
    observer `DISK_LATITUDE_DEG` above its plane, the frame named "disk/<kind>-r<r>"."""
    w, h = size
    if sc.radial_kind(kind) is sc.CANONIC:
        hr = abs(sc.h(r, R))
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
    if disk:
        data["disk"] = dict(HORIZON_DISK)
        data["observer"]["theta_deg"] = DISK_LATITUDE_DEG
    return data, sc.from_dict(data, name=("disk/" if disk else "") + f"{kind}-r{r!r}")


def run(args) -> int:
    cfgs = hz.resolve_renderers(args)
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
    disk = args.disk
    for kind, x in hz.progress(units, args.progress, "horizon", len(units)):
        data, s = horizon_scene(kind, 1.0 + x, args.size, disk=disk)
        hsh = cat.scene_hash(data, s.sky.texture)
        for name, cfg in cfgs.items():
            r = hz.compare_frame(store, s, hsh, name, cfg, args.band, cache)
            blk_key = {"cmd": "blockiness", "scene_hash": hsh, "renderer": hz.unit_identity(cfg)}
            blk = store.get(f"blockiness-{name}-{s.name}", blk_key)
            if blk is None:
                blk = store.put(
                    f"blockiness-{name}-{s.name}", blk_key, {"blockiness": _blockiness(cfg, s)}
                )
            results.append(dict(r, observer=kind, r_over_R_minus_1=x, blockiness=blk["blockiness"]))
    traj = None if disk else _shadow_trajectory(cfgs, args, store, cache)
    rows = []
    for r in results:
        summ = r["summary"]
        row = hz.flat_row(
            {
                "observer": r["observer"],
                "r_over_R_minus_1": r["r_over_R_minus_1"],
                "config": r["config_name"],
                "renderer_version": r["renderer"]["version"],
                "refused": r["refused"],
                "error": r["error"],
            },
            summ,
        )
        if summ:
            row["misclassified_fraction"] = summ["misclassified"] / summ["pixels"]
        for k, v in r["blockiness"].items():
            row[f"block_{k}"] = v
        rows.append(row)
    out = {
        "format_version": hz.FORMAT_VERSION,
        "width": args.size[0],
        "height": args.size[1],
        "points": results,
    }
    if disk:
        out["disk"] = dict(HORIZON_DISK, theta_deg=DISK_LATITUDE_DEG)
        write_results(args.out, "horizon-disk", out, rows, say=False)
        for row in rows:
            print(_disk_line(row))
        print(f"wrote {args.out}/horizon-disk.json, horizon-disk.csv")
        return 0
    out["shadow_trajectory"] = traj
    write_results(args.out, "horizon", out, rows, tables={"shadow.csv": traj["frames"]},
                  say=False)  # fmt: skip
    for row in rows:
        print(
            f"{row['observer']:8s} r/R-1 = {row['r_over_R_minus_1']:+.0e} {row['config']:8s} "
            + (
                f"not supported, {row['refused'][:50]}"
                if row.get("refused")
                else f"ERROR {row['error'][:60]}"
                if row.get("error")
                else f"median {fmt(row.get('err_all_median'))} p99 {fmt(row.get('err_all_p99'))} "
                f"misclassified {row.get('misclassified')}  blockiness "
                f"{fmt(row.get('block_pixels_per_sample_p99'))} px/sample"
            )
        )
    for name, j in traj["jitter"].items():
        print(f"shadow jitter {name}: {j}")
    print(f"wrote {args.out}/horizon.json, horizon.csv, shadow.csv")
    return 0


def _disk_line(row) -> str:
    """One printed line of `horizon --disk`: per order k, |dr|/r's median and p99 over the
    pixels both put on the disk, and its hit mismatches; the visible order's confusion."""
    head = f"{row['observer']:8s} r/R-1 = {row['r_over_R_minus_1']:+.0e} {row['config']:8s} "
    if row.get("refused"):
        return head + f"not supported, {row['refused'][:60]}"
    if row.get("error"):
        return head + f"ERROR {row['error'][:60]}"
    parts = []
    for k in itertools.count():  # the orders the row scores (the disk's max_order + 1)
        p = f"disk_k{k}_"
        if p + "hit_mismatch" not in row:
            break
        parts.append(f"k{k} |dr|/r median {fmt(row.get(p + 'radius_rel_all_median'))} p99 "
                         f"{fmt(row.get(p + 'radius_rel_all_p99'))} hit mismatches "
                         f"{row[p + 'hit_mismatch']}")  # fmt: skip
    if not parts:
        return head + "no crossings scored (colour only)"
    return head + "  ".join(parts) + f"  order mismatches {row.get('disk_order_mismatch')}"


def _shadow_trajectory(cfgs, args, store, cache):
    """The apparent shadow along a smooth radial free fall from rest at r = 6 R (exact
    cycloid, equal proper-time steps until r = 1.6 R), camera toward the centre: its
    radius per frame for the reference and each configuration, and the jitter."""
    r0, r1, n = 6.0, 1.6, args.frames
    eta = np.linspace(0.0, np.arccos(2 * r1 / r0 - 1), n)  # r = r0 (1 + cos eta) / 2
    radii = r0 * (1 + np.cos(eta)) / 2
    w, h = args.trajectory_size or args.size
    frames = []
    notes = {}  # renderer -> why its series has gaps (first frame that failed)
    series = {"reference": []} | {k: [] for k in cfgs}
    for i, r in enumerate(radii):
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
            "renderers": {k: renderers.identity(c) for k, c in cfgs.items()},
        }
        got = store.get(f"shadow-{i}", key)
        if got is None:
            vals = {
                "reference": metrics.shadow_radius_px(
                    hz.reference_result(s, hsh, cache_dir=cache).status
                )
            }
            for name, rend in cfgs.items():
                res, refused, error = renderers.render_frame(rend, s)
                vals[name] = None if res is None else metrics.shadow_radius_px(res.status)
                if res is None:
                    notes.setdefault(name, f"frame {i}: " + (refused or f"ERROR {error}"))
            got = store.put(f"shadow-{i}", key, {"radius_px": vals})
        for k, v in got["radius_px"].items():
            series[k].append(v)
            row[f"shadow_radius_px_{k}"] = v
        frames.append(row)
    jit = {}
    for k in cfgs:
        ok = [i for i, v in enumerate(series[k]) if v is not None]
        if len(ok) == len(series[k]):
            jit[k] = metrics.jitter(series[k], series["reference"])
        else:
            jit[k] = {"frames": len(ok), "not_measured": notes.get(k, "frames missing")}
    return {
        "r_start": r0,
        "r_end": r1,
        "width": w,
        "height": h,
        "fov_deg": 120.0,
        "frames": frames,
        "jitter": jit,
    }


def _blockiness(rend, s) -> dict:
    """The renderer's blockiness on frame s (`metrics.blockiness`) from its
    `table_coordinate(scene)`; "not_measured" with the reason when it has none or fails."""
    coord_of = getattr(rend, "table_coordinate", None)
    if not callable(coord_of):
        return {"not_measured": "the renderer exposes no table_coordinate(scene)"}
    res, refused, error = renderers.render_frame(rend, s)
    if res is None:
        return {"refused": refused} if refused else {"not_measured": f"ERROR {error}"}
    try:
        coord = np.asarray(coord_of(s))
    except ValueError as err:
        return {"refused": str(err)}
    return metrics.blockiness(coord, np.asarray(res.status) == 0)
