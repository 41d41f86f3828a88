"""The disk's colours read between exact nodes (issue 31, docs/physics.md §19): the texture's
shifted colour M(g) rgb (`scene._shift`'s spectral sum) and the blackbody's Planck colour,
each exact at fixed nodes log2 g = k / NODES_PER_OCTAVE and read linearly in log2 g between
them, so that a reading depends on its own g only."""

import jax
import jax.numpy as jnp
import numpy as np

from ._shift import (
    _per_ratio,
    _planck_program,
    _program,
    _require_x64,
    spectral_data,
    white_luminance,
)

# The disk's colours read exact values at fixed nodes log2 g = k / NODES_PER_OCTAVE (integer k),
# between them linearly in log2 g (`node_colour`, `node_blackbody`): every reading depends only
# on its own g, never on the frame it is in. NODE_ERROR: the texture's largest error measured
# (4e4 g in 1/8 < g < 8), relative to the largest entry of M(g); the derived bound that the
# tests hold it to is below 5e-6 (docs/physics.md §19).
NODES_PER_OCTAVE = 2**14
NODE_ERROR = 1.5e-6


def node_colour(g, rgb, per_octave=NODES_PER_OCTAVE):
    """M(g) rgb per pixel (the disk's texture with its shift), float64, read between nodes.

    M is read between its exact values (`shift_matrices`) at the two nodes
    log2 g = k / per_octave around each g (`_node_reading`), each node computed once per
    process for all the pixels and frames that use it (at most two per pixel, ~per_octave per
    octave of the frame's g; kept: `_node_values`).
    M is rough at the basis's 0.1 nm cells (every wavelength's term kinks where g lambda
    crosses a basis node; the steep ones dominate), so the error falls only ~as h at the
    worst: against `exact_colour` on 4e4 g in 1/8 < g < 8, relative to M's largest entry,
    median ~1e-8, p99 3.8e-7, max 1.4e-6 (NODE_ERROR); the bound derived from the sum's own
    terms (h/4 of the variation of M' over the cell, tests/test_shift.py) is below 5e-6 and
    within 3x of the worst error. At 1920x1080 ~10x faster than the exact sum per pixel.

    **Arguments:**

    - `g`: the ratios, (n,).
    - `rgb`: the texels' linear sRGB, (n, 3).
    - `per_octave`: nodes per octave of g (default `NODES_PER_OCTAVE` = 2^14).

    **Returns:**

    A (n, 3) NumPy float64 array; 0 where g <= 0.

    **Raises:**

    - `RuntimeError` without JAX's 64-bit mode (the sums run in float64).
    """
    return _node_reading(_program(), g, (3, 3), per_octave, rgb)


def node_blackbody(ratio, per_octave=NODES_PER_OCTAVE):
    """`blackbody_colour` read between its exact values at the nodes log2 ratio = k / per_octave.

    As `node_colour`. A Planck spectrum's colour is smooth in the ratio, so the error is the
    curvature's (~h^2): measured relative to the largest channel, at most 5.6e-9 for ratios in
    [1/8, 8] and 6.3e-7 in [1/256, 256] (Wien's tail steepens below); the derived bound
    (tests/test_shift.py) is below 3e-6.

    **Arguments:**

    - `ratio`: the ratios T / WHITE_K, (n,).
    - `per_octave`: nodes per octave (default `NODES_PER_OCTAVE` = 2^14).

    **Returns:**

    A (n, 3) NumPy float64 array of linear sRGB; 0 where ratio <= 0.

    **Raises:**

    - `RuntimeError` without JAX's 64-bit mode (the sums run in float64).
    """
    return _node_reading(_planck_program(), ratio, (3,), per_octave)


def _node_reading(program, ratio, shape, per_octave, rgb=None):
    """program's value (shape) per ratio > 0 (n,), 0 elsewhere, float64, from its values at
    the nodes log2 ratio = k / per_octave (k integer) either side, each node computed once
    per process (`_node_values`; `_per_ratio` in chunks of 1024: a node's value does not
    depend on the others computed beside it, tests/test_shift.py). As the fast path's
    `ShiftTable`, the reading is linear in log2 ratio of log2 of the white luminance s
    (which spans hundreds of octaves in Wien's tail) and of the value / s (bounded); where s
    is 0 at either node, of the value itself.
    rgb (n, 3), for values (3, 3): the values applied to rgb, (n, 3), each node's matrix
    applied before the blend (the same reading, to rounding, without (n, 3, 3) arrays)."""
    _require_x64()  # (before the cache: its hits would skip `_per_ratio`'s check)
    ratio = np.asarray(ratio, np.float64)
    out = np.zeros((ratio.size, *(shape if rgb is None else shape[:1])))
    ok = np.flatnonzero(ratio > 0)
    if ok.size == 0:
        return out
    x = np.log2(ratio[ok]) * per_octave
    k = np.floor(x)
    nodes, a, b = _nodes_used(k)
    V = _node_values(program, nodes, shape, per_octave)
    y = spectral_data()["rgb_to_xyz"][1]
    s = V @ y if len(shape) == 1 else white_luminance(V, np)
    pos = s > 0
    one = np.where(pos, s, 1.0)
    log_s, U = np.log2(one), V / one.reshape(-1, *(1,) * len(shape))
    t = x - k
    s_t = np.exp2(log_s[a] + t * (log_s[b] - log_s[a]))
    c = None if rgb is None else np.asarray(rgb, np.float64)[ok]
    out[ok] = _blended(U, a, b, t, s_t, c)
    lin = np.flatnonzero(~(pos[a] & pos[b]))  # (s = 0 at a node: far below the table's use)
    if lin.size:
        t = t[:, None]
        if rgb is None:
            Va, Vb = V[a[lin]], V[b[lin]]
        else:
            Va, Vb = _applied(V, a[lin], c[lin]), _applied(V, b[lin], c[lin])
        out[ok[lin]] = Va + t[lin] * (Vb - Va)
    return out


# A node's value depends on its index alone (`_per_ratio` in chunks: the same number beside any
# others, tests/test_shift.py), so each is computed once per process and kept, per program and
# node spacing: the frames of one view, or of a moving camera, read mostly the same nodes (the
# static observer's frame at 1920x1080 reads 24.6k, ~0.2 s of sums on a 2-core CPU). At most
# `_KEPT` nodes a program (~38 MB of matrices); past it the cache starts again from the frame's.
_KEPT = 1 << 19
_kept = {}  # (program, shape, per_octave) -> (sorted node indices, their values)


def _node_values(program, nodes, shape, per_octave):
    """The values (len(nodes), *shape) of program at the sorted distinct node indices nodes
    (float64 integers; ratio 2^(node / per_octave)), those not kept computed (`_per_ratio`)
    and kept."""
    key = (program, shape, per_octave)
    keys, vals = _kept.get(key, (np.empty(0), np.empty((0, *shape))))
    i = np.minimum(np.searchsorted(keys, nodes), max(keys.size - 1, 0))
    have = keys[i] == nodes if keys.size else np.zeros(nodes.size, bool)
    out = np.empty((nodes.size, *shape))
    out[have] = vals[i[have]]
    new = nodes[~have]
    if new.size:
        V = _per_ratio(program, np.exp2(new / per_octave), shape, 1024)
        out[~have] = V
        if keys.size + new.size > _KEPT:
            keys, vals = (nodes, out.copy()) if nodes.size <= _KEPT else (keys[:0], vals[:0])
        else:
            at = np.searchsorted(keys, new)
            keys, vals = np.insert(keys, at, new), np.insert(vals, at, V, axis=0)
        _kept[key] = (keys, vals)
    return out


_BLEND = 1 << 16  # the most readings per call of the blend's program (from 1024 by powers of 2)


def _blended(U, a, b, t, s_t, c=None):
    """(m, 3) s_t (U[a] + t (U[b] - U[a])), each node's value U (N, 3) or matrix U (N, 3, 3)
    applied to its colour c (m, 3) before the blend, float64: one XLA program over chunks of
    `_BLEND` readings (the node table padded to a power of two, the last chunk with node 0,
    so that a few shapes compile), the nodes' entries gathered in it from rows of N
    (`_blend_program`). Every reading is its own: the same number in a chunk of any
    content (tests/test_shift.py). Against numpy's products (`_applied`) it differs by
    rounding (XLA contracts a product and a sum into one fused multiply-add): at most
    8.9e-16 on the static observer's 1.22e6 crossings at 1920x1080, float32 colours the
    same; there the blend took ~0.02 s against ~0.13 s (2026-12-25, 2-core AMD EPYC). It runs
    in float64: its callers' node sums have required JAX's 64-bit mode (`_per_ratio`)."""
    rows = np.ascontiguousarray(U.reshape(U.shape[0], -1).T)  # (3 or 9, N)
    N = max(1024, 1 << (rows.shape[1] - 1).bit_length())
    rows = np.pad(rows, ((0, 0), (0, N - rows.shape[1])))
    m = a.size
    size = min(_BLEND, max(1024, 1 << (m - 1).bit_length()))
    cols = [a, b, t, s_t] + ([] if c is None else [c[:, 0], c[:, 1], c[:, 2]])
    out = np.empty((m, 3))
    for s in range(0, m, size):
        part = [v[s : s + size] for v in cols]
        e = part[0].size
        if e < size:  # the last chunk, padded (np.pad of every whole column cost ~0.13 s)
            part = [np.pad(v, (0, size - e)) for v in part]
        out[s : s + e] = np.asarray(_blend_program(rows, *part))[:, :e].T
    return out


def _blend_value(rows, j, i, c):
    if c is None:
        return rows[i][j]
    return rows[3 * i][j] * c[0] + rows[3 * i + 1][j] * c[1] + rows[3 * i + 2][j] * c[2]


@jax.jit
def _blend_program(rows, a, b, t, s_t, *c):
    """The blend of `_blended`: rows (9 or 3, N), a, b (n,) int, t, s_t (n,), and, for the
    matrices, the colours' three columns (n,); (3, n) out."""
    c = c or None
    ua = [_blend_value(rows, a, i, c) for i in range(3)]
    ub = [_blend_value(rows, b, i, c) for i in range(3)]
    return jnp.stack([s_t * (ua[i] + t * (ub[i] - ua[i])) for i in range(3)])


def _applied(M, idx, c):
    """(n, 3) M[idx] c, the node matrices M (N, 3, 3) at the indices idx (n,) applied to the
    colours c (n, 3), row by row from M's nine columns (each gathered from the N nodes, which
    fit in cache): no (n, 3, 3) array. Where the white luminance is 0 at a node (the linear
    reading of `_node_reading`); the usual reading's blend is `_blended`'s program."""
    cols = [np.ascontiguousarray(c[:, j]) for j in range(3)]
    out = np.empty((idx.size, 3))
    for i in range(3):
        m = [np.ascontiguousarray(M[:, i, j])[idx] for j in range(3)]
        out[:, i] = m[0] * cols[0] + m[1] * cols[1] + m[2] * cols[2]
    return out


def _nodes_used(k):
    """The sorted node indices that floor values k (n,) read (k and k + 1 of each), and where
    each k's two are in them: (nodes, a, b). By counting over k's range where it is at most
    a few times n (O(n)), else by sorting (the same numbers)."""
    k0, k1 = float(k.min()), float(k.max())
    if k1 - k0 <= 4 * k.size + 1024:
        ki = (k - k0).astype(np.int64)
        used = np.zeros(int(k1 - k0) + 2, bool)
        used[ki] = True
        used[ki + 1] = True
        pos = np.cumsum(used) - 1
        return k0 + np.flatnonzero(used), pos[ki], pos[ki + 1]
    nodes = np.union1d(k, k + 1)
    return nodes, np.searchsorted(nodes, k), np.searchsorted(nodes, k + 1)
