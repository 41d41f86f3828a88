"""GPU benchmark (`make bench-gpu`, issue 7): one script that needs only what a GPU machine
with jax, diffrax, equinox, numpy and scipy has (no OpenImageIO, no colour-science, no
tqdm, nothing installed), finishes in under 5 minutes on one GPU, and writes
<out>/bench_gpu.json:

- fast path: ms per frame at --size (default 1920x1080) for each named configuration,
  table rebuild included (frame_ms: table build then per-pixel work timed as one, warm
  median, first calls apart; the goal is <= 1 ms on an H100), with peak device memory;
- reference: rays/s of the elliptic formulation on a full frame, and of Kerr-Schild on a
  sample of rays;
- the frequency shift's cost: sigma's and thesis's frames with sky.shift "doppler" against
  "none", paired (`benchmarks.bench.shift`);
- the disk's frame: sigma's frame of disk scenes (the m87 and fall-inside views, a thin
  blackbody disk) against the same scenes without the disk, paired, the tables apart
  (`benchmarks.bench.disk_frame`);
- accuracy of both on the same scene at --accuracy-size (default 640x360): every fast
  configuration and Kerr-Schild (rtol 1e-10) against the elliptic reference, median / p99 /
  max landing error (rad) and misclassified pixels;
- the published real-time method beside ours (issue 18): Bruneton 2020 (`peers.bruneton`, JAX)
  timed and scored the same way, its paper's 512 x 512 table precomputed on the host apart
  (an Euler loop of ~1e6 dependent steps, which a GPU would run one kernel launch a step).
  "bruneton2020-sphere" renders the default scene; "bruneton2020" (the paper's sky at
  infinity) declines its sky at 50 R and renders the same view with the sky at infinity,
  scored against the reference of that scene. (The NumPy example `peers.weak_field` does no
  device work and is not timed here.)

The same script runs on a CPU (smaller sizes: `--size 320x180`), so a CPU and a GPU run can be
compared scene for scene; the JSON names the device and versions."""

import argparse
import dataclasses
import os
import sys
import time

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np

import diskio
import fastpath
import reference
import scene as sc
from reference import Status

from .. import renderers
from ..harness._args import parse_size
from ..harness._memory import Peak
from ..harness._timing import time_calls, time_frame, time_renderer
from .disk_frame import GPU_FRAMES
from .disk_frame import measure as measure_disk
from .shift import measure as measure_shift

PEERS = ("peers.bruneton:sphere", "peers.bruneton:renderer")  # the published method
GOAL_MS = 1.0  # a 1920x1080 fast-path frame on one H100 (the module docstring)


def _sized(s, wh):
    return dataclasses.replace(s, camera=dataclasses.replace(s.camera, width=wh[0], height=wh[1]))


def _errors(ref, res) -> dict:
    st_r, st_f = np.asarray(ref.status), np.asarray(res.status)
    ok = (st_r == Status.SPHERE) & (st_f == Status.SPHERE)
    a = np.asarray(ref.landing, np.float64)[ok]
    b = np.asarray(res.landing, np.float64)[ok]
    e = sc.angle_between(a, b)
    e = np.where(np.isfinite(e), e, np.pi)
    stats = (
        {"median": None, "p99": None, "max": None}
        if e.size == 0
        else {
            "median": float(np.median(e)),
            "p99": float(np.quantile(e, 0.99)),
            "max": float(e.max()),
        }
    )
    return {"error_rad": stats, "misclassified": int(np.sum(st_r != st_f)), "pixels": st_r.size}


def _sky_at_infinity(s):
    sky = dataclasses.replace(s.sky, r_sphere=np.inf)
    return dataclasses.replace(s, sky=sky, name=f"{s.name}, sky at infinity")


def _peer_row(rend, s_t, s_a, ref, repeats) -> dict:
    """One peer: its table precomputed on the host (timed apart), its frame timed at s_t
    (`time_renderer`: first call apart, warm median) and scored at s_a against ref; on the
    default scene, or with the sky at infinity where it declines that sky."""
    row = {"renderer": renderers.identity(rend), "scene": s_t.name}
    ok = rend.supports(s_t)
    if ok is not True:
        row["default_scene_declined"] = ok
        s_t, s_a = _sky_at_infinity(s_t), _sky_at_infinity(s_a)
        row["scene"] = s_t.name
        ok = rend.supports(s_t)
        if ok is not True:
            return dict(row, not_supported=ok)
        ref = reference.render(s_a)
    pre = getattr(rend, "precompute", None)
    if callable(pre):  # the renderer's own precompute (`benchmarks.renderers`), apart
        t0 = time.perf_counter()
        with jax.default_device(jax.devices("cpu")[0]):  # a precompute, not a frame's work
            pre()
        row["precompute_s"] = time.perf_counter() - t0  # or its read from the disk cache
    t = time_renderer(rend, s_t, repeats)
    row.update({k: t[k] for k in ("frame_ms", "frame_p10_ms", "frame_p90_ms", "per_pixel")})
    row.update(
        first_call_s=t["shade_first_call_s"],
        device_peak_mib=t["device_peak_mib"],
        host_peak_mib=t["host_peak_mib"],
        within_goal=t["frame_ms"] <= GOAL_MS,
    )
    row.update(_errors(ref, renderers.check_result(s_a, rend.render(s_a))))
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.bench.gpu")
    ap.add_argument("--out", default="reports/out/bench-gpu")
    ap.add_argument("--size", type=parse_size, default=(1920, 1080), help="WIDTHxHEIGHT timed")
    ap.add_argument("--accuracy-size", type=parse_size, default=(640, 360))
    ap.add_argument("--repeats", type=int, default=10)
    ap.add_argument("--sample", type=int, default=16384, help="Kerr-Schild rays timed")
    ap.add_argument(
        "--peer-table",
        type=parse_size,
        default=(512, 512),
        help="WIDTHxHEIGHT of Bruneton's deflection table (the paper's: 512x512)",
    )
    ap.add_argument("--peer-dphi", type=float, default=1e-5, help="its precompute's step")
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    base = sc.default()
    s_t, s_a = _sized(base, args.size), _sized(base, args.accuracy_size)
    out = {
        "provenance": diskio.provenance(),
        "device": str(jax.devices()[0]),
        "platform": jax.devices()[0].platform,
        "scene": base.name,
        "size": list(args.size),
        "accuracy_size": list(args.accuracy_size),
        "goal_ms": GOAL_MS,
        "fast": {},
        "reference": {},
    }

    ref = reference.render(s_a)  # elliptic: the accuracy truth
    for name, cfg in fastpath.configurations().items():
        reps = args.repeats if fastpath.reads_table(cfg) else 2  # exact: seconds a frame
        t = time_frame(s_t, cfg, reps)
        row = {k: t[k] for k in ("table_build_ms", "shade_ms", "frame_ms", "per_pixel")}
        row.update(
            table_first_call_s=t["table_first_call_s"],
            shade_first_call_s=t["shade_first_call_s"],
            device_peak_mib=t["device_peak_mib"],
            host_peak_mib=t["host_peak_mib"],
            within_goal=t["frame_ms"] <= GOAL_MS,
        )
        row.update(_errors(ref, fastpath.render(s_a, cfg)))
        out["fast"][name] = row
        print(f"{name:18s} {row['frame_ms']:9.3f} ms/frame  p99 {row['error_rad']['p99']}")

    # the published method, timed and scored as the configurations above (issue 18)
    out["peers"] = {}
    w, h = args.peer_table
    for spec in PEERS:
        rend = renderers.load(spec).with_config(width=w, height=h, dphi=args.peer_dphi)
        row = out["peers"][rend.name] = _peer_row(rend, s_t, s_a, ref, args.repeats)
        p99 = row.get("error_rad", {}).get("p99")
        print(f"{rend.name:18s} {row.get('frame_ms', float('nan')):9.3f} ms/frame  p99 {p99}")

    # the frequency shift's cost per frame, paired with the unshifted frame (issue 20)
    out["shift"] = measure_shift(args.size, args.repeats)

    # the disk's frame beside the sky-only one, paired (issue 33; `benchmarks.bench.disk_frame`)
    out["disk_frame"] = measure_disk(args.size, args.repeats, ("sigma",), GPU_FRAMES)

    cfg = reference.ReferenceConfig()
    n = args.size[0] * args.size[1]
    t = time_calls(lambda: reference.render(s_t, cfg).status, max(1, args.repeats // 5))
    out["reference"]["elliptic"] = {
        "rays": n,
        "rays_per_s": n / t["warm_median_s"],
        "first_call_s": t["first_call_s"],
        "warm_median_s": t["warm_median_s"],
        "device_peak_mib": t["device_peak_mib"],
        "error": "the truth",
    }
    dirs = np.asarray(sc.pixel_directions(s_a.camera, np.float64)).reshape(-1, 3)
    pick = np.random.default_rng(0).choice(dirs.shape[0], min(args.sample, dirs.shape[0]), False)
    tetrad, x = sc.tetrad(s_a.observer), s_a.observer.position()
    ks = reference.ReferenceConfig(formulation="kerr_schild", rtol=1e-10, atol=1e-10)
    with Peak() as peak:
        t = time_calls(
            lambda: (
                reference.trace_directions(tetrad, x, dirs[pick], s_a.R, s_a.r_sphere, ks).status
            ),
            1,
        )
    ray = reference.trace_directions(tetrad, x, dirs[pick], s_a.R, s_a.r_sphere, ks)
    truth = reference.trace_directions(tetrad, x, dirs[pick], s_a.R, s_a.r_sphere, cfg)
    ok = (ray.status == Status.SPHERE) & (truth.status == Status.SPHERE)
    e = sc.angle_between(np.asarray(ray.landing)[ok], np.asarray(truth.landing)[ok])
    out["reference"]["kerr_schild@1e-10"] = {
        "rays": int(pick.size),
        "rays_per_s": pick.size / t["warm_median_s"],
        "first_call_s": t["first_call_s"],
        "warm_median_s": t["warm_median_s"],
        **peak.report(),
        "error_rad_vs_elliptic": {
            "median": float(np.median(e)),
            "p99": float(np.quantile(e, 0.99)),
            "max": float(e.max()),
        },
        "misclassified_vs_elliptic": int(np.sum(ray.status != truth.status)),
    }
    out["total_s"] = time.perf_counter() - t_start
    os.makedirs(args.out, exist_ok=True)
    diskio.write_json(os.path.join(args.out, "bench_gpu.json"), out)
    print(f"wrote {args.out}/bench_gpu.json in {out['total_s']:.0f} s on {out['device']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
