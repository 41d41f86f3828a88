"""Reference benchmark (`make bench`): rays/s and steps per ray of each formulation at its
accuracy setting, and a 1920x1080 frame of the default scene with the harness's default
formulation (elliptic), with its accuracy measured against a tighter Kerr-Schild solve.

Writes <out>/reference.json. Times are medians of warm runs; first calls (compile) apart."""

import argparse
import dataclasses
import os
import sys
import time

from ..harness._args import cpu_devices

# One XLA CPU device per core: the reference splits each chunk of rays over the local
# devices; XLA_FLAGS=--xla_force_host_platform_device_count=1 keeps one.
cpu_devices(os.cpu_count() or 1)

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402

import diskio
import reference
import scene as sc
from reference import ReferenceConfig, Status

from ..harness._memory import Peak
from ..harness._timing import time_calls


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.bench.formulations")
    ap.add_argument("--out", default="reports/out/bench")
    ap.add_argument("--width", type=int, default=1920)
    ap.add_argument("--height", type=int, default=1080)
    ap.add_argument("--sample", type=int, default=4096, help="rays for the ODE formulations")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument(
        "--uhd",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="also render a 3840x2160 frame in chunks and report its peak host memory",
    )
    args = ap.parse_args(argv)

    s = sc.default()
    s = dataclasses.replace(
        s, camera=dataclasses.replace(s.camera, width=args.width, height=args.height)
    )
    tetrad, x = sc.tetrad(s.observer), s.observer.position()
    dirs = np.asarray(sc.pixel_directions(s.camera, np.float64)).reshape(-1, 3)
    rng = np.random.default_rng(0)
    sample = dirs[rng.choice(dirs.shape[0], size=min(args.sample, dirs.shape[0]), replace=False)]
    result = {
        "scene": s.name,
        "width": args.width,
        "height": args.height,
        "provenance": diskio.provenance(),
        "formulations": {},
    }

    # 1. Full frame with the default formulation.
    cfg = ReferenceConfig()
    t = time_calls(lambda: reference.render(s, cfg).status, repeats=args.repeats)
    result["frame"] = {
        "formulation": cfg.formulation,
        "config": dataclasses.asdict(cfg),
        "first_call_s": t["first_call_s"],
        "warm_median_s": t["warm_median_s"],
        "warm_runs_s": t["warm_runs_s"],
        "budget_s": 60.0,
        "within_budget": t["warm_median_s"] <= 60.0,
        "host_peak_mib": t["host_peak_mib"],
        "host_peak_scope": t["host_peak_scope"],
        "device_peak_mib": t["device_peak_mib"],
    }
    print(
        f"frame {args.width}x{args.height} elliptic: first {t['first_call_s']:.1f} s, "
        f"warm median {t['warm_median_s']:.1f} s"
    )

    # 1b. A 3840x2160 frame in chunks (issue 7: within 8 GiB of host memory), one run.
    if args.uhd:
        uhd = dataclasses.replace(s, camera=dataclasses.replace(s.camera, width=3840, height=2160))
        t0 = time.perf_counter()
        with Peak() as peak:
            res = reference.render(uhd, cfg)
        secs = time.perf_counter() - t0
        rep = peak.report()
        result["frame_3840x2160"] = {
            "formulation": cfg.formulation,
            "chunk": cfg.chunk,
            "seconds_including_compile": secs,
            **rep,
            "host_budget_mib": 8192.0,
            "within_host_budget": rep["host_peak_mib"] <= 8192.0,
            "status_counts": res.counts(),
        }
        del res
        print(
            f"frame 3840x2160 elliptic in chunks of {cfg.chunk}: {secs:.0f} s, host peak "
            f"{rep['host_peak_mib']:.0f} MiB ({rep['host_peak_scope']}; budget 8192 MiB)"
        )

    # 2. Each formulation on the sample: rays/s, steps per ray, error against the elliptic.
    ell = reference.trace_directions(tetrad, x, sample, s.R, s.r_sphere, cfg)
    tight = reference.trace_directions(
        tetrad,
        x,
        sample,
        s.R,
        s.r_sphere,
        ReferenceConfig(formulation="kerr_schild", rtol=1e-14, atol=1e-14),
    )
    ok = (ell.status == Status.SPHERE) & (tight.status == Status.SPHERE)
    err_e = sc.angle_between(ell.landing[ok], tight.landing[ok])
    result["frame"]["max_error_rad_vs_kerr_schild_1e-14"] = float(err_e.max())
    result["frame"]["status_mismatches_vs_kerr_schild_1e-14"] = int(
        np.sum(ell.status != tight.status)
    )
    print(
        f"elliptic vs Kerr-Schild(1e-14) on {len(sample)} rays: max {err_e.max():.2e} rad, "
        f"{int(np.sum(ell.status != tight.status))} status mismatches"
    )
    for form, rtol in (
        ("elliptic", None),
        ("kerr_schild", 1e-12),
        ("binet", 1e-12),
        ("kerr_schild", 1e-10),
        ("binet", 1e-10),
    ):
        c = (
            ReferenceConfig(formulation=form)
            if rtol is None
            else ReferenceConfig(formulation=form, rtol=rtol, atol=rtol)
        )
        t = time_calls(
            lambda c=c: reference.trace_directions(tetrad, x, sample, s.R, s.r_sphere, c).status,
            repeats=args.repeats,
        )
        ray = reference.trace_directions(tetrad, x, sample, s.R, s.r_sphere, c)
        both = (ray.status == Status.SPHERE) & (tight.status == Status.SPHERE)
        err = sc.angle_between(ray.landing[both], tight.landing[both])
        key = form if rtol is None else f"{form}@{rtol:g}"
        result["formulations"][key] = {
            "rays": len(sample),
            "rays_per_s": len(sample) / t["warm_median_s"],
            "first_call_s": t["first_call_s"],
            "warm_median_s": t["warm_median_s"],
            "steps_per_ray_mean": float(np.mean(ray.steps)),
            "steps_per_ray_max": int(np.max(ray.steps)),
            "max_error_rad_vs_kerr_schild_1e-14": float(err.max()),
            "median_error_rad_vs_kerr_schild_1e-14": float(np.median(err)),
            "status_mismatches": int(np.sum(ray.status != tight.status)),
        }
        r = result["formulations"][key]
        print(
            f"{key:20s} {r['rays_per_s']:10.0f} rays/s  steps/ray {r['steps_per_ray_mean']:6.1f}"
            f" (max {r['steps_per_ray_max']})  max err "
            f"{r['max_error_rad_vs_kerr_schild_1e-14']:.1e}"
        )
    path = os.path.join(args.out, "reference.json")
    diskio.write_json(path, result)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
