"""The fast path's disk crossings against the reference's, per crossing order (`make bench`;
issue 33's accuracy table): every disk catalogue view at --size (default 160x90, the
catalogue's own), each configuration that takes disk scenes (the sigma family and "exact")
rendered by `fastpath.render` and compared crossing by crossing with `reference.render`.

Per view, configuration and order k: the crossings both find (n), |dr|/r's median, p99 and
max over them and over those on the disk; the crossings one finds and the other does not
(`exist_mismatch`: each a crossing-order mismatch of the pixel, where the ray ends within its
rounding of phi_k); the crossings on the disk in one only (`hit_mismatch`, those within 1e-4
of an edge of the disk apart). Beside them the published method, Bruneton 2020's disc
(`peers.bruneton`, its paper's tables), on each view with max_order = 1 (its two crossings)
against the reference's first two; it declines views from inside the horizon. Targets (issue
33): sigma k = 0, 1 median <= 1e-6 and p99 <= 1e-4; sigma-f64 median <= 1e-9.

Writes <out>/disk_accuracy.json and disk_accuracy.md (the table)."""

import argparse
import dataclasses
import math
import os
import sys
import time
import tomllib

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402

import diskio  # noqa: E402
import fastpath  # noqa: E402
import reference  # noqa: E402
import scene as sc  # noqa: E402

from ..harness._args import parse_size  # noqa: E402
from ..harness._catalogue import SCENE_DIR  # noqa: E402

CONFIGS = ("sigma-f64", "sigma", "sigma-f16", "exact")
PEER = "bruneton2020"  # the published method (`peers.bruneton`): its two crossings, K = 2
TARGETS = {"sigma": {"median": 1e-6, "p99": 1e-4, "orders": (0, 1)},
           "sigma-f64": {"median": 1e-9, "orders": (0, 1, 2)}}  # fmt: skip


def _stats(v):
    if not v.size:
        return {"median": None, "p99": None, "max": None}
    return {"median": float(np.median(v)), "p99": float(np.percentile(v, 99)),
            "max": float(v.max())}  # fmt: skip


def compare(s, ref, fast) -> dict:
    """{k: row} of one view's crossings (module docstring)."""
    rr, hr = np.asarray(ref.disk_radius), np.asarray(ref.disk_hit)
    rf, hf = np.asarray(fast.disk_radius, np.float64), np.asarray(fast.disk_hit)
    edges = np.array([float(s.disk.r_inner), float(s.disk.r_outer)])
    rows = {}
    for k in range(rr.shape[-1]):
        a, b = rr[..., k], rf[..., k]
        both = np.isfinite(a) & np.isfinite(b)
        rel = np.abs(b - a)[both] / a[both]
        on = both & hr[..., k]
        reld = np.abs(b - a)[on] / a[on]
        miss = np.isfinite(a) != np.isfinite(b)
        near_edge = np.any(np.abs(a[..., None] - edges) <= 1e-4 * edges, axis=-1)
        rows[f"k{k}"] = {
            "n": int(both.sum()),
            "n_on_disk": int(on.sum()),
            **_stats(rel),
            "on_disk": _stats(reld),
            "exist_mismatch": int(miss.sum()),
            "hit_mismatch": int(np.sum((hr[..., k] != hf[..., k]) & ~near_edge)),
        }
    return rows


def measure(size, configs=CONFIGS, peers=True):
    folder = os.path.join(SCENE_DIR, "disk")
    out = {}
    for f in sorted(x for x in os.listdir(folder) if x.endswith(".toml")):
        with open(os.path.join(folder, f), "rb") as fh:
            data = tomllib.load(fh)
        cam = {**data.get("camera", {})}
        if size:
            cam.update(width=size[0], height=size[1])
        s = sc.from_dict({**data, "camera": cam}, name=f[:-5])
        t0 = time.perf_counter()
        ref = reference.render(s)
        view = out[f[:-5]] = {"reference_s": time.perf_counter() - t0, "configs": {}}
        for name in configs:
            ok = fastpath.supports(s, name)
            if ok is not True:
                view["configs"][name] = {"refused": ok}
                continue
            t0 = time.perf_counter()
            fast = fastpath.render(s, name)
            rows = compare(s, ref, fast)
            rows["seconds"] = time.perf_counter() - t0
            view["configs"][name] = rows
            brief = "  ".join(
                f"k{k} {r['median']:.1e}/{r['p99']:.1e} ({r['exist_mismatch']})"
                for k, r in ((k, rows[f"k{k}"]) for k in range(s.disk.max_order + 1))
                if r["n"]
            )
            print(f"{f[:-5]:12s} {name:10s} median/p99 (order mismatches): {brief}", flush=True)
        if peers:
            view["configs"][PEER] = _peer(s, ref)
    return out


def _peer(s, ref) -> dict:
    """Bruneton 2020's disc on the view with max_order = 1 (its two crossings), against the
    reference's first two (the paper's renderer at infinity, its sphere extension where the
    sky sphere is finite); refused with its reason where it declines."""
    from types import SimpleNamespace

    from .. import renderers

    s1 = dataclasses.replace(s, disk=dataclasses.replace(s.disk, max_order=1))
    rend = renderers.load(PEER if not math.isfinite(float(s.r_sphere)) else f"{PEER}-sphere")
    ok = rend.supports(s1)
    if ok is not True:
        return {"refused": ok, "renderer": rend.name}
    t0 = time.perf_counter()
    out = rend.render(s1)
    fast = SimpleNamespace(disk_radius=out["disk_radius"], disk_hit=out["disk_hit"])
    two = SimpleNamespace(disk_radius=np.asarray(ref.disk_radius)[..., :2],
                          disk_hit=np.asarray(ref.disk_hit)[..., :2])  # fmt: skip
    rows = compare(s1, two, fast)
    rows.update(seconds=time.perf_counter() - t0, renderer=rend.name)
    return rows


def table(rows) -> str:
    """The markdown table: median and p99 of |dr|/r per view, configuration and order."""
    lines = ["| view | config | k | n | median | p99 | max | order mismatches |",
             "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for view, v in rows.items():
        for name, r in v["configs"].items():
            if "refused" in r:
                lines.append(f"| {view} | {name} | - | - | refused | | | |")
                continue
            for k in sorted(x for x in r if x.startswith("k") and isinstance(r[x], dict)):
                c = r[k]
                if not c["n"]:
                    continue
                lines.append(
                    f"| {view} | {name} | {k[1:]} | {c['n']} | {c['median']:.2e} | "
                    f"{c['p99']:.2e} | {c['max']:.2e} | {c['exist_mismatch']} |"
                )
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.bench.disk_accuracy")
    ap.add_argument("--out", default="reports/out/bench")
    ap.add_argument("--size", type=parse_size, default=None,
                    help="WIDTHxHEIGHT (default: each view's own, 160x90)")  # fmt: skip
    ap.add_argument("--config", action="append", help=f"configurations (default {CONFIGS})")
    ap.add_argument("--no-peer", action="store_true", help=f"leave out {PEER}")
    args = ap.parse_args(argv)
    rows = measure(args.size, tuple(args.config or CONFIGS), not args.no_peer)
    out = {"provenance": diskio.provenance(), "size": args.size, "targets": TARGETS,
           "views": rows}  # fmt: skip
    os.makedirs(args.out, exist_ok=True)
    diskio.write_json(os.path.join(args.out, "disk_accuracy.json"), out)
    diskio.write_text(os.path.join(args.out, "disk_accuracy.md"), table(rows))
    print(f"wrote {args.out}/disk_accuracy.json, disk_accuracy.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
