"""The sigma disk's per-pixel programs (issue 33): a frame's crossings of the disk's plane from
`_sigma_disk`'s uniforms and table, `render`'s and `fastpath.display`'s alike (docs/physics.md
§20). G = c = 1; lengths in units of R.

The crossings run as programs of their own: the geometry, the stencils, the radii (with the
azimuths and g). Fused into one, XLA CPU evaluated the stencils once per output of the fusion
(12 for K = 3): a 1920x1080 frame's crossings took 245-323 ms, the sky's frame 36-49 ms
(2026-12-24).

The stencils of k >= 1 run only on the pixels whose ray reaches phi_1 = phi_0 + pi: elsewhere
no crossing k >= 1 exists (`_sigma_disk.radius_of` gives NaN wherever phi_0 + k pi is past the
ray's end, whatever x). The blocks of pixels holding them are gathered (`LATER_BLOCK`,
`LATER_SHARE`), read there and scattered back; a frame with more (a view whose rays wind
past pi almost everywhere) runs every stencil on every pixel instead. Per
pixel the numbers are the same arithmetic either way (tests/test_disk_frame.py compares the
two paths bit for bit). Measured at 1920x1080 on the disk catalogue (this 2-core AMD EPYC,
2026-12-25): the pixels reaching phi_1 are 0.29 % of m87's, 3.3 % of static-10's and 6.6 % of
fall-inside's, and reach phi_2 0.01 %, 0.07 % and 0.3 %."""

import functools as ft
import math

import jax
import jax.numpy as jnp
import numpy as np

from ._sigma_disk import (
    DiskUniforms,
    PixelGeometry,
    _atan2,
    azimuth_of,
    disk_table,
    disk_uniforms,
    end_of,
    pixel_geometry,
    radius_of,
    ratio_of,
    x_of,
)

# The gathered stencils of k >= 1 run on blocks of LATER_BLOCK consecutive pixels of a row
# (the frame flattened; a block is gathered where any of its pixels reaches phi_0 + pi), at
# most LATER_SHARE of the frame's blocks (`later_capacity`). Blocks, not pixels: `nonzero`
# over 1920x1080 pixels took 40 ms on XLA CPU (the k = 0 stencil and the ends 14 ms), over
# its 129,600 blocks of 16 a sixteenth of that. The blocks holding such a pixel at 1920x1080:
# 0.50 % of m87's, 3.8 % of static-10's, 8.2 % of fall-inside's (blocks of 8: 0.38, 3.6 and
# 7.3 %; of 64: 1.4, 5.5 and 13.7 %). LATER_SHARE 1/8 holds fall-inside's.
LATER_BLOCK = 16
LATER_SHARE = 1 / 8
# Frames of fewer pixels read every stencil on every pixel (one program; a 256x256 frame's
# stencils took 1.5 ms here): the gathered path compiles two more programs per frame size,
# ~0.7-1.1 s each size on this CPU, which the tests' and the gate's small frames (16x9 to
# 160x90) would pay for nothing.
MIN_GATHERED = 1 << 16


def gathers(n_pixels: int) -> bool:
    """Whether a frame of n_pixels gathers (the stencils of k >= 1 here, the shifted texture's
    emission in `_disk_frame`): at `MIN_GATHERED` pixels or more, on XLA CPU, where it was
    measured. On a GPU every pixel's programs run, as `make bench-gpu` timed them: the
    gathered path's two host round trips a frame (the counts that pick its programs) are
    unmeasured there against its 1 ms goal."""
    return n_pixels >= MIN_GATHERED and jax.default_backend() == "cpu"


def later_capacity(n_pixels: int) -> int:
    """The gathered stencils' size in blocks for a frame of n_pixels: LATER_SHARE of its
    blocks rounded up to a power of two, at least 4 (one program per frame size)."""
    return 1 << max(2, math.ceil(math.log2(max(1.0, n_blocks(n_pixels) * LATER_SHARE))))


def _blocks(a, fill):
    """The flat frame a (H, W) as (n_blocks, LATER_BLOCK), padded with fill."""
    flat = a.reshape(-1)
    pad = -flat.size % LATER_BLOCK
    return jnp.pad(flat, (0, pad), constant_values=fill).reshape(-1, LATER_BLOCK)


def n_blocks(n_pixels: int) -> int:
    """The blocks of LATER_BLOCK pixels a frame of n_pixels is read in (the last padded)."""
    return -(-n_pixels // LATER_BLOCK)


def _held(mask):
    """Per block (n_blocks,) whether it holds a pixel of the frame's mask (H, W)."""
    return _blocks(mask, False).any(axis=1)


def blocks_holding(mask, capacity: int):
    """The blocks (capacity,) holding a pixel of the frame's mask (H, W), padded with the
    block count, and their number (in a jitted caller)."""
    held = _held(mask)
    (idx,) = jnp.nonzero(held, size=capacity, fill_value=held.size)
    return idx, jnp.sum(held, dtype=jnp.int32)


@jax.jit
def blocks_shown(shown):
    """The number of blocks holding a pixel that shows each crossing, (K,), of a thin disk's
    shown (H, W, K) or an opaque disk's (H, W) (then (1,))."""
    s = shown[..., None] if shown.ndim == 2 else shown
    return jnp.stack([jnp.sum(_held(s[..., k]), dtype=jnp.int32) for k in range(s.shape[-1])])


def block_gather(a, idx, fill=0):
    """The frame a (H, W) at the blocks idx: (len(idx), LATER_BLOCK) (an index past the last
    block reads it)."""
    return _blocks(a, fill).at[idx].get(mode="clip")


def block_scatter(v, idx, shape):
    """The blocks v (len(idx), LATER_BLOCK) at idx in a frame of shape (H, W), 0 elsewhere
    (an index past the last block is dropped)."""
    n = math.prod(shape)
    out = jnp.zeros((n_blocks(n), LATER_BLOCK), v.dtype).at[idx].set(v, mode="drop")
    return out.reshape(-1)[:n].reshape(shape)


@jax.jit
def geometry_program(sf, du: DiskUniforms) -> PixelGeometry:
    """The `PixelGeometry` of every pixel of the frame of uniforms sf."""
    return pixel_geometry(du, sf.sk, sf.co, sf.co.x1[None, :], sf.co.y1[:, None])


@jax.jit
def stencil_program(du: DiskUniforms, pg: PixelGeometry):
    """x at each crossing k = 0 .. K - 1 on every pixel, (H, W, K), and the ray's end (H, W)."""
    xs = jnp.stack([x_of(du, pg.xn, pg.phi0, k, pg.w) for k in range(du.n_orders)], axis=-1)
    return xs, end_of(du, pg)


@ft.partial(jax.jit, static_argnames=("capacity",))
def first_stencil_program(du: DiskUniforms, pg: PixelGeometry, capacity: int):
    """x at crossing 0 (H, W), the ray's end (H, W), the blocks (capacity,) holding a pixel
    whose ray reaches phi_0 + pi (padded with the block count) and their number."""
    x0 = x_of(du, pg.xn, pg.phi0, 0, pg.w)
    end = end_of(du, pg)
    idx, count = blocks_holding(pg.phi0 + math.pi <= end, capacity)  # radius_of's test, k = 1
    return x0, end, idx, count


@jax.jit
def later_stencil_program(du: DiskUniforms, pg: PixelGeometry, x0, idx):
    """x at each crossing (H, W, K): x0, and at crossings k >= 1 the stencils of the blocks
    idx (`first_stencil_program`'s), 0 in the others (whose rays end before phi_0 + pi)."""
    xn, phi0, w = (block_gather(a, idx, 1.0) for a in (pg.xn, pg.phi0, pg.w))
    cols = [x0]
    for k in range(1, du.n_orders):
        cols.append(block_scatter(x_of(du, xn, phi0, k, w), idx, x0.shape))
    return jnp.stack(cols, axis=-1)


def stencils(du: DiskUniforms, pg: PixelGeometry, capacity: int | None = None):
    """(x at each crossing (H, W, K), the ray's end (H, W)): crossing 0 on every pixel, the
    later ones on the blocks gathered (module docstring), at most `capacity` (default
    `later_capacity` of the frame); on every pixel where more blocks than that hold a ray
    reaching phi_0 + pi and (capacity None) in frames that do not gather (`gathers`).
    Where a ray ends before phi_k, x_k is not its stencil's (0, or the stencil of a block
    gathered for a neighbour): `radius_of` reads no x there."""
    if du.n_orders == 1 or (capacity is None and not gathers(pg.xn.size)):
        return stencil_program(du, pg)
    cap = later_capacity(pg.xn.size) if capacity is None else int(capacity)
    x0, end, idx, count = first_stencil_program(du, pg, cap)
    if int(count) > cap:
        return stencil_program(du, pg)
    return later_stencil_program(du, pg, x0, idx), end


@jax.jit
def crossings_program(du: DiskUniforms, pg: PixelGeometry, xs, end):
    """(r, azimuth, hit, g), each (H, W, K), of the K crossings from their x (H, W, K)."""
    rs, azs, hits, gs = [], [], [], []
    for k in range(du.n_orders):
        r, hit = radius_of(du, pg, xs[..., k], end, k)
        rs.append(r)
        azs.append(azimuth_of(pg, r, k))
        hits.append(hit)
        gs.append(ratio_of(du, pg, r, hit))
    return tuple(jnp.stack(a, axis=-1) for a in (rs, azs, hits, gs))


@jax.jit
def first_on_disk_program(du: DiskUniforms, pg: PixelGeometry, xs, end):
    """(r, azimuth, g, shown), each (H, W), of each pixel's first crossing on the disk (what
    an opaque disk shows; shown where there is one), the same numbers as `crossings_program`
    gives that crossing."""
    r, hit = radius_of(du, pg, xs[..., 0], end, 0)
    first = jnp.zeros(r.shape, jnp.int32)
    shown = hit
    for k in range(1, du.n_orders):
        rk, hk = radius_of(du, pg, xs[..., k], end, k)
        take = hk & ~shown
        r = jnp.where(take, rk, r)
        first = jnp.where(take, k, first)
        shown = shown | hk
    odd = (first % 2) == 1
    ny, nx = jnp.where(odd, -pg.ny, pg.ny), jnp.where(odd, -pg.nx, pg.nx)
    az = jnp.where(jnp.isnan(r), jnp.nan, _atan2(ny, nx))
    return r, az, ratio_of(du, pg, r, shown), shown


def crossings(sf, du: DiskUniforms):
    """The K crossings (r, azimuth, hit, g), each (H, W, K), of the frame of uniforms sf."""
    pg = geometry_program(sf, du)
    return crossings_program(du, pg, *stencils(du, pg))


def render_disk(scene, cfg, table, uniforms):
    """The disk's crossings per pixel, (r, azimuth, hit, g), each (H, W, K) numpy (r and the
    azimuth in the configuration's dtype, NaN where the ray has ended before the crossing;
    g 0 off the disk), from the sigma table's nodes and the frame's uniforms
    (`_sigma.sigma_uniforms`)."""
    du = disk_uniforms(disk_table(scene, cfg, table), scene, jnp.dtype(cfg.dtype))
    return tuple(np.asarray(a) for a in crossings(uniforms, du))
