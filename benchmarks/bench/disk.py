"""The disk's cost in the reference (`make bench`; issue 31): `reference.render` of a disk
scene at 1920x1080 paired with the sky-only frame of the same view, in one process, the
frames interleaved run by run (the machine's drift falls on every frame alike).

The view is the m87 scene of the disk catalogue (benchmarks/scenes/disk/m87.toml). Frames:
the sky alone (the scene without its disk: its sky's shift is "none"), and the disk with
texture emission and no shift, blackbody emission with the Doppler shift, and texture with
the shift (the catalogue's own setting); each disk frame against the sky alone. Beside them,
for scale, the same sky with its shift on ("sky, shift doppler", not a pairing): the exact
spectral sum per pixel (`scene.exact_colour`, ~14 us each on a 2-core CPU), which the disk's
crossings do not pay (they read M(g) between exact nodes, `scene.node_colour`).

Then (--catalogue) every disk catalogue scene, as the catalogue defines it, against the same
scene without its disk (two warm runs each).

Writes <out>/disk.json: per frame the first call (compile included) and the warm runs, their
median, and the ratio of warm medians against the sky alone. The issue's goal: each disk
frame at most 2x the sky alone."""

import argparse
import dataclasses
import os
import statistics
import time

from ..harness._args import cpu_devices

cpu_devices(os.cpu_count() or 1)  # as bench.formulations: one XLA CPU device per core

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)

import diskio  # noqa: E402
import reference  # noqa: E402
import scene as sc  # noqa: E402

from ..harness._catalogue import SCENE_DIR  # noqa: E402
from .disk_frame import settings  # noqa: E402

GOAL = 2.0  # issue 31: the disk frame at most 2x the sky-only frame of the same view


def frames(width, height, shifted=True):
    """{name: (scene, the name of the frame it is paired with, or None)} of the m87 view at
    width x height."""
    s = sc.load(os.path.join(SCENE_DIR, "disk", "m87.toml"))
    s = dataclasses.replace(s, camera=dataclasses.replace(s.camera, width=width, height=height))
    sky = dataclasses.replace(s, disk=None)

    def disk(**kw):
        return dataclasses.replace(s, disk=dataclasses.replace(s.disk, **kw))

    out = {
        "sky, shift none": (sky, None),
        "disk, texture, shift none": (disk(emission="texture", shift="none"), "sky, shift none"),
    }
    if shifted:
        sky_d = dataclasses.replace(sky, sky=dataclasses.replace(sky.sky, shift="doppler"))
        out["sky, shift doppler"] = (sky_d, None)
        out["disk, blackbody, doppler"] = (disk(emission="blackbody", shift="doppler"),
                                           "sky, shift none")  # fmt: skip
        out["disk, texture, doppler"] = (disk(emission="texture", shift="doppler"),
                                         "sky, shift none")  # fmt: skip
    return out


def measure(width, height, repeats, shifted=True):
    todo = frames(width, height, shifted)
    first, runs = {}, {k: [] for k in todo}
    for k, (s, _) in todo.items():
        t0 = time.perf_counter()
        reference.render(s)
        first[k] = time.perf_counter() - t0
        print(f"{k}: first call {first[k]:.2f} s", flush=True)
    for _ in range(repeats):
        for k, (s, _) in todo.items():
            t0 = time.perf_counter()
            reference.render(s)
            runs[k].append(time.perf_counter() - t0)
    rows = {}
    for k in todo:
        med = statistics.median(runs[k])
        rows[k] = {"first_call_s": first[k], "warm_runs_s": runs[k], "warm_median_s": med}
    for k, (_, base) in todo.items():
        if base is not None:
            ratio = rows[k]["warm_median_s"] / rows[base]["warm_median_s"]
            rows[k].update(against=base, ratio=ratio, within_goal=ratio <= GOAL)
        r = rows[k]
        extra = f" = {r['ratio']:.2f}x {base}" if base else ""
        print(f"{k:28s} warm median {r['warm_median_s']:6.2f} s{extra}")
    return rows


def catalogue(width, height, repeats):
    """Each disk catalogue scene at width x height (its own emission, opacity and shift)
    against the same scene without its disk: {name: row} as `measure`'s, the sky frame's
    row beside it ("sky_warm_median_s")."""
    folder = os.path.join(SCENE_DIR, "disk")
    rows = {}
    for f in sorted(x for x in os.listdir(folder) if x.endswith(".toml")):
        s = sc.load(os.path.join(folder, f))
        s = dataclasses.replace(s, camera=dataclasses.replace(s.camera, width=width,
                                                              height=height))  # fmt: skip
        pair = {"disk": s, "sky": dataclasses.replace(s, disk=None)}
        first, runs = {}, {k: [] for k in pair}
        for k, v in pair.items():
            t0 = time.perf_counter()
            reference.render(v)
            first[k] = time.perf_counter() - t0
        for _ in range(repeats):
            for k, v in pair.items():
                t0 = time.perf_counter()
                reference.render(v)
                runs[k].append(time.perf_counter() - t0)
        med = {k: statistics.median(v) for k, v in runs.items()}
        d = s.disk
        rows[f[:-5]] = {
            "disk": settings(d),
            "first_call_s": first["disk"],
            "warm_runs_s": runs["disk"],
            "warm_median_s": med["disk"],
            "sky_first_call_s": first["sky"],
            "sky_warm_runs_s": runs["sky"],
            "sky_warm_median_s": med["sky"],
            "ratio": med["disk"] / med["sky"],
            "within_goal": med["disk"] / med["sky"] <= GOAL,
        }
        print(f"{f[:-5]:14s} ({d.emission}, {d.shift}) disk {med['disk']:6.2f} s, sky "
              f"{med['sky']:5.2f} s: {med['disk'] / med['sky']:.2f}x", flush=True)  # fmt: skip
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.bench.disk")
    ap.add_argument("--out", default="reports/out/bench")
    ap.add_argument("--width", type=int, default=1920)
    ap.add_argument("--height", type=int, default=1080)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument(
        "--shifted",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="also the frames with the Doppler shift (~3 min more at 1920x1080)",
    )
    ap.add_argument(
        "--catalogue",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="also every disk catalogue scene against its sky (~6 min more at 1920x1080)",
    )
    args = ap.parse_args(argv)
    diskio.check_out_dir(args.out)
    doc = {
        "provenance": diskio.provenance(),
        "scene": "disk/m87",
        "width": args.width,
        "height": args.height,
        "goal_ratio": GOAL,
        "frames": measure(args.width, args.height, args.repeats, args.shifted),
    }
    if args.catalogue:
        doc["catalogue"] = catalogue(args.width, args.height, max(1, args.repeats - 1))
    path = os.path.join(args.out, "disk.json")
    diskio.write_json(path, doc)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
