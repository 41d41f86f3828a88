"""The cost of the frequency shift (`make bench`, issue 20): per configuration with a
real-time shader (sigma, thesis) the 1920x1080 frame of the catalogue's orbit-doppler scene
with sky.shift "none" and "doppler", same table and texture, warm runs interleaved and paired
(`benchmarks.harness._timing.time_shift_pair`): both medians, the median extra per frame and the
ratio. Needs only the fast path (runs where colour-science is not installed). Writes
<out>/shift.json."""

import argparse
import os
import sys

import jax

jax.config.update("jax_enable_x64", True)

import diskio  # noqa: E402
import fastpath  # noqa: E402

from ..harness import _catalogue as cat  # noqa: E402
from ..harness._args import parse_size  # noqa: E402
from ..harness._timing import time_shift_pair  # noqa: E402

CONFIGS = ("sigma", "thesis")


def measure(size, repeats, configs=CONFIGS) -> dict:
    s = cat.load("orbit-doppler", width=size[0], height=size[1]).frames[0]
    out = {"scene": "orbit-doppler", "size": list(size), "configs": {}}
    for name in configs:
        t = time_shift_pair(s, fastpath.configurations()[name], repeats)
        out["configs"][name] = t
        print(
            f"{name:10s} none {t['none_ms']:8.2f} ms  doppler {t['doppler_ms']:8.2f} ms  "
            f"paired extra {t['paired_extra_ms']:7.2f} ms  (x{t['ratio']:.2f})"
        )
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.bench.shift")
    ap.add_argument("--out", default="reports/out/bench")
    ap.add_argument("--size", type=parse_size, default=(1920, 1080), help="WIDTHxHEIGHT")
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args(argv)
    out = {"provenance": diskio.provenance(), **measure(args.size, args.repeats)}
    os.makedirs(args.out, exist_ok=True)
    diskio.write_json(os.path.join(args.out, "shift.json"), out)
    print(f"wrote {args.out}/shift.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
