"""Running a per-ray program over n rays in padded chunks, split over the local devices and
the processes (`reference._shard`): what every reference program shares."""

import math

import jax
import jax.numpy as jnp
import numpy as np

from . import _shard


def chunked(fn, n, chunk, progress, desc):
    """Run fn(start, stop) -> Ray over [0, n) in padded chunks; concatenate. With several
    processes (`jax.distributed`), each traces every P-th chunk and the chunks are then
    exchanged (`reference._shard`); one process traces them all."""
    n_chunks = math.ceil(n / chunk)
    mine = _shard.my_chunks(n_chunks)
    it = mine
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(mine, desc=desc, unit="chunk", total=len(mine))
    parts = {i: jax.device_get(fn(i * chunk, min((i + 1) * chunk, n))) for i in it}
    if _shard.processes()[1] > 1:
        shapes = jax.eval_shape(lambda: fn(0, min(chunk, n)))
        template = jax.tree.map(lambda a: np.zeros(a.shape, a.dtype), shapes)
        parts = _shard.gather_chunks(parts, n_chunks, template)
    else:
        parts = [parts[i] for i in range(n_chunks)]
    return jax.tree.map(lambda *a: np.concatenate(a)[:n], *parts)


def run_chunks(program, replicated, per_ray, n, chunk, progress=False, desc="reference"):
    """program(*replicated, *per_ray chunks) over n rays in chunks of `chunk` (a multiple of
    the local device count), the per-ray arrays padded with copies of their first row and each
    chunk `_shard.place`d; concatenated by `chunked`."""
    pad = (-n) % chunk

    def padded(v):
        v = jnp.asarray(v)
        return jnp.concatenate([v, jnp.broadcast_to(v[:1], (pad, *v.shape[1:]))]) if pad else v

    per_ray = [padded(v) for v in per_ray]

    def fn(s, e):
        rep, chunks = _shard.place(list(replicated), [v[s : s + chunk] for v in per_ray])
        return program(*rep, *chunks)

    return chunked(fn, n, chunk, progress, desc)
