"""What XLA CPU charges per operation on a 1920x1080 frame (`make bench`): the unit costs that
the real-time shader's design (`fastpath/_frame.py`) and the floor in docs/performance.md are
built from, measured on whatever machine runs it, so that the floor can be re-derived on
another CPU. Writes <out>/xla_costs.json.

Each cost is the warm median of --repeats runs of one compiled program over W x H float32
elements (2,073,600 at the default size), first call apart. An operation that XLA fuses into
one loop however often it repeats is timed in chains of n and 2n and the difference divided
by n, so that its cost excludes the program's fixed part (launch, reading the input, writing
the output); one whose chains XLA splits into several loops is timed once, less a copy.
Gathers read from a materialised index: from a 2047-entry table (the sigma table's
interpolation columns) and from the packed 2048x1024 sky texture (16.8 MB) the frame reads,
with indices in frame order (the default scene's own texel indices), sorted, and random."""

import argparse
import dataclasses
import os
import statistics
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

jax.config.update("jax_enable_x64", True)  # the packed texture's 64-bit words

import diskio  # noqa: E402
import fastpath  # noqa: E402
import scene as sc  # noqa: E402


def _median_ms(fn, args, repeats):
    """Warm median of fn(*args) in ms, first call apart. Not `_timing.time_calls`: its memory
    sampler shares the 2 cores and, measured, inflated the copy 0.2 -> 1.0 ms and the cheap
    operations 0.04 -> 0.14 ms, which are the costs this benchmark is for."""
    jax.block_until_ready(fn(*args))
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(fn(*args))
        runs.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(runs)


def _chain(op, n):
    def f(x):
        y = x
        for _ in range(n):
            y = op(y)
        return y

    return jax.jit(f)


def _fusions(fn, x):
    text = fn.lower(x).compile().as_text()
    return sum(1 for line in text[text.index("ENTRY") :].splitlines() if " fusion(" in line)


def _per_op(op, x, repeats, copy_ms, n=8):
    """One operation's cost over all elements, and how it was measured: (t(2n) - t(n)) / n
    for a chain that XLA compiles into one loop (the fixed part, launch and memory, cancels);
    otherwise (XLA splits chains of divides, square roots or polynomials with several uses
    of one value into several loops, and a chain would measure that) t(1) minus the copy."""
    if _fusions(_chain(op, 2 * n), x) == 1:
        t2 = _median_ms(_chain(op, 2 * n), (x,), repeats)
        return (t2 - _median_ms(_chain(op, n), (x,), repeats)) / n, f"chains of {n} and {2 * n}"
    return _median_ms(_chain(op, 1), (x,), repeats) - copy_ms, "one operation minus the copy"


# Chains keep values in a bounded range so that no operation meets an infinity or a NaN.
_OPS = {
    "multiply-add": lambda y: y * 0.999 + 0.001,
    "select": lambda y: jnp.where(y > 0.5, y * 0.9, y + 0.05),
    "divide": lambda y: 1.0 / (y + 1.0),
    "sqrt": lambda y: jnp.sqrt(y + 0.1),
    "rsqrt": lambda y: jax.lax.rsqrt(y + 0.1),
    "float-to-int-to-float": lambda y: (y * 3.0).astype(jnp.int32).astype(jnp.float32) * 0.3,
    "exp": lambda y: jnp.exp(-y),
    "sin": lambda y: jnp.sin(y),
    "arccos": lambda y: jnp.arccos(y * 0.5),
    "arctan2": lambda y: jnp.arctan2(y, 1.0 - y),
    "atan2_poly (fastpath)": lambda y: fastpath.atan2_poly(y, 1.0 - y),
}


def _frame_indices(width, height):
    """The default scene's packed-texture indices k (frame order) at width x height."""
    s = sc.default()
    cam = dataclasses.replace(s.camera, width=width, height=height)
    s = dataclasses.replace(s, camera=cam)
    tex = fastpath.pack_texture(s.sky.texture)
    k, _ = fastpath.texel_words(s, "sigma", texture=tex)
    return tex, k


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.bench.xla_costs")
    ap.add_argument("--out", default="reports/out/bench")
    ap.add_argument("--width", type=int, default=1920)
    ap.add_argument("--height", type=int, default=1080)
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args(argv)
    shape = (args.height, args.width)
    rng = np.random.default_rng(0)
    x = jnp.asarray(rng.uniform(0.1, 0.9, shape), jnp.float32)
    costs, methods = {}, {}
    copy_ms = _median_ms(jax.jit(lambda x: x * 2.0), (x,), args.repeats)
    costs["read + write one array (x * 2)"] = copy_ms
    for name, op in _OPS.items():
        costs[name], methods[name] = _per_op(op, x, args.repeats, copy_ms)
    table = jnp.asarray(rng.uniform(-1, 1, 2047), jnp.float32)
    i_small = jnp.asarray(rng.integers(0, 2047, shape), jnp.int32)
    gather = jax.jit(lambda t, i: t.at[i].get(mode="clip"))
    costs["gather, 2047-entry float32 table"] = _median_ms(gather, (table, i_small), args.repeats)
    tex, k = _frame_indices(args.width, args.height)
    ks = jnp.sort(k.reshape(-1)).reshape(k.shape)
    kr = jnp.asarray(rng.integers(0, tex.texels.shape[0], shape), jnp.int32)
    for order, idx in (("frame order", k), ("sorted", ks), ("random", kr)):
        costs[f"gather, 16.8 MB texture, {order}"] = _median_ms(
            gather, (tex.texels, idx), args.repeats
        )
    tiny = jax.jit(lambda a: a + 1.0)
    one = jnp.ones((), jnp.float32)
    costs["dispatch of a trivial program"] = _median_ms(tiny, (one,), 5 * args.repeats)
    out = {
        "provenance": diskio.provenance(),
        "elements": int(np.prod(shape)),
        "width": args.width,
        "height": args.height,
        "repeats": args.repeats,
        "unit": "ms per operation over all elements (median of warm runs)",
        "costs_ms": costs,
        "methods": methods,
    }
    for name, ms in costs.items():
        print(f"{name:45s} {ms:8.3f} ms  {methods.get(name, '')}")
    path = os.path.join(args.out, "xla_costs.json")
    diskio.write_json(path, out)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
