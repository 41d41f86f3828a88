"""The real-time shader: one displayable frame (RGBA8, sRGB) per call, for sigma tables.

`render` returns the full `RenderResult` (float landing points, linear colour) that the harness
compares; `frame` is what a real-time loop would display, and what the 16 ms budget is about.
It computes the same landing points (the same `sigma_rays`, table and interpolation) and then,
instead of the float texture lookup of `scene.sample`:

- longitude and latitude by a polynomial atan2 (|error| <= 1e-7 rad, fitted below and tested;
  XLA's arctan2 costs ~20 ms per 2 M float32 elements on this CPU);
- a packed texture: sRGB-encoded 8-bit texels (IEC 61966-2-1, checked against colour-science
  in the tests), two horizontally adjacent texels per 64-bit word with the wrap column and the
  clamp row appended, so the bilinear footprint is two gathers; filtering in sRGB space with
  8-bit weights, as fixed-function GPU samplers do without sRGB decode;
- rows processed in tiles (`lax.map`), so that each intermediate XLA materialises stays in
  cache: on XLA CPU every 2 M-element intermediate otherwise costs 2-5 ms of memory traffic;
- two programs, texel indices then gathers and blending (see `_frame`);
- rows split over the local devices (`jax.shard_map` on `scene._devices.local_mesh`) when
  there are several and they divide the height: on XLA CPU one device runs on one core, so
  with XLA_FLAGS=--xla_force_host_platform_device_count=2 both cores of this machine shade
  (bit-identical pixels, tests/test_scale.py).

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
from ._render import _checked_table, sigma_landing, sigma_rays
from ._sigma import SigmaTable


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


def _tile_rows(height, target=60):
    """Largest divisor of height not above target (tiles must cover the image exactly)."""
    return max(d for d in range(1, min(height, target) + 1) if height % d == 0)


def _texel_rows(table: SigmaTable, obs, camera, th, tw, rows, cfg, radial):
    """Per pixel of a tile: the packed texel index k (bilinear footprint k, k+1, k+W, k+W+1)
    and one word w = tx | ty << 9 | on_sphere << 18 (8-bit weights in 256ths, 0..256)."""
    dt = jnp.dtype(cfg.dtype)
    status, _, L = sigma_landing(table, *sigma_rays(obs, camera, dt, rows, radial), cfg.interp)
    ok = status == Status.SPHERE
    L = [c.astype(jnp.float32) for c in L]
    lon = atan2_poly(L[1], L[0])
    lat = atan2_poly(L[2], jnp.sqrt(L[0] * L[0] + L[1] * L[1]))
    # Texel centres as in scene._sky: column i at longitude (i + 1/2)/W 2 pi - pi.
    fx = (lon + math.pi) * (tw / (2 * math.pi)) - 0.5
    fy = (math.pi / 2 - lat) * (th / math.pi) - 0.5
    fx = jnp.where(fx < 0, fx + tw, fx)
    x0 = jnp.minimum(jnp.floor(fx), tw - 1)
    y0 = jnp.clip(jnp.floor(fy), 0, th - 1)
    tx = jnp.floor(jnp.clip(fx - x0, 0.0, 1.0) * 256.0).astype(jnp.uint32)
    ty = jnp.floor(jnp.clip(fy - y0, 0.0, 1.0) * 256.0).astype(jnp.uint32)
    k = y0.astype(jnp.int32) * tw + x0.astype(jnp.int32)
    return k, tx | (ty << 9) | (ok.astype(jnp.uint32) << 18)


def _blend_rows(texels, tw, k, w):
    """Two gathers (the footprint's top and bottom pairs), bilinear in sRGB8, RGBA8 out."""
    pa, pb = texels[k], texels[k + tw]
    tx = (w & 511).astype(jnp.float32) * (1.0 / 256.0)
    ty = ((w >> 9) & 511).astype(jnp.float32) * (1.0 / 256.0)
    out = jnp.zeros(k.shape, jnp.uint64)
    m = np.uint64(255)
    for ch in range(3):
        s0, s1 = np.uint64(8 * ch), np.uint64(32 + 8 * ch)
        c00, c01 = ((pa >> s0) & m).astype(jnp.float32), ((pa >> s1) & m).astype(jnp.float32)
        c10, c11 = ((pb >> s0) & m).astype(jnp.float32), ((pb >> s1) & m).astype(jnp.float32)
        top = c00 + (c01 - c00) * tx
        bot = c10 + (c11 - c10) * tx
        v = (top + (bot - top) * ty + 0.5).astype(jnp.uint64)
        out = out | (v << np.uint64(8 * ch))
    alpha = np.uint64(255 << 24)
    return jnp.where((w >> 18) == 1, out | alpha, alpha).astype(jnp.uint32)


def _over_rows(mesh, body, replicated, per_row):
    """body(*replicated, *per_row) on this device's share of the leading axis of per_row
    (jax.shard_map over mesh), or on all of it when mesh is None."""
    if mesh is None:
        return body(*replicated, *per_row)
    specs = (P(),) * len(replicated) + (P(AXIS),) * len(per_row)
    return jax.shard_map(body, mesh=mesh, in_specs=specs, out_specs=P(AXIS))(*replicated, *per_row)


@ft.partial(jax.jit, static_argnames=("th", "tw", "cfg", "radial", "mesh"))
def _texel_program(table: SigmaTable, obs, camera, th, tw, cfg: FastConfig, radial: bool, mesh):
    _, y1 = sc.ndc_axes(camera, jnp.float32 if cfg.dtype == "float16" else jnp.dtype(cfg.dtype))
    tile = _tile_rows(camera.height // (1 if mesh is None else mesh.size))

    def body(table, obs, camera, y):
        return jax.lax.map(
            lambda yb: _texel_rows(table, obs, camera, th, tw, yb, cfg, radial),
            y.reshape(-1, tile),
        )

    return _over_rows(mesh, body, (table, obs, camera), (y1,))


@ft.partial(jax.jit, static_argnames=("tw", "mesh"))
def _blend_program(texels, tw, k, w, mesh):
    def body(texels, k, w):
        return jax.lax.map(lambda kw: _blend_rows(texels, tw, *kw), (k, w))

    return _over_rows(mesh, body, (texels,), (k, w)).reshape(-1, k.shape[-1])


def _frame(table: SigmaTable, obs, camera, tex: PackedTexture, cfg: FastConfig, radial: bool):
    """Two compiled programs, per tile of rows: landing points to texel indices and weights,
    then gathers and blending. The program boundary materialises k and w (8 bytes a pixel);
    fused into one program, XLA CPU ran the gathers behind the whole index computation and
    the frame took 10-30% longer (1920x1080, three alternating runs on the 2-core CPU:
    54-64 ms split against 67-77 ms fused; the pixels are bit-identical). With several
    local devices each program runs on every device's share of the rows (`_row_mesh`)."""
    mesh = _row_mesh(camera.height)
    if mesh is not None:
        table, obs, camera = _replicated((table, obs, camera))
    k, w = _texel_program(table, obs, camera, tex.height, tex.width, cfg, radial, mesh)
    return _blend_program(_replicated(tex.texels), tex.width, k, w, mesh)


def frame(scene: sc.Scene, config="sigma", *, table=None, texture: PackedTexture | None = None):
    """One displayable frame: (height, width) uint32 RGBA8 (R in the low byte), sRGB. Pass the
    `table` (rebuilt only when r_obs or r_sphere change) and the `pack_texture` result to skip
    that work between frames. Only sigma configurations have a real-time shader."""
    cfg = resolve(config)
    if cfg.table != "sigma":
        raise ValueError(
            f"frame() is the real-time shader of sigma-table configurations; config "
            f"{config!r} has table={cfg.table!r}: use fastpath.render for it."
        )
    table = _checked_table(scene, cfg, table)
    if texture is None:
        texture = pack_texture(scene.sky.texture)
    return _frame(table, scene.observer, scene.camera, texture, cfg, scene.observer.radial)


def rgba8(framebuffer):
    """(height, width) uint32 frame -> (height, width, 4) uint8 (R, G, B, A)."""
    return np.asarray(framebuffer).view(np.uint8).reshape(*np.shape(framebuffer), 4)
