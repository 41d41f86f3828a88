"""The sigma family's per-ray disk radius (`fastpath.radius_at`) on a crossing set of >= 1e4
rays (`make bench`; issue 33's "1e4-ray crossing set"): the certification's rays of every
regime (`benchmarks._rayset.rays_v2`, radial observers outside and inside the horizon, the
photon sphere, rays within 1e-12 and 4 ulps of the shadow's edge, static observers with the
sky at infinity), each at phi = phi_0 + k pi for k = 0, 1, 2 with phi_0 uniform in [0, pi)
(the crossings of a plane through the observer at a random inclination), against
`reference.radius_at` (the elliptic solution, certified against mpmath by tests/test_radius.py
to its per-ray bound).

Per configuration, regime and k: the rows both reach (n), |dr|/r's median, p99 and max over
those where a disk can lie (1.5 R <= r <= 1000 R), and the rows where one has the ray ended
and the other not (`end_mismatch`). Writes <out>/disk_rays.json and disk_rays.md."""

import argparse
import os
import sys
import time

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402

import diskio  # noqa: E402
import fastpath  # noqa: E402
import reference  # noqa: E402
import scene as sc  # noqa: E402

from .. import _rayset  # noqa: E402

CONFIGS = ("sigma", "sigma-f16", "sigma-f64")  # sigma-f64 last: ~5 s a table here
SEED = 33


def crossing_set(fraction: float):
    """The rows (regime, kind, r_start, r_obs, r_sphere, alpha, phi, k) of the set
    (`_rayset.crossings`, seed SEED)."""
    return _rayset.crossings(np.random.default_rng(SEED), 10_000, fraction)


def radii(fn, cols, **kw):
    """fn(alpha, phi, r_obs, r_sphere, observer=, r_start=, **kw) per observer and sphere (one
    table each in the fast path); inf where fn refuses the group (float16 far away)."""
    out = np.full(cols["alpha"].size, np.nan)
    rst = np.where(np.isnan(cols["r_start"]), -1.0, cols["r_start"])
    keys = {(str(k), float(a), float(b), float(c))
            for k, a, b, c in zip(cols["kind"], cols["r_obs"], cols["r_sphere"], rst,
                                  strict=True)}  # fmt: skip
    for kind, r_obs, r_sph, r_st in sorted(keys):
        g = (cols["kind"] == kind) & (cols["r_obs"] == r_obs) & (cols["r_sphere"] == r_sph)
        g &= rst == r_st
        start = cols["r_start"][g] if sc.radial_kind(kind).needs_r_start else None
        try:
            out[g] = fn(cols["alpha"][g], cols["phi"][g], r_obs, r_sph, observer=kind,
                        r_start=start, **kw)  # fmt: skip
        except ValueError:
            out[g] = np.inf
    return out


def _stats(v):
    if not v.size:
        return {"median": None, "p99": None, "max": None}
    return {"median": float(np.median(v)), "p99": float(np.percentile(v, 99)),
            "max": float(v.max())}  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="reports/out/bench")
    ap.add_argument("--fraction", type=float, default=0.7,
                    help="of the certification's groups (default 0.7: ~10,000 rays)")  # fmt: skip
    args = ap.parse_args(argv)
    cols = crossing_set(args.fraction)
    t = time.perf_counter()
    ref = radii(reference.radius_at, cols)
    print(f"reference.radius_at: {ref.size} rows in {time.perf_counter() - t:.1f} s", flush=True)
    doc = {"rays": int(ref.size // 3), "rows": int(ref.size), "configs": {}}
    lines = ["| config | regime | k | n | median | p99 | max | end mismatches | refused |",
             "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for name in CONFIGS:
        t = time.perf_counter()
        got = radii(fastpath.radius_at, cols, config=name)
        secs = time.perf_counter() - t
        refused = np.isinf(got)
        per = {}
        for regime in dict.fromkeys(cols["regime"].tolist()):
            for k in range(3):
                m = (cols["regime"] == regime) & (cols["k"] == k) & ~refused
                both = m & np.isfinite(ref) & np.isfinite(got)
                disk = both & (ref >= 1.5) & (ref <= 1000.0)
                rel = np.abs(got[disk] / ref[disk] - 1.0)
                row = {"n": int(disk.sum()), **_stats(rel),
                       "end_mismatch": int(np.sum(m & (np.isfinite(ref) != np.isfinite(got)))),
                       "refused": int(np.sum((cols["regime"] == regime) & (cols["k"] == k)
                                             & refused))}  # fmt: skip
                per[f"{regime}/k={k}"] = row
                f = lambda v: "-" if v is None else f"{v:.1e}"  # noqa: E731
                lines.append(f"| {name} | {regime} | {k} | {row['n']} | {f(row['median'])} | "
                             f"{f(row['p99'])} | {f(row['max'])} | {row['end_mismatch']} | "
                             f"{row['refused']} |")  # fmt: skip
        doc["configs"][name] = {"seconds": secs, "rows": per}
        print(f"{name}: {secs:.1f} s", flush=True)
        # written after each configuration (atomically): a long run keeps what it measured
        doc["provenance"] = diskio.provenance()
        os.makedirs(args.out, exist_ok=True)
        diskio.write_json(os.path.join(args.out, "disk_rays.json"), doc)
        diskio.write_text(os.path.join(args.out, "disk_rays.md"), "\n".join(lines) + "\n")
        print(f"wrote {args.out}/disk_rays.json, disk_rays.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
