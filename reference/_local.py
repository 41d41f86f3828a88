"""Gathered work on the devices that hold its rays (issue 31's disk crossings).

A chunk's rays are split evenly over the local devices (`reference._shard.place`). A program
that gathers a few of them by global index from arrays split so has XLA assemble the whole
arrays on every device and repeat the gathered work on each: with two CPU devices the fall's
later crossings at 1920x1080 took 0.69-0.71 s a frame so, 0.46-0.49 s with each device
gathering its own rays (2026-12-25, 2-core AMD EPYC; the same numbers bit for bit). Here the
indices are split by device (`split`), each device's padded to one size, and the program runs
under `jax.shard_map` on each device's block (`on_devices`). With one device the callers keep
their single programs."""

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import NamedSharding, PartitionSpec

import scene as sc

_MIN = 256  # the smallest batch per device (a few compiled sizes: powers of two up to a block)


def devices() -> int:
    return sc.local_mesh().size


def split(j, n):
    """(jj, parts, m) for the sorted indices j (host) into a chunk of n rays split evenly over
    the D local devices: parts[d] device d's indices, local to its block of n / D rays; jj
    (D m,) int32 their concatenation, each padded with its first to m (a power of two, at
    least `_MIN`, at most the block), placed split over the devices. A device without any
    has m copies of its block's size, out of range: XLA's gathers clamp them, and its
    programs' scatters must drop them (mode="drop"; JAX assumes indices in range)."""
    mesh = sc.local_mesh()
    d = mesh.size
    block = n // d
    parts = [j[(j >= i * block) & (j < (i + 1) * block)] - i * block for i in range(d)]
    most = max(p.size for p in parts)
    m = min(max(_MIN, 1 << (max(most, 1) - 1).bit_length()), block)
    jj = np.concatenate([np.pad(p, (0, m - p.size), mode="edge") if p.size else np.full(m, block)
                         for p in parts])  # fmt: skip
    spec = NamedSharding(mesh, PartitionSpec(sc.MESH_AXIS))
    return jax.device_put(jnp.asarray(jj, jnp.int32), spec), parts, m


def rays_last(a):
    """The `PartitionSpec` of an array whose last axis is the rays (split over the devices)."""
    return PartitionSpec(*([None] * (jnp.ndim(a) - 1)), sc.MESH_AXIS)


def on_devices(body, in_specs, out_specs, *args):
    """body(*args) under `jax.shard_map` on the local mesh (call it inside a jitted program):
    each device runs body on its blocks of the arguments split by in_specs."""
    f = jax.shard_map(body, mesh=sc.local_mesh(), in_specs=in_specs, out_specs=out_specs,
                      check_vma=False)  # fmt: skip
    return f(*args)


def scatter(rows, parts, m, out):
    """out[i block + parts[i]] = rows[i m : i m + len(parts[i])] for each device i (block =
    len(out) / D): the rows (D m, ...) of a per-device program back at the chunk's indices
    (out modified, returned)."""
    block = out.shape[0] // len(parts)
    for i, p in enumerate(parts):
        if p.size:
            out[p + i * block] = rows[i * m : i * m + p.size]
    return out
