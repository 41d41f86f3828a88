"""The real-time shader: one displayable frame (RGBA8, sRGB) per call, for sigma tables (below)
and for the thesis's psi tables (`_psi_frame`: `render`'s own geometry, then the same texture
path).

`render` returns the full `RenderResult` (float landing points, linear colour) that the harness
compares; `frame` is what a real-time loop would display, and what the 16 ms budget is about.
It computes the same landing points (the same per-frame constants, `sigma_geometry`, table
columns and interpolation) and then, instead of the float texture lookup of `scene.sample`:

- longitude and latitude by a polynomial atan2 (|error| <= 1e-7 rad, fitted below and tested;
  XLA's arctan2 costs ~20 ms per 2 M float32 elements on this CPU);
- a packed texture: sRGB-encoded 8-bit texels (IEC 61966-2-1, checked against colour-science
  in the tests), two horizontally adjacent texels per 64-bit word with the wrap column and the
  clamp row appended, so the bilinear footprint is two gathers; filtering in sRGB space with
  8-bit weights, as fixed-function GPU samplers do without sRGB decode;
- seven small programs instead of one (see `_frame`): the per-frame constants
  (`render`'s `sigma_frame`), then per pixel the geometry, the table lookup, the angles, the
  texel words, the texel gathers and the blend, each boundary materialising a few arrays on
  purpose, because XLA CPU's fusion otherwise repeats work per pixel (measured in `_frame`);
- the bilinear blend in integer arithmetic (exact, so the same bytes as the float form);
- rows split over the local devices (`jax.shard_map` on `scene._devices.local_mesh`) when
  there are several and they divide the height (bit-identical pixels, tests/test_scale.py).
  XLA CPU already spreads one device's large loops over the cores, so on this 2-core machine
  two devices are no faster than one for this pipeline (alternating runs of `benchmarks
  timing` at 1920x1080: 1 device 40.1 and 46.8 ms, 2 devices 41.5 and 42.1 ms); the split
  remains for machines with more cores than XLA's per-loop partitioning uses.

XLA CPU's unit costs behind this design, the profile of a frame, its floor on the 2-core CPU
(23-25 ms against the 16 ms budget) and the alternatives measured: docs/performance.md.

Pixels off the sphere are opaque black. G = c = 1; lengths in units of R."""

import functools as ft
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import NamedSharding
from jax.sharding import PartitionSpec as P

import scene as sc
from scene import Status
from scene._devices import AXIS, local_mesh

from ._config import FastConfig, resolve
from ._render import (
    SigmaFrame,
    _checked_table,
    _cos_sin,
    _psi_landing,
    _psi_rays,
    landing_direction,
    sigma_frame,
    sigma_geometry,
)
from ._sigma import SigmaTable, interpolate_columns


def _fit_atan(degree=7):
    """atan(t) ~ t P(t^2) on [0, 1], least squares on Chebyshev points (deterministic)."""
    t = 0.5 + 0.5 * np.cos(np.linspace(0.0, np.pi, 512))
    t = np.concatenate([t, [0.0, 1.0]])
    y = np.where(t > 0, np.arctan(t) / np.where(t > 0, t, 1.0), 1.0)
    return tuple(float(c) for c in np.polyfit(t * t, y, degree))


_ATAN = _fit_atan()


def atan2_poly(y, x):
    """arctan2 from one division and a degree-7 polynomial in t^2 (t = min/max of |x|, |y|)."""
    ax, ay = jnp.abs(x), jnp.abs(y)
    mx, mn = jnp.maximum(ax, ay), jnp.minimum(ax, ay)
    t = mn / jnp.where(mx > 0, mx, 1.0)
    t2 = t * t
    p = jnp.full_like(t, _ATAN[0])
    for c in _ATAN[1:]:
        p = p * t2 + c
    a = p * t
    a = jnp.where(ay > ax, math.pi / 2 - a, a)
    a = jnp.where(x < 0, math.pi - a, a)
    return jnp.where(y < 0, -a, a)


def srgb_encode(linear):
    """IEC 61966-2-1 sRGB encoding of linear values in [0, 1] (numpy; used once per texture;
    fastpath must run where colour-science is not installed, and the tests compare this with
    colour.cctf_encoding)."""
    c = np.clip(np.asarray(linear, np.float64), 0.0, 1.0)
    return np.where(
        c <= 0.0031308, 12.92 * c, 1.055 * np.power(np.maximum(c, 0.0031308), 1 / 2.4) - 0.055
    )


class PackedTexture(eqx.Module):
    """texels: ((H + 1) * W,) uint64, word k = texel k | texel k+1 << 32 (RGB8 each), rows of
    the (H + 1) x (W + 1) texture with the wrap column and a copy of the last row."""

    texels: jnp.ndarray
    height: int = eqx.field(static=True)
    width: int = eqx.field(static=True)


def pack_texture(texture) -> PackedTexture:
    """Linear float (H, W, 3) texture -> `PackedTexture` (needs 64-bit integers: JAX x64)."""
    if not jax.config.read("jax_enable_x64"):
        raise ValueError("fastpath.frame needs JAX_ENABLE_X64=1 (64-bit packed texels).")
    t = np.asarray(texture, np.float32)
    q = np.clip(np.round(srgb_encode(t) * 255.0), 0, 255).astype(np.uint64)
    u = q[..., 0] | (q[..., 1] << np.uint64(8)) | (q[..., 2] << np.uint64(16))
    u = np.concatenate([u, u[:, :1]], axis=1)
    u = np.concatenate([u, u[-1:]], axis=0)
    pair = u[:, :-1] | (u[:, 1:] << np.uint64(32))
    return PackedTexture(
        texels=_replicated(jnp.asarray(pair.reshape(-1))), height=t.shape[0], width=t.shape[1]
    )


def _replicated(tree):
    """tree copied to every local device (a no-op with one device, or when it already is)."""
    mesh = local_mesh()
    return tree if mesh.size == 1 else jax.device_put(tree, NamedSharding(mesh, P()))


def _row_mesh(height):
    """The local mesh when there are several devices and they divide the rows, else None."""
    mesh = local_mesh()
    return mesh if mesh.size > 1 and height % mesh.size == 0 else None


def _geometry_rows(sf: SigmaFrame, y):
    """Rows at NDC y: the node coordinate x with the status folded into its sign (x >= 0
    for SPHERE, -1 - x otherwise) and p = k_perp/|k| (`sigma_geometry`)."""
    status, x, p = sigma_geometry(sf, y)
    return jnp.where(status == Status.SPHERE, x, -1.0 - x), p[0], p[1]


def _lookup_rows(sf: SigmaFrame, xs, interp):
    """A and Q interpolated at the node coordinate unfolded from xs (2 or 4 gathers each)."""
    x = jnp.where(xs >= 0, xs, -1.0 - xs)
    return interpolate_columns(sf.A, x, interp), interpolate_columns(sf.Q, x, interp)


def _lon_lat(L):
    """Longitude and latitude of a direction's 3 components (float32, polynomial atan2)."""
    L = [c.astype(jnp.float32) for c in L]
    lon = atan2_poly(L[1], L[0])
    return lon, atan2_poly(L[2], jnp.sqrt(L[0] * L[0] + L[1] * L[1]))


def _angles_rows(basis, A, Q, p0, p1):
    """The landing direction A r_hat + Q (p_theta theta_hat + p_phi phi_hat) (as in
    `render`) to longitude and latitude (float32, polynomial atan2)."""
    return _lon_lat(landing_direction(basis, A, Q, p0, p1))


def _psi_angles_rows(status, cd, sd, t, r_hat):
    """A psi table's landing point (`render`'s `_psi_landing`, from its `_psi_rays` and
    `_cos_sin`) to longitude, latitude and the sign marker `_texel_rows` reads (0 on the
    sphere, -1 off it)."""
    lon, lat = _lon_lat(_psi_landing(status, cd, sd, t, r_hat))
    return lon, lat, jnp.where(status == Status.SPHERE, 0.0, -1.0).astype(jnp.float32)


def _texel_rows(lon, lat, xs, th, tw):
    """Per pixel the packed texel index k (bilinear footprint k, k+1, k+W, k+W+1) and one
    word w = tx | ty << 9 | on_sphere << 18 (8-bit weights in 256ths, 0..256), int32."""
    # Texel centres as in scene._sky: column i at longitude (i + 1/2)/W 2 pi - pi.
    fx = (lon + math.pi) * (tw / (2 * math.pi)) - 0.5
    fy = (math.pi / 2 - lat) * (th / math.pi) - 0.5
    fx = jnp.where(fx < 0, fx + tw, fx)
    x0 = jnp.minimum(jnp.floor(fx), tw - 1)
    y0 = jnp.clip(jnp.floor(fy), 0, th - 1)
    tx = jnp.floor(jnp.clip(fx - x0, 0.0, 1.0) * 256.0).astype(jnp.int32)
    ty = jnp.floor(jnp.clip(fy - y0, 0.0, 1.0) * 256.0).astype(jnp.int32)
    k = y0.astype(jnp.int32) * tw + x0.astype(jnp.int32)
    return k, tx | (ty << 9) | ((xs >= 0).astype(jnp.int32) << 18)


def _gather_rows(texels, tw, k):
    """The footprint's top and bottom texel pairs (two gathers from a materialised index)."""
    return texels.at[k].get(mode="clip"), texels.at[k + tw].get(mode="clip")


def _blend_rows(pa, pb, w):
    """Bilinear in sRGB8, in integers, RGBA8 out. Per channel top = 256 c00 + (c01 - c00) tx
    and bottom likewise are exact; the result (256 top + (bottom - top) ty + 2^15) >> 16 is
    the float form c00 + (c01 - c00) tx/256 ... rounded half up, which is exact in float32
    too (at most 24 significant bits), so both give the same bytes."""
    tx = w & 511
    ty = (w >> 9) & 511
    out = jnp.zeros(w.shape, jnp.uint32)
    m = np.uint64(255)
    for ch in range(3):
        s0, s1 = np.uint64(8 * ch), np.uint64(32 + 8 * ch)
        c00, c01 = ((pa >> s0) & m).astype(jnp.int32), ((pa >> s1) & m).astype(jnp.int32)
        c10, c11 = ((pb >> s0) & m).astype(jnp.int32), ((pb >> s1) & m).astype(jnp.int32)
        top = c00 * 256 + (c01 - c00) * tx
        bot = c10 * 256 + (c11 - c10) * tx
        v = (top * 256 + (bot - top) * ty + 32768) >> 16
        out = out | (v.astype(jnp.uint32) << (8 * ch))
    alpha = np.uint32(255 << 24)
    return jnp.where((w >> 18) == 1, out | alpha, alpha)


def _over_rows(mesh, body, replicated, per_row):
    """body(*replicated, *per_row) on this device's share of the leading axis of per_row
    (jax.shard_map over mesh), or on all of it when mesh is None."""
    if mesh is None:
        return body(*replicated, *per_row)
    specs = (P(),) * len(replicated) + (P(AXIS),) * len(per_row)
    return jax.shard_map(body, mesh=mesh, in_specs=specs, out_specs=P(AXIS))(*replicated, *per_row)


@ft.partial(jax.jit, static_argnames=("mesh",))
def _geometry_program(sf, y, mesh):
    return _over_rows(mesh, _geometry_rows, (sf,), (y,))


@ft.partial(jax.jit, static_argnames=("interp", "mesh"))
def _lookup_program(sf, xs, interp, mesh):
    return _over_rows(mesh, lambda sf, xs: _lookup_rows(sf, xs, interp), (sf,), (xs,))


@ft.partial(jax.jit, static_argnames=("mesh",))
def _angles_program(basis, A, Q, p0, p1, mesh):
    return _over_rows(mesh, _angles_rows, (basis,), (A, Q, p0, p1))


_psi_angles_program = jax.jit(_psi_angles_rows)


@ft.partial(jax.jit, static_argnames=("th", "tw", "mesh"))
def _texel_program(lon, lat, xs, th, tw, mesh):
    return _over_rows(mesh, ft.partial(_texel_rows, th=th, tw=tw), (), (lon, lat, xs))


@ft.partial(jax.jit, static_argnames=("tw", "mesh"))
def _gather_program(texels, k, tw, mesh):
    return _over_rows(mesh, lambda t, k: _gather_rows(t, tw, k), (texels,), (k,))


@ft.partial(jax.jit, static_argnames=("mesh",))
def _blend_program(pa, pb, w, mesh):
    return _over_rows(mesh, _blend_rows, (), (pa, pb, w))


def _frame(table: SigmaTable, obs, camera, tex: PackedTexture, cfg: FastConfig, radial: bool):
    """Seven compiled programs: the per-frame constants (`sigma_frame`), then per pixel the
    geometry (node coordinate with the status in its sign, p), the table lookup (A, Q), the
    angles (lon, lat), the texel words (k, w), the gathers and the blend. Each boundary
    materialises a few arrays on purpose. Fused, XLA CPU evaluated per-frame scalar work
    (tan of the field of view, casts, 1/r_obs) inside every per-pixel loop, recomputed shared
    per-pixel values in each of up to 14 loops (one per output, or per "expensive" operand
    with several uses), and emitted gathers with their index computation inside a scalar
    loop. Measured on the 2-core CPU at 1920x1080 (one device; XLA uses both cores), same
    bytes out: the landing-to-texel part took 85 ms in one program against 7 + 5 + 10 ms in
    three; the gathers and blend 18 ms fused against 6 + 2.5 ms split (with the integer
    blend); the whole frame 60-61 ms before against 32-34 ms (`benchmarks timing`, 2 devices,
    alternating runs). With several local devices every per-pixel program runs on each
    device's share of the rows (`_row_mesh`)."""
    mesh = _row_mesh(camera.height)
    sf = sigma_frame(table, obs, camera, cfg, radial)
    texels = tex.texels
    if mesh is not None:
        sf, texels = _replicated((sf, texels))
    k, w = _texel_words(sf, tex, cfg, mesh)
    pa, pb = _gather_program(texels, k, tex.width, mesh)
    return _blend_program(pa, pb, w, mesh)


def _texel_words(sf: SigmaFrame, tex: PackedTexture, cfg: FastConfig, mesh):
    """A sigma frame's per-pixel texel index and weights word (`_texel_rows`): the
    geometry, lookup, angles and texel programs."""
    xs, p0, p1 = _geometry_program(sf, sf.co.y1, mesh)
    A, Q = _lookup_program(sf, xs, cfg.interp, mesh)
    lon, lat = _angles_program(sf.co.basis, A, Q, p0, p1, mesh)
    return _texel_program(lon, lat, xs, tex.height, tex.width, mesh)


def _psi_frame(table, obs, camera, tex: PackedTexture, cfg: FastConfig):
    """The thesis's pipeline (psi tables) as a displayable frame: `render`'s own programs for
    directions, aberration, tilt, psi, table lookup, cos and sin of dphi (`_psi_rays`,
    `_cos_sin`; so the statuses are `render`'s, bit for bit), its landing point arithmetic
    (`_psi_landing`) in the angles program, then the real-time texture path of sigma frames
    (polynomial angles, texel words, gathers, integer blend) instead of `scene.sample`,
    whose two XLA arctan2 cost ~20 ms each at 1920x1080 on the 2-core CPU. One device:
    `_psi_rays` is not split over rows."""
    status, dphi, t, r_hat = _psi_rays(table, obs, camera, cfg)
    cd, sd = _cos_sin(dphi)
    lon, lat, on = _psi_angles_program(status, cd, sd, t, r_hat)
    k, w = _texel_program(lon, lat, on, tex.height, tex.width, None)
    pa, pb = _gather_program(tex.texels, k, tex.width, None)
    return _blend_program(pa, pb, w, None)


def frame(scene: sc.Scene, config="sigma", *, table=None, texture: PackedTexture | None = None):
    """One displayable frame: (height, width) uint32 RGBA8 (R in the low byte), sRGB. Pass the
    `table` (rebuilt only when r_obs or r_sphere change) and the `pack_texture` result to skip
    that work between frames. Sigma and psi (thesis) tables have a real-time shader; the
    per-pixel analytic variant ("exact", seconds a frame) has none."""
    cfg = resolve(config)
    if cfg.table not in ("sigma", "psi"):
        raise ValueError(
            f"frame() is the real-time shader of table configurations (sigma or psi); config "
            f"{config!r} has table={cfg.table!r}: use fastpath.render for it."
        )
    table = _checked_table(scene, cfg, table)
    if texture is None:
        texture = pack_texture(scene.sky.texture)
    if cfg.table == "psi":
        return _psi_frame(table, scene.observer, scene.camera, texture, cfg)
    return _frame(table, scene.observer, scene.camera, texture, cfg, scene.observer.radial)


def rgba8(framebuffer):
    """(height, width) uint32 frame -> (height, width, 4) uint8 (R, G, B, A)."""
    return np.asarray(framebuffer).view(np.uint8).reshape(*np.shape(framebuffer), 4)
