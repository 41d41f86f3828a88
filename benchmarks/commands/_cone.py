"""`cone [--config C]... [--size N] [--wide WxH]`: the thesis's §7.3 artifact measured: "in the
transformation to polar coordinates there is one evaluation of arcsin(z) ... with 16-bit
floats on the GPU this can cause troubles if z is close to 1 or -1" (Fig. 7.2.1, "a visual
artifact in the movement direction"). cone.json, cone.csv, maps/<config>/<scene>.exr.

Where z = cos(chi) is within one rounding of +-1, arcsin(z) loses the angle chi to the axis of
motion: the error grows as ~(eps/4)/chi toward the axis and peaks at sqrt(eps/2) (eps the
dtype's machine epsilon: 2.2e-2 rad in float16, 2.4e-4 in float32), a cone around the
direction of motion and its opposite (docs/physics.md §15). Two fast observers, each with the
axis in view:

- "orbit-fast": a circular geodesic orbit at r = 2 R in the equator, beta = 0.71 relative to
  the static observer, looking ahead along its motion;
- "fall-fast": the rain observer at r = 1.5 R, beta = 0.82, looking back along its motion
  (ahead lies the shadow, where no error is seen).

Per (scene, configuration), two measurements:

1. **The cone, resolved.** A square camera of fov 40 sqrt(eps/2) aimed at the pipeline's own
   axis (`fastpath.motion_axis`), the centre pixel on it. Errors against the configuration's
   float64 twin (the same table, read, tilt and frame; only dtype differs), so what is seen is
   the arithmetic alone: of the canonic viewing direction the table is read with
   (`fastpath.canonic_directions`, the arcsin steps' own error) and of the landing point.
   Profiled in bins of chi / sqrt(eps/2); the peak (chi < 4 sqrt(eps/2)) against the prediction,
   the background (median at 12-20 sqrt(eps/2)), and the cone's radius: the largest chi whose
   bin's 90th percentile exceeds three times the background.
2. **The frame as seen** (Fig. 7): the scene at --wide size, fov 60 deg, aimed the same way,
   against the reference per pixel (`compare`'s statistics) and against the float64 twin
   (the arithmetic alone, where the cone stands out of the table's own errors): maps for the
   report."""

import dataclasses
import math
import os

import numpy as np

import diskio
import fastpath
import reference
import scene as sc

from ..harness import _core as hz
from ..harness import _metrics
from ..harness._output import write_results

DEFAULT_CONFIGS = ("thesis", "thesis-f16", "thesis-gpu", "thesis-gpu-f16")
CONE_SCENES = {  # name -> (observer table, +1 ahead / -1 behind, what it shows)
    "orbit-fast": (
        {"kind": "orbit", "r": 2.0, "r_turn": 2.0, "L": 2.0, "psi_deg": 0.0, "zeta_deg": 0.0},
        1.0,
        "circular orbit at r = 2 R (beta 0.71), looking ahead along the motion",
    ),
    "fall-fast": (
        {"kind": "rain", "r": 1.5},
        -1.0,
        "rain observer at r = 1.5 R (beta 0.82), looking back along the motion",
    ),
}
BINS = (0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 12.0, 20.0)  # chi in units of sqrt(eps/2)
NARROW_FOV_PRED = 40.0  # the resolved camera's fov, in units of sqrt(eps/2)
WIDE_FOV_DEG = 60.0
SKY = {"r_sphere": 50.0, "texture_width": 1024}


def predicted(dtype) -> float:
    """sqrt(eps/2): the angle whose cosine rounds to 1, and so arcsin's worst loss."""
    return math.sqrt(float(np.finfo(np.dtype(dtype)).eps) / 2.0)


def aimed(name, cfg, width, height, fov_deg):
    """The scene `name` of CONE_SCENES with its camera aimed along sign x the configuration's
    axis of motion (yaw, pitch of the shared camera model), and that axis."""
    obs, sign, _ = CONE_SCENES[name]
    data = {"observer": dict(obs), "sky": dict(SKY), "camera": {"width": width, "height": height}}
    base = sc.from_dict(data, name=name)
    axis = sign * fastpath.motion_axis(base, cfg)
    data["camera"].update(
        fov_deg=fov_deg,
        yaw_deg=math.degrees(math.atan2(axis[0], axis[2])),
        pitch_deg=math.degrees(math.asin(max(-1.0, min(1.0, axis[1])))),
    )
    return sc.from_dict(data, name=name), axis


def twin(cfg: fastpath.FastConfig) -> fastpath.FastConfig:
    """The same configuration in float64 arithmetic (table, read, tilt and frame unchanged)."""
    return dataclasses.replace(cfg, dtype="float64")


def _stats(x):
    x = x[np.isfinite(x)]
    if x.size == 0:
        return {"n": 0, "median": None, "p90": None, "max": None}
    return {
        "n": int(x.size),
        "median": float(np.median(x)),
        "p90": float(np.percentile(x, 90)),
        "max": float(x.max()),
    }


def profile(chi, err, pred):
    """Per bin of chi / pred (BINS): n, median, p90, max of err; the peak (chi < 4 pred), the
    background (12-20 pred) and the cone radius (the outer edge of the last bin whose p90
    exceeds 3 x background; 0 when none does)."""
    q = chi / pred
    bins = []
    for lo, hi in zip(BINS[:-1], BINS[1:], strict=True):
        bins.append({"chi_lo": lo, "chi_hi": hi, **_stats(err[(q >= lo) & (q < hi)])})
    peak = _stats(err[q < 4.0])["max"]
    bg = _stats(err[(q >= 12.0) & (q < 20.0)])["median"]
    radius = 0.0
    if bg is not None:
        for b in bins:
            if b["p90"] is not None and b["p90"] > 3.0 * bg:
                radius = b["chi_hi"]
    return {
        "bins": bins,
        "peak": peak,
        "background": bg,
        "cone_radius_pred": radius,
        "cone_radius_rad": radius * pred,
    }


def narrow(name, cfg, size):
    """The cone resolved: errors against the float64 twin around the axis."""
    pred = predicted(cfg.dtype)
    s, axis = aimed(name, cfg, size, size, math.degrees(NARROW_FOV_PRED * pred))
    dirs = np.asarray(sc.pixel_directions(s.camera, np.float64))
    chi = sc.angle_between(dirs, np.broadcast_to(axis / np.linalg.norm(axis), dirs.shape))
    tw = twin(cfg)
    d_err = sc.angle_between(
        np.asarray(fastpath.canonic_directions(s, cfg)),
        np.asarray(fastpath.canonic_directions(s, tw)),
    )
    a, b = fastpath.render(s, cfg), fastpath.render(s, tw)
    sa, sb = np.asarray(a.status), np.asarray(b.status)
    both = (sa == sc.Status.SPHERE) & (sb == sc.Status.SPHERE)
    l_err = np.where(both, sc.angle_between(np.asarray(a.landing), np.asarray(b.landing)), np.nan)
    return {
        "fov_deg": float(s.camera.fov_deg),
        "size": size,
        "predicted_rad": pred,
        "direction": profile(chi, d_err, pred),
        "landing": profile(chi, l_err, pred),
        "status_differs": int((sa != sb).sum()),
    }


def wide(name, cfg_name, cfg, size, out, ref_cache):
    """The frame as seen, against the reference: compare's statistics, and the map."""
    s, _ = aimed(name, cfg, size[0], size[1], WIDE_FOV_DEG)
    key = (name, tuple(np.round(np.asarray(sc.camera_rotation(s.camera)), 12).ravel()))
    if key not in ref_cache:
        ref_cache[key] = reference.render(s)
    ref = ref_cache[key]
    fast = fastpath.render(s, cfg)
    summary, maps = _metrics.compare(ref, fast)
    err = np.nan_to_num(np.asarray(maps["error_rad"], float), nan=0.0)
    # the arithmetic alone: against the same configuration in float64
    tw = fastpath.render(s, twin(cfg))
    both = (np.asarray(tw.status) == sc.Status.SPHERE) & (
        np.asarray(fast.status) == sc.Status.SPHERE
    )
    e_tw = np.where(both, sc.angle_between(np.asarray(fast.landing), np.asarray(tw.landing)), 0.0)
    path = os.path.join(out, "maps", cfg_name, f"{name}.exr")
    diskio.write_image(
        path,
        np.stack([err, np.asarray(ref.status, float), np.asarray(fast.status, float), e_tw,
                  np.asarray(tw.status, float)], -1),
        channels=["error_rad", "status_reference", "status", "error_twin_rad", "status_twin"],
    )  # fmt: skip
    return summary, os.path.relpath(path, out)


def run(args) -> int:
    names = args.config or list(DEFAULT_CONFIGS)
    known = {n: c for n, c in fastpath.configurations().items() if c.table == "psi"}
    cfgs = {}
    for n in names:
        if n not in known:
            raise ValueError(
                f"cone measures the thesis's psi-table configurations; {n!r} is not one "
                f"(known: {', '.join(sorted(known))})."
            )
        cfgs[n] = known[n]
    if args.size < 9 or args.size % 2 == 0:
        raise ValueError(
            f"--size must be an odd integer >= 9 (the centre pixel on the axis), got {args.size}."
        )
    rows, results, ref_cache = [], [], {}
    for scene_name, (_, _, what) in CONE_SCENES.items():
        for n, cfg in cfgs.items():
            cone = narrow(scene_name, cfg, args.size)
            summary, map_path = wide(scene_name, n, cfg, args.wide, args.out, ref_cache)
            d, lnd = cone["direction"], cone["landing"]
            frame = {"summary": summary, "map": map_path, "width": args.wide[0],
                     "height": args.wide[1], "fov_deg": WIDE_FOV_DEG}  # fmt: skip
            results.append(
                {"scene": scene_name, "what": what, "config_name": n,
                 "config": cfg.settings(), "cone": cone, "frame": frame}
            )  # fmt: skip
            rows.append(
                {
                    "scene": scene_name,
                    "config": n,
                    "dtype": cfg.dtype,
                    "arithmetic": cfg.arithmetic,
                    "predicted_rad": cone["predicted_rad"],
                    "direction_peak_rad": d["peak"],
                    "direction_peak_over_predicted": d["peak"] / cone["predicted_rad"],
                    "direction_background_rad": d["background"],
                    "cone_radius_rad": d["cone_radius_rad"],
                    "landing_peak_rad": lnd["peak"],
                    "landing_background_rad": lnd["background"],
                    "frame_median_rad": summary["error_rad"]["all"]["median"],
                    "frame_p99_rad": summary["error_rad"]["all"]["p99"],
                    "frame_max_rad": summary["error_rad"]["all"]["max"],
                    "frame_misclassified": summary["misclassified"],
                }
            )
            r = rows[-1]
            print(
                f"{scene_name:10s} {n:15s} cone: peak {r['direction_peak_rad']:.2e} rad "
                f"({r['direction_peak_over_predicted']:.2f} x sqrt(eps/2)), radius "
                f"{r['cone_radius_rad']:.1e} rad, background {r['direction_background_rad']:.1e}; "
                f"landing peak {r['landing_peak_rad']:.1e}; frame p99 {r['frame_p99_rad']:.1e}"
            )
    out = {
        "format_version": hz.FORMAT_VERSION,
        "bins_in_predicted": list(BINS),
        "scenes": {
            k: {"observer": v[0], "look": "ahead" if v[1] > 0 else "behind", "what": v[2]}
            for k, v in CONE_SCENES.items()
        },  # fmt: skip
        "sky": SKY,
        "results": results,
    }
    write_results(args.out, "cone", out, rows, also=["maps/"])
    return 0
