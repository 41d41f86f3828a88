"""The real-time disk frame's cost (`make bench`, `make bench-gpu`; issue 33): `fastpath.display`
of disk scenes paired with the same scene without its disk, in one process, the same sky
table and texture, warm runs interleaved (disk, sky, disk, ...) so that both see the same
machine state; first calls (trace + compile + run) apart.

Views: the disk catalogue's m87 (1000 R), static-10 (10 R) and fall-inside (inside the
horizon), as the catalogue defines them (texture, opaque, the shift on); and on the m87 view
the emission and opacity variants (blackbody with the shift, thin texture and thin blackbody
without it). Per frame: the per-pixel work (`display` with both tables given: what a frame
costs while the observer's radius stays), the tables' builds apart (the sky table, and the
disk table beside it: what a moving observer's frame adds), and the ratio of the disk's
per-pixel work to the sky's. Goals: on CPU the disk at most 1.5x the sky's frame
(`CPU_GOAL`); on one H100 the frame within 1 ms at 1920x1080 (`benchmarks.bench.gpu`).

Needs only jax, numpy and the suite (runs on the GPU machine). Writes <out>/disk_frame.json."""

import argparse
import dataclasses
import os
import statistics
import sys
import time

import jax

jax.config.update("jax_enable_x64", True)

import diskio  # noqa: E402
import fastpath  # noqa: E402
import scene as sc  # noqa: E402

from ..harness._args import parse_size  # noqa: E402
from ..harness._catalogue import SCENE_DIR  # noqa: E402

CPU_GOAL = 1.5  # issue 33: the disk frame at most 1.5x the sky-only frame on CPU
VIEWS = ("m87", "static-10", "fall-inside")


def settings(disk) -> dict:
    """The disk's emission, opacity, shift and max_order, as a benchmark row records them."""
    return {"emission": disk.emission, "opacity": disk.opacity, "shift": disk.shift,
            "max_order": disk.max_order}  # fmt: skip


def frames(size):
    """{name: disk scene} at size (w, h): the catalogue's VIEWS and the m87 variants."""
    out = {}
    for v in VIEWS:
        s = sc.load(os.path.join(SCENE_DIR, "disk", f"{v}.toml"))
        out[v] = dataclasses.replace(s, camera=dataclasses.replace(s.camera, width=size[0],
                                                                   height=size[1]))  # fmt: skip
    m87 = out["m87"]

    def variant(**kw):
        extra = {"temperature": 1e4} if kw.get("emission") == "blackbody" else {}
        return dataclasses.replace(m87, disk=dataclasses.replace(m87.disk, **kw, **extra))

    out["m87, blackbody, doppler"] = variant(emission="blackbody", shift="doppler")
    out["m87, texture, thin, shift none"] = variant(opacity="thin", shift="none")
    out["m87, blackbody, thin, shift none"] = variant(emission="blackbody", opacity="thin",
                                                      shift="none")  # fmt: skip
    return out


def _timed(f):
    t0 = time.perf_counter()
    jax.block_until_ready(f())
    return time.perf_counter() - t0


def pair(s, config, repeats):
    """The disk scene s and its sky alone: per-pixel work interleaved, the tables apart."""
    sky = dataclasses.replace(s, disk=None)
    tex = fastpath.pack_texture(s.sky.texture)
    r_obs, r_sphere, R = float(s.observer.r), float(s.r_sphere), float(s.R)
    # the tables' first builds (trace + compile + run), timed as their first calls
    t0 = time.perf_counter()
    table = jax.block_until_ready(fastpath.table_for(sky, config))
    t1 = time.perf_counter()
    dtab = jax.block_until_ready(fastpath.disk_table_for(s, config, table=table))
    first_tables = {"sky_table": t1 - t0, "disk_table": time.perf_counter() - t1}
    calls = {
        "disk": lambda: fastpath.display(s, config, table=table, texture=tex, disk_table=dtab),
        "sky": lambda: fastpath.display(sky, config, table=table, texture=tex),
        "sky_table": lambda: jax.tree.leaves(fastpath.make_table(r_obs, r_sphere, R, config)),
        "disk_table": lambda: jax.tree.leaves(fastpath.disk_table_for(s, config, table=table)),
    }
    first = {k: _timed(f) for k, f in calls.items() if k not in first_tables}
    first.update(first_tables)
    runs = {k: [] for k in calls}
    for _ in range(repeats):
        for k, f in calls.items():
            runs[k].append(_timed(f))
    med = {k: statistics.median(v) for k, v in runs.items()}
    return {
        "disk": settings(s.disk),
        "disk_ms": 1e3 * med["disk"],
        "sky_ms": 1e3 * med["sky"],
        "ratio": med["disk"] / med["sky"],
        "sky_table_ms": 1e3 * med["sky_table"],
        "disk_table_ms": 1e3 * med["disk_table"],
        "moving_ratio": (med["disk"] + med["sky_table"] + med["disk_table"])
        / (med["sky"] + med["sky_table"]),
        "first_call_s": first,
        "warm_runs_ms": {k: [1e3 * x for x in v] for k, v in runs.items()},
    }


GPU_FRAMES = ("m87", "fall-inside", "m87, blackbody, thin, shift none")  # bench-gpu's


def measure(size, repeats, configs=("sigma",), names=None):
    """{config: {frame: row}} of the frames named (`frames`; all by default) for each
    configuration."""
    out = {}
    for cfg in configs:
        rows = out[cfg] = {}
        for name, s in frames(size).items():
            if names is not None and name not in names:
                continue
            row = rows[name] = pair(s, cfg, repeats)
            print(f"{cfg:10s} {name:34s} disk {row['disk_ms']:8.2f} ms  sky {row['sky_ms']:7.2f}"
                  f" ms  {row['ratio']:5.2f}x  (tables: sky {row['sky_table_ms']:.1f} ms, disk "
                  f"{row['disk_table_ms']:.1f} ms)", flush=True)  # fmt: skip
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.bench.disk_frame")
    ap.add_argument("--out", default="reports/out/bench")
    ap.add_argument("--size", type=parse_size, default=(1920, 1080))
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--config", action="append", help="sigma configurations (default sigma)")
    args = ap.parse_args(argv)
    dev = jax.devices()[0]
    rows = measure(args.size, args.repeats, tuple(args.config or ["sigma"]))
    cpu = dev.platform == "cpu"
    out = {
        "provenance": diskio.provenance(),
        "device": str(dev),
        "platform": dev.platform,
        "size": list(args.size),
        "repeats": args.repeats,
        "goal": {"cpu_ratio": CPU_GOAL} if cpu else {"frame_ms": 1.0},
        "configs": rows,
    }
    if cpu:
        out["within_cpu_goal"] = {c: {k: r["ratio"] <= CPU_GOAL for k, r in v.items()}
                                  for c, v in rows.items()}  # fmt: skip
    os.makedirs(args.out, exist_ok=True)
    diskio.write_json(os.path.join(args.out, "disk_frame.json"), out)
    print(f"wrote {args.out}/disk_frame.json on {out['device']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
