"""Fast-path benchmark (`make bench`): per named configuration, the table build and the
per-pixel work timed apart and the whole frame timed as one (warm medians; first calls apart),
at 1920x1080 and 640x360. The per-pixel work is the real-time shader `fastpath.display`
(RGBA8) for the table configurations (sigma and psi) and `render` (the full RenderResult) for
"exact".
frame_ms: table build then per-pixel work, timed as one (`benchmarks.harness._timing.time_frame`;
median, with p10 and p90), the number to hold against the 16 ms budget. Errors against the
reference on the default scene (640x360) and near the horizon (rain observer at R(1 + 1e-6),
320x180), from `render`. Writes <out>/fastpath.json."""

import argparse
import dataclasses
import os
import sys

# One XLA CPU device (as `benchmarks timing` by default): XLA spreads a device's loops over
# the cores itself, and a program not split over rows (the thesis's frame) runs slower on
# several (measured: docs/performance.md). XLA_FLAGS=--xla_force_host_platform_device_count=N
# starts N.
import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402

import diskio
import fastpath
import reference
import scene as sc
from reference import Status

from ..harness._compare import fmt
from ..harness._timing import time_frame


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.bench.fast_configs")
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
    out = {"provenance": diskio.provenance(), "scene": base.name, "budget_ms": 16.0, "configs": {}}
    horizon = dataclasses.replace(
        base,
        observer=sc.rain(1.0 + 1e-6),
        camera=dataclasses.replace(base.camera, width=320, height=180),
    )
    href = reference.render(horizon)
    for name, cfg in fastpath.configurations().items():
        row = {"table": cfg.table}
        has_table = fastpath.reads_table(cfg)
        # "exact" takes seconds a 1080p frame: fewer runs (its frame is its per-pixel work).
        reps = args.repeats if has_table else max(2, args.repeats // 5)
        for key, s in scenes.items():
            t = time_frame(s, cfg, reps)
            row["table_build_ms"] = t["table_build_ms"]
            row["table_first_call_s"] = t["table_first_call_s"]
            row[f"{'shader' if fastpath.has_display(cfg) else 'render'}_ms_{key}"] = t["shade_ms"]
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
            # None where no pixel reaches the sphere in both: only the counts mean anything
            some = ang.size > 0
            row.update(
                {
                    tag + "error_median_rad": float(np.median(ang)) if some else None,
                    tag + "error_p99_rad": float(np.percentile(ang, 99)) if some else None,
                    tag + "error_max_rad": float(np.max(ang)) if some else None,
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
            f"err median {fmt(row.get('error_median_rad'))} p99 {fmt(row.get('error_p99_rad'))} "
            f"max {fmt(row.get('error_max_rad'))}  misclassified {row.get('misclassified')}  "
            f"horizon median {fmt(row.get('horizon_error_median_rad'))} misclassified "
            f"{row.get('horizon_misclassified', row.get('horizon_refused'))}",
            flush=True,
        )
    path = os.path.join(args.out, "fastpath.json")
    diskio.write_json(path, out)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
