"""Fast-path benchmark (`make bench`): per named configuration, the table build and the
per-pixel shading timed apart (warm medians; first calls apart), at 1920x1080 and 640x360,
and the error of each against the reference on the default scene. Writes
<out>/fastpath.json."""

import argparse
import dataclasses
import os
import sys

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np

import fastpath
import reference
import scene as sc
from reference import Status

from ._timing import provenance, time_calls, write_json


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.bench_fastpath")
    ap.add_argument("--out", default="reports/out/bench")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    base = sc.default()
    sizes = {"1920x1080": (1920, 1080), "640x360": (640, 360)}
    scenes = {
        k: dataclasses.replace(base, camera=dataclasses.replace(base.camera, width=w, height=h))
        for k, (w, h) in sizes.items()
    }
    ref = reference.render(scenes["640x360"])
    rs, rl = np.asarray(ref.status), np.asarray(ref.landing)
    out = {"provenance": provenance(), "scene": base.name, "budget_ms": 16.0, "configs": {}}
    obs = base.observer
    for name, cfg in fastpath.configurations().items():
        tb = time_calls(
            lambda cfg=cfg: fastpath.build_table(float(obs.r), float(base.r_sphere), 1.0, cfg).dphi,
            args.repeats,
        )
        table = fastpath.build_table(float(obs.r), float(base.r_sphere), 1.0, cfg)
        row = {
            "table_build_ms": 1e3 * tb["warm_median_s"],
            "table_first_call_s": tb["first_call_s"],
        }
        for key, s in scenes.items():
            t = time_calls(
                lambda s=s, cfg=cfg, table=table: fastpath.render(s, cfg, table=table).colour,
                args.repeats,
            )
            row[f"shade_ms_{key}"] = 1e3 * t["warm_median_s"]
            row[f"frame_ms_{key}"] = 1e3 * (t["warm_median_s"] + tb["warm_median_s"])
            row[f"shade_first_call_s_{key}"] = t["first_call_s"]
        fp = fastpath.render(scenes["640x360"], cfg, table=table)
        fs = np.asarray(fp.status)
        ok = (rs == Status.SPHERE) & (fs == Status.SPHERE)
        ang = sc.angle_between(rl[ok], np.asarray(fp.landing, np.float64)[ok])
        row.update(
            {
                "error_median_rad": float(np.median(ang)),
                "error_p99_rad": float(np.percentile(ang, 99)),
                "error_max_rad": float(np.max(ang)),
                "misclassified": int(np.sum(rs != fs)),
                "pixels": int(rs.size),
            }
        )
        row["within_budget_1080p"] = row["frame_ms_1920x1080"] <= 16.0
        out["configs"][name] = row
        print(
            f"{name:14s} table {row['table_build_ms']:6.1f} ms  shade 1080p "
            f"{row['shade_ms_1920x1080']:7.1f} ms  360p {row['shade_ms_640x360']:6.1f} ms  "
            f"err median {row['error_median_rad']:.1e} p99 {row['error_p99_rad']:.1e} max "
            f"{row['error_max_rad']:.2f}  misclassified {row['misclassified']}"
        )
    path = os.path.join(args.out, "fastpath.json")
    write_json(path, out)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
