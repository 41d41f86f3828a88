"""`shift`: the frequency shift measured along the fall through the horizon (issue 20,
docs/physics.md §16).

- The catalogue's fall-doppler frames (or the --scene given) at --size: the reference and each
  --config rendered with the shift, compared (`_metrics.compare`: g's relative error by band,
  CIEDE2000 of the shifted renders), both renders' files written (`diskio.write_render`: the
  EXR linear, the PNG tone mapped) under <out>/images/<renderer>/<frame>/.
- g along the trajectory: the free fall from rest at r_start = 3 R, at radii from near rest
  to 0.1 R through r = R, for three viewing directions (backward, sideways, 60 deg from the
  direction of centre), one pixel each, from the reference and each configuration, against the
  closed form sqrt(h_s) / (E + d_forward u_r) (docs/physics.md §16).

Writes <out>/shift.json and shift.csv."""

import math
import os

import numpy as np

import diskio
import fastpath
import reference
import scene as sc
from scene import Status

from ..harness import _core as hz
from ..harness import _metrics as metrics
from ..harness._output import write_results

R_START = 3.0
R_SPHERE = 50.0
DIRECTIONS = {"backward": 180.0, "sideways": 90.0, "60 deg from centre": 60.0}  # yaw, deg


def closed_form_fall(r, d_forward, r_start=R_START, r_sphere=R_SPHERE):
    """g of a pixel at d_forward in free fall from rest at r_start, sphere at r_sphere:
    sqrt(h_s) / (E + d_forward u_r), E = sqrt(h(r_start)), u_r = -sqrt(1/r - 1/r_start)."""
    r = np.asarray(r, np.float64)
    E = math.sqrt(1.0 - 1.0 / r_start)
    u_r = -np.sqrt(np.maximum(1.0 / r - 1.0 / r_start, 0.0))
    return math.sqrt(1.0 - 1.0 / r_sphere) / (E + d_forward * u_r)


def _pixel(r, yaw):
    data = {
        "sky": {"r_sphere": R_SPHERE, "texture_width": 64, "shift": "doppler"},
        "observer": {"kind": "fall", "r": r, "r_start": R_START},
        "camera": {"width": 1, "height": 1, "fov_deg": 1.0, "yaw_deg": yaw},
    }
    return sc.from_dict(data, name=f"fall r={r} yaw={yaw}")


def trajectory_radii(points: int) -> tuple:
    """`points` radii from 2.9 R to 0.1 R (through r = R for an odd count >= 3)."""
    return tuple(np.round(np.linspace(2.9, 0.1, points), 6).tolist())


def trajectory(configs, points=29) -> dict:
    """g of one pixel per direction along the fall at `points` radii, reference and
    configurations, with the closed form at the same radii."""
    radii = trajectory_radii(points)
    out = {}
    for label, yaw in DIRECTIONS.items():
        d_f = math.cos(math.radians(yaw))
        rows = {"d_forward": d_f, "r": list(radii), "closed_form": [],
                "reference": [], **{c: [] for c in configs}}  # fmt: skip
        for r in radii:
            s = _pixel(r, yaw)
            rows["closed_form"].append(float(closed_form_fall(r, d_f)))
            ref = reference.render(s)
            on = int(ref.status[0, 0]) == Status.SPHERE
            rows["reference"].append(float(ref.g[0, 0]) if on else None)
            for c in configs:
                try:
                    f = fastpath.render(s, c)
                except ValueError:
                    rows[c].append(None)  # refused (the thesis's pipeline at r = R)
                    continue
                ok = int(f.status[0, 0]) == Status.SPHERE
                rows[c].append(float(f.g[0, 0]) if ok else None)
        # the closed form on a fine grid, for plots (it diverges where E + d_f u_r -> 0, a
        # direction the hole covers there)
        fine = np.linspace(0.05, R_START - 1e-3, 400)
        rows["closed_form_curve"] = {"r": fine.tolist(),
                                     "g": closed_form_fall(fine, d_f).tolist()}  # fmt: skip
        out[label] = rows
    return out


def run(args) -> int:
    size = args.size
    if args.points < 2:
        raise ValueError(f"--points must be >= 2 radii along the fall, got {args.points}.")
    configs = args.config or ["sigma", "thesis"]
    for c in configs:
        hz.fast_config(c)
    entries = hz.catalogue_entries(args.scene or ["fall-doppler"], size)
    for e in entries:
        for s in e.frames:
            if s.sky.shift != "doppler":
                raise ValueError(
                    f"scene {s.name!r} has sky.shift = {s.sky.shift!r}: `shift` measures "
                    "scenes with shift = 'doppler'."
                )
    rows, frames = [], []
    images = os.path.join(args.out, "images")
    for _e, _, s, hsh in hz.frames(entries):
        ref = hz.reference_result(s, hsh, cache_dir=os.path.join(args.out, "cache"))
        stem = hz.file_stem(s.name)
        info = {"scene": s.name, "scene_hash": hsh}
        diskio.write_render(os.path.join(images, "reference", stem), ref,
                            dict(info, renderer="reference"))  # fmt: skip
        on = np.asarray(ref.status) == Status.SPHERE
        g = np.asarray(ref.g)[on]
        for c in configs:
            res, reason = hz.fast_result(s, c)
            row = {"frame": s.name, "r": float(s.observer.r), "config": c, "refused": reason}
            if res is not None:
                diskio.write_render(os.path.join(images, c, stem), res, dict(info, renderer=c))
                summ, _ = metrics.compare(ref, res, band=args.band)
                row.update(
                    g_min=float(g.min()) if g.size else None,
                    g_max=float(g.max()) if g.size else None,
                    misclassified=summ["misclassified"],
                    **{f"g_rel_{k}": summ["g_rel"]["all"][k] for k in ("median", "p99", "max")},
                    **{f"dE2000_{k}": summ["delta_e_2000"][k] for k in ("median", "p99", "max")},
                )
            rows.append(row)
        frames.append({"frame": s.name, "r": float(s.observer.r), "file_stem": stem})
    for r in rows:
        if r["refused"]:
            print(f"{r['frame']:18s} {r['config']:8s} refused: {r['refused'][:60]}")
        else:
            print(
                f"{r['frame']:18s} {r['config']:8s} g in [{r['g_min']:.3f}, {r['g_max']:.3f}]"
                f"  g rel median {r['g_rel_median']:.1e} p99 {r['g_rel_p99']:.1e} max "
                f"{r['g_rel_max']:.1e}  dE2000 p99 {r['dE2000_p99']:.3f}"
            )
    traj = trajectory(configs, args.points)
    doc = {
        "format_version": hz.FORMAT_VERSION,
        "size": list(size) if size else None,
        "configs": configs,
        "rows": rows,
        "frames": frames,
        "trajectory": traj,
        "r_start": R_START,
        "r_sphere": R_SPHERE,
    }
    write_results(args.out, "shift", doc, rows)
    return 0
