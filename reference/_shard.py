"""Scale-out of the reference (issue 7): rays sharded over the local devices, chunks spread
over processes started with `jax.distributed`.

- Within a process, each chunk of rays is split evenly over `jax.local_devices()`: the
  chunk's rays are committed with NamedSharding on a one-axis mesh ("rays") and XLA
  partitions the vmapped program over them. Rays are independent; the only collective is
  the vmapped while loop's "any ray still running" predicate.
- Across processes (hosts), chunk i is traced by process i mod P, and the chunks are then
  exchanged with `multihost_utils.process_allgather` (CPU: JAX's gloo collectives), so every
  process ends with the whole frame. Launch: README, "Many devices, many hosts".

Results agree with one device but are not bit-identical: XLA compiles the vmapped solve
differently per batch shape (the same happens on one device between chunk sizes 128 and
256), so elliptic landing points move by the reference's own float64 uncertainty (measured
1.1e-14 rad) and Kerr-Schild by ~1e-12; statuses are identical (tests/test_scale.py). Two
processes with one device each run the same chunks and match one process bit for bit."""

import contextlib
import os

import jax
import numpy as np
from jax.sharding import NamedSharding, PartitionSpec

from scene import MESH_AXIS, local_mesh


def device_count() -> int:
    return len(jax.local_devices())


def place(replicated, per_ray):
    """Commit arguments to the local mesh: per_ray (leading axis = rays) split over the
    devices with NamedSharding(mesh, P("rays")), replicated copied to all. A jitted program
    called on them is partitioned by XLA (SPMD) over the rays; with one device this is the
    identity. (jax.shard_map would avoid the partitioned while loop's per-step predicate
    all-reduce, but optimistix's root find inside diffrax's event handling does not pass
    shard_map's varying-axes checks in jax 0.10.)"""
    mesh = local_mesh()
    if mesh.size == 1:
        return replicated, per_ray
    spl = NamedSharding(mesh, PartitionSpec(MESH_AXIS))
    rep = NamedSharding(mesh, PartitionSpec())
    return (
        [jax.device_put(a, rep) for a in replicated],
        [jax.device_put(a, spl) for a in per_ray],
    )


MIN_BUCKET = 64


def bucket(n: int, chunk: int) -> int:
    """The chunk a program of n rays runs in: n rounded up to a power of two (at least
    MIN_BUCKET), at most the configured chunk, then a multiple of the device count
    (`chunk_multiple`). Programs compile once per array shape, so calls of nearby sizes
    share them: `make test`'s frames of 48 to 6,561 pixels compiled each reference program
    once per frame size (the bound program 12-34 s each). The padding costs at most as many
    rays again, on calls that fit one chunk."""
    m = max(MIN_BUCKET, 1 << (max(int(n), 1) - 1).bit_length())
    return chunk_multiple(min(chunk, m))


def chunk_multiple(chunk: int) -> int:
    """The chunk rounded up to a multiple of the local device count (even shards)."""
    d = device_count()
    return -(-chunk // d) * d


_LOCAL = [False]


@contextlib.contextmanager
def process_local():
    """A context manager within which renders stay in this process (no chunk exchange).

    For work that is itself spread over processes, e.g. sweep points, where processes render
    different frames at the same time. Nests; the previous setting returns on exit.

    **Returns:**

    A context manager (`with reference.process_local(): ...`); it yields nothing.
    """
    prev, _LOCAL[0] = _LOCAL[0], True
    try:
        yield
    finally:
        _LOCAL[0] = prev


def processes() -> tuple[int, int]:
    """(index, count) of the processes sharing renders: (0, 1) inside `process_local`."""
    if _LOCAL[0]:
        return 0, 1
    return jax.process_index(), jax.process_count()


def my_chunks(n_chunks: int) -> range:
    """Chunk indices this process traces: i = process_index mod process_count."""
    i, p = processes()
    return range(i, n_chunks, p)


ENV = ("BH_COORDINATOR", "BH_NUM_PROCESSES", "BH_PROCESS_ID")


def initialize_from_env() -> bool:
    """`jax.distributed.initialize` from the environment, when it asks for several processes.

    Reads BH_COORDINATOR (host:port of process 0), BH_NUM_PROCESSES and BH_PROCESS_ID and
    initialises when all three are set (README, "Many devices, many hosts"); CPU processes
    exchange chunks through JAX's gloo collectives. Call before anything touches a device.

    **Returns:**

    Whether it initialised (False when none of the three is set).

    **Raises:**

    - `ValueError` when only some are set, when BH_NUM_PROCESSES or BH_PROCESS_ID is not an
      integer, or unless 0 <= BH_PROCESS_ID < BH_NUM_PROCESSES.
    """
    vals = [os.environ.get(k) for k in ENV]
    if not any(vals):
        return False
    if not all(vals):
        raise ValueError(f"set all of {ENV} or none, got {dict(zip(ENV, vals, strict=True))}.")
    try:
        n, i = int(vals[1]), int(vals[2])
    except ValueError:
        raise ValueError(
            f"BH_NUM_PROCESSES and BH_PROCESS_ID must be integers, got {vals[1]!r}, {vals[2]!r}."
        ) from None
    if not (n >= 1 and 0 <= i < n):
        raise ValueError(f"BH_PROCESS_ID must lie in [0, BH_NUM_PROCESSES = {n}), got {i}.")
    jax.config.update("jax_cpu_collectives_implementation", "gloo")
    jax.distributed.initialize(coordinator_address=vals[0], num_processes=n, process_id=i)
    return True


def barrier(name: str) -> None:
    """Wait for every process (a no-op for one).

    **Arguments:**

    - `name`: the barrier's name (`multihost_utils.sync_global_devices`).
    """
    if jax.process_count() > 1:
        from jax.experimental import multihost_utils

        multihost_utils.sync_global_devices(name)


def gather_chunks(parts: dict, n_chunks: int, template):
    """parts: {chunk index: pytree of numpy arrays} for this process's chunks -> list of all
    chunks' pytrees in order, exchanged between processes (identity for one process).
    template: a pytree of one chunk's arrays (shapes and dtypes) for chunks another process
    traced."""
    me, P = processes()
    if P == 1:
        return [parts[i] for i in range(n_chunks)]
    from jax.experimental import multihost_utils

    rounds = -(-n_chunks // P)
    out = [None] * n_chunks
    for r in range(rounds):
        i = r * P + me
        mine = parts.get(i, jax.tree.map(np.zeros_like, template))
        allp = multihost_utils.process_allgather(mine, tiled=False)  # leading axis: process
        for p in range(P):
            j = r * P + p
            if j < n_chunks:
                out[j] = jax.tree.map(lambda a, p=p: np.asarray(a[p]), allp)
    return out
