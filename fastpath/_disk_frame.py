"""The real-time disk frame (issue 33, part 2): `fastpath.display` of a disk scene with a sigma
configuration, the same crossings as `fastpath.render` (`_sigma_disk`'s programs on the same
uniforms and disk table), coloured by the disk's emission
model (`scene._disk`: the procedural texture or the Page-Thorne blackbody, the shift on or
off) and composited over the sky's own frame. docs/physics.md §20. G = c = 1; lengths in
units of R.

The frame, after the sky's seven programs (`_sigma.display`, RGBA8):

1. the crossings, `render`'s programs (`_disk_programs`: the geometry, the stencils, the radii): per
   pixel the disk's K crossings (r, azimuth, hit, g) in the pipeline's dtype; for an opaque
   disk the first crossing on the disk (the one it shows, its azimuth and g alone), for a thin
   one all K;
2. the composite program: the sky's sRGB8 decoded (a 256-entry table) and, with sky.shift
   "doppler", shifted by its g (`_shift`: the shift table, as the sky-only frame does); the
   emission of the crossings shown (texture: `scene.disk_texture`, M(g) from the same shift
   table with the disk's shift "doppler"; blackbody: `scene.blackbody_table` at g T / WHITE_K,
   T from `scene.page_thorne_temperature`); opaque: the first crossing's colour where there
   is one, else the sky; thin: the sky plus every crossing's; then Reinhard's tone map on the
   luminance (0 EV, `diskio.tone_map`'s) and sRGB8.

A disk frame is always tone mapped: its emission is high dynamic range (a thin disk sums up
to K images; beaming scales a blackbody's and the shifted texture's intensity ~g^4), where the
sky-only frame is tone mapped only with its own shift. Against `render`'s colour the frame's
colour differs by the tables' readings: M(g) and the blackbody linear in log2 g at 1/256
octave (the render reads exact nodes 2^-14 apart), the sky's 8-bit texels, the output's 8 bits.

The disk table (`_sigma_disk.SigmaDiskTable`) is built per observer radius, like the sky table
(`fastpath.disk_table_for`, `_sigma_disk.disk_table`); `display` takes it to skip that work
between frames."""

import dataclasses
import functools as ft
import math
import types

import jax
import jax.numpy as jnp
import numpy as np

import scene as sc

from . import _shift
from ._disk_programs import (
    LATER_SHARE,
    block_gather,
    block_scatter,
    blocks_holding,
    blocks_shown,
    crossings_program,
    first_on_disk_program,
    gathers,
    geometry_program,
    n_blocks,
    stencils,
)
from ._sigma import sigma_uniforms
from ._sigma_disk import DiskUniforms, disk_table, disk_uniforms


@dataclasses.dataclass(frozen=True)
class DiskLook:
    """What the composite program reads of the disk, as static Python values (a change of
    the disk compiles the program again; the frames of one scene share it)."""

    emission: str
    shift: str
    opaque: bool
    r_inner: float
    r_outer: float
    R: float
    temperature: float

    @classmethod
    def of(cls, scene):
        d = scene.disk
        return cls(d.emission, d.shift, d.opacity == "opaque", float(d.r_inner),
                   float(d.r_outer), float(scene.R), float(d.temperature))  # fmt: skip


def frame_crossings(sf, du: DiskUniforms, opaque: bool):
    """The disk's crossings per pixel by `render`'s programs (`_disk_programs`: the geometry,
    the stencils, the radii): (r, azimuth, g, shown), each (H, W) for an opaque disk (its first
    crossing on the disk; shown where there is one), (H, W, K) for a thin one."""
    pg = geometry_program(sf, du)
    xs, end = stencils(du, pg)
    if opaque:
        return first_on_disk_program(du, pg, xs, end)
    r, az, hit, g = crossings_program(du, pg, xs, end)
    return r, az, g, hit


def _reading(look: DiskLook, shift_tab, bb_tab, r, g, shown):
    """Where each crossing reads its table (`scene.table_reading`): M(g)'s for the shifted
    texture, the blackbody's at g T / WHITE_K; None for the unshifted texture."""
    dt = r.dtype
    gg = jnp.where(shown & (g > 0), g, 1.0) if look.shift == "doppler" else jnp.ones_like(r)
    if look.emission == "texture":
        return sc.table_reading(shift_tab, gg) if look.shift == "doppler" else None
    disk = types.SimpleNamespace(r_inner=look.r_inner, R=look.R, temperature=look.temperature)
    T = sc.page_thorne_temperature(jnp.where(shown, r, look.r_inner), disk, jnp).astype(dt)
    return sc.table_reading(bb_tab, gg * T * (1.0 / sc.WHITE_K))


def _emission(look: DiskLook, shift_tab, bb_tab, r, az, shown, reading):
    """The linear colour (3 arrays) of crossings at (r, az) with their table reading, 0 where
    not shown."""
    dt = r.dtype
    if look.emission == "texture":
        rr = jnp.where(shown, r, look.r_inner)  # (radii where the pattern is finite)
        aa = jnp.where(shown, az, 0.0)
        rgb = sc.disk_texture(rr, aa, look.r_inner, look.r_outer, look.R, jnp).astype(dt)
        c = [rgb[..., k] for k in range(3)]
        if reading is not None:
            c = sc.apply_matrix(sc.table_matrix(shift_tab, *reading, dt), c)
    else:
        c = sc.table_colour(bb_tab, *reading, dt)
    return [jnp.where(shown, ck, 0.0) for ck in c]


def emission_capacity(count: int, n_blk: int):
    """The blocks (`_disk_programs.LATER_BLOCK` pixels each) a crossing's emission is computed
    on when count of the frame's n_blk blocks show it: count, at least n_blk / 8, rounded up to
    a power of two (at most three gathered programs per frame size, each compiled once as a
    moving view's count changes); None, every pixel, where that is not below n_blk."""
    cap = 1 << max(2, math.ceil(math.log2(max(1.0, count, n_blk * LATER_SHARE))))
    return cap if cap < n_blk else None


def _shown_emission(look, shift_tab, bb_tab, r, az, shown, reading, capacity):
    """`_emission` of one crossing's (H, W) arrays on the blocks that show it (`capacity` of
    them, `emission_capacity`; None: on every pixel): the same numbers, 0 where not shown.
    The M(g) reading alone took 51 ms on every pixel of a 1920x1080 m87 frame, 34 % of whose
    pixels show the disk (a thin disk's k >= 1: 0.1 %)."""
    if capacity is None:
        return _emission(look, shift_tab, bb_tab, r, az, shown, reading)
    idx, _ = blocks_holding(shown, capacity)
    rd = None if reading is None else tuple(block_gather(a, idx) for a in reading)
    em = _emission(look, shift_tab, bb_tab, block_gather(r, idx), block_gather(az, idx),
                   block_gather(shown, idx), rd)  # fmt: skip
    return [block_scatter(c, idx, r.shape) for c in em]


@ft.partial(jax.jit, static_argnames=("look", "sky_doppler"))
def _reading_program(g_sky, shift_tab, bb_tab, r, g, shown, look, sky_doppler):
    """The table readings (index, weight, scale) of the sky's g and of each crossing shown,
    materialised: gathered from inside the composite's loops with their index computation,
    XLA CPU took ~2x (as `_shift.shift_frame` found for the sky)."""
    sky = _shift._index_rows(shift_tab, g_sky) if sky_doppler else None
    if look.opaque:
        return sky, _reading(look, shift_tab, bb_tab, r, g, shown)
    K = r.shape[-1]
    return sky, [_reading(look, shift_tab, bb_tab, r[..., k], g[..., k], shown[..., k])
                 for k in range(K)]  # fmt: skip


@ft.partial(jax.jit, static_argnames=("look", "capacities"))
def _composite_program(rgba, shift_tab, bb_tab, r, az, shown, sky_reading, readings, look,
                       capacities):  # fmt: skip
    """The frame's pixels: the sky decoded (and shifted), the disk's crossings composited,
    tone mapped, sRGB8 (module docstring); each crossing's emission on `capacities[k]` blocks
    (`_shown_emission`)."""
    dt = r.dtype
    sky = _shift.decode_rows(rgba)
    if sky_reading is not None:
        sky = sc.apply_matrix(sc.table_matrix(shift_tab, *sky_reading, jnp.float32), sky)
    sky = [c.astype(dt) for c in sky]
    if look.opaque:
        em = _shown_emission(look, shift_tab, bb_tab, r, az, shown, readings, capacities[0])
        out = [jnp.where(shown, em[k], sky[k]) for k in range(3)]
    else:
        out = sky
        for k in range(r.shape[-1]):
            em = _shown_emission(look, shift_tab, bb_tab, r[..., k], az[..., k], shown[..., k],
                                 readings[k], capacities[k])  # fmt: skip
            out = [out[c] + em[c] for c in range(3)]
    return _shift.tone_encode([c.astype(jnp.float32) for c in out])


def display_disk(scene, cfg, table, rgba, g_sky, dtab=None):
    """The disk frame (H, W) uint32 RGBA8 from the sky's own (unshifted) frame rgba, the sky's
    g (None without its shift) and the disk table (built here when None)."""
    if dtab is None:
        dtab = disk_table(scene, cfg, table)
    dt = jnp.dtype(cfg.dtype)
    obs = scene.observer
    sf = sigma_uniforms(table, obs, scene.camera, cfg, obs.radial)
    du = disk_uniforms(dtab, scene, dt)
    look = DiskLook.of(scene)
    r, az, g, shown = frame_crossings(sf, du, look.opaque)
    sky_doppler = g_sky is not None
    tabs = sc.shift_table("float32"), sc.blackbody_table("float32")
    sky_reading, readings = _reading_program(g_sky if sky_doppler else jnp.zeros((), dt), *tabs,
                                             r, g, shown, look, sky_doppler)  # fmt: skip
    n_pix = r.shape[0] * r.shape[1]
    K = 1 if look.opaque else r.shape[-1]
    # Gathered only where the emission reads M(g) (the shifted texture; `_shown_emission`)
    # in a frame that gathers (`gathers`, as the stencils). The blackbody's colour is 6 reads
    # of its table: gathered, the m87 frame took 12-18 ms more (1920x1080, paired); the
    # unshifted texture's pattern is 5 ms on every pixel.
    shifted_texture = look.emission == "texture" and look.shift == "doppler"
    if not (shifted_texture and gathers(n_pix)):
        caps = (None,) * K
    else:
        n_blk = n_blocks(n_pix)
        caps = tuple(emission_capacity(int(c), n_blk) for c in np.asarray(blocks_shown(shown)))
    return _composite_program(rgba, *tabs, r, az, shown, sky_reading, readings, look, caps)
