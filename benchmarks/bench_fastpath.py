"""Fast-path benchmark (`make bench`): per named configuration, the table build and the
per-pixel work timed apart and the whole frame timed as one (warm medians; first calls apart),
at 1920x1080 and 640x360. The per-pixel work is the real-time shader `frame` (RGBA8) for the
table configurations (sigma and psi) and `render` (the full RenderResult) for "exact".
frame_ms: table build then per-pixel work, timed as one (`benchmarks._timing.time_frame`;
median, with p10 and p90), the number to hold against the 16 ms budget. Errors against the
reference on the default scene (640x360) and near the horizon (rain observer at R(1 + 1e-6),
320x180), from `render`. Writes <out>/fastpath.json."""

import argparse
import dataclasses
import os
import sys

# One XLA CPU device (as `benchmarks timing` by default): XLA spreads a device's loops over
# the cores itself. On the 2-core CPU (2026-12-16, alternating runs at 1920x1080) the sigma
# frame took 32-39 ms on one device and 32-35 ms on two (rows split), while the thesis's
# frame, one program not split over rows, took 70 ms on one and 87-96 ms on two.
# XLA_FLAGS=--xla_force_host_platform_device_count=N starts N.
import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402

import fastpath
import reference
import scene as sc
from reference import Status

from ._timing import provenance, time_frame, write_json


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.bench_fastpath")
    ap.add_argument("--out", default="reports/out/bench")
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args(argv)
    base = sc.default()
    sizes = {"1920x1080": (1920, 1080), "640x360": (640, 360)}
    scenes = {
        k: dataclasses.replace(base, camera=dataclasses.replace(base.camera, width=w, height=h))
        for k, (w, h) in sizes.items()
    }
    ref = reference.render(scenes["640x360"])
    out = {"provenance": provenance(), "scene": base.name, "budget_ms": 16.0, "configs": {}}
    horizon = dataclasses.replace(
        base,
        observer=sc.rain(1.0 + 1e-6),
        camera=dataclasses.replace(base.camera, width=320, height=180),
    )
    href = reference.render(horizon)
    for name, cfg in fastpath.configurations().items():
        row = {"table": cfg.table}
        # "exact" takes 2.4 s a 1080p frame: fewer runs (its frame is its per-pixel work).
        reps = max(2, args.repeats // 5) if cfg.table == "exact" else args.repeats
        for key, s in scenes.items():
            t = time_frame(s, cfg, reps)
            row["table_build_ms"] = t["table_build_ms"]
            row["table_first_call_s"] = t["table_first_call_s"]
            row[f"{'render' if cfg.table == 'exact' else 'shader'}_ms_{key}"] = t["shade_ms"]
            row[f"first_call_s_{key}"] = t["shade_first_call_s"]
            row[f"frame_ms_{key}"] = t["frame_ms"]
            row[f"frame_p10_ms_{key}"] = t["frame_p10_ms"]
            row[f"frame_p90_ms_{key}"] = t["frame_p90_ms"]
        for tag, sc_, rref in (("", scenes["640x360"], ref), ("horizon_", horizon, href)):
            try:
                fp = fastpath.render(sc_, cfg)
            except ValueError as e:  # the thesis's pipeline refuses r = R only; keep the reason
                row[tag + "refused"] = str(e)
                continue
            rs_, rl_ = np.asarray(rref.status), np.asarray(rref.landing)
            fs = np.asarray(fp.status)
            ok = (rs_ == Status.SPHERE) & (fs == Status.SPHERE)
            ang = sc.angle_between(rl_[ok], np.asarray(fp.landing, np.float64)[ok])
            if ang.size == 0:  # no pixel reaches the sphere in both: only the counts mean anything
                ang = np.array([np.nan])
            row.update(
                {
                    tag + "error_median_rad": float(np.median(ang)),
                    tag + "error_p99_rad": float(np.percentile(ang, 99)),
                    tag + "error_max_rad": float(np.max(ang)),
                    tag + "misclassified": int(np.sum(rs_ != fs)),
                    tag + "pixels": int(rs_.size),
                }
            )
        row["within_budget_1080p"] = row["frame_ms_1920x1080"] <= 16.0
        out["configs"][name] = row
        print(
            f"{name:18s} table {row['table_build_ms']:6.1f} ms  frame 1080p "
            f"{row['frame_ms_1920x1080']:8.1f} ms [p10 {row['frame_p10_ms_1920x1080']:.1f}, p90 "
            f"{row['frame_p90_ms_1920x1080']:.1f}]  360p {row['frame_ms_640x360']:7.1f} ms  "
            f"err median {row['error_median_rad']:.1e} p99 {row['error_p99_rad']:.1e} max "
            f"{row['error_max_rad']:.2e}  misclassified {row['misclassified']}  horizon median "
            f"{row.get('horizon_error_median_rad', float('nan')):.1e} misclassified "
            f"{row.get('horizon_misclassified', -1)}",
            flush=True,
        )
    path = os.path.join(args.out, "fastpath.json")
    write_json(path, out)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
