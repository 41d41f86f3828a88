"""The real-time texture path of the displayed frame (`fastpath.display`): per pixel, from a
landing direction to an RGBA8 sRGB pixel, as a fixed-function GPU sampler would do it, shared
by every pipeline that has a frame (sigma and the thesis's psi):

- longitude and latitude by a polynomial atan2 (|error| <= 1e-7 rad, fitted below and tested;
  XLA's arctan2 is far dearer, docs/performance.md);
- a packed texture: sRGB-encoded 8-bit texels (IEC 61966-2-1, checked against colour-science
  in the tests), two horizontally adjacent texels per 64-bit word with the wrap column and the
  clamp row appended, so the bilinear footprint is two gathers; filtering in sRGB space with
  8-bit weights, as fixed-function GPU samplers do without sRGB decode;
- separate small programs (texel words, gathers, blend), each boundary materialising a few
  arrays on purpose, because XLA CPU's fusion otherwise repeats work per pixel
  (docs/performance.md, "Why the per-pixel programs are shaped as they are");
- the bilinear blend in integer arithmetic (exact, so the same bytes as the float form);
- rows split over the local devices (`jax.shard_map` on `scene.local_mesh`) when there are
  several and they divide the height (bit-identical pixels, tests/test_scale.py).

Pixels off the sphere are opaque black."""

import functools as ft
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import NamedSharding
from jax.sharding import PartitionSpec as P

from scene import MESH_AXIS, local_mesh


def _fit_atan(degree=7):
    """atan(t) ~ t P(t^2) on [0, 1], least squares on Chebyshev points (deterministic)."""
    t = 0.5 + 0.5 * np.cos(np.linspace(0.0, np.pi, 512))
    t = np.concatenate([t, [0.0, 1.0]])
    y = np.where(t > 0, np.arctan(t) / np.where(t > 0, t, 1.0), 1.0)
    return tuple(float(c) for c in np.polyfit(t * t, y, degree))


_ATAN = _fit_atan()


def atan2_poly(y, x):
    """arctan2 from one division and a degree-7 polynomial in t^2 (t = min/max of |x|, |y|).

    |error| <= 1e-7 rad (module doc).

    **Arguments:**

    - `y`, `x`: arrays (broadcasting).

    **Returns:**

    The angle (rad, in [-pi, pi]) of the broadcast shape, in the inputs' dtype.
    """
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


def srgb_encode(linear, xp=np):
    """IEC 61966-2-1 sRGB encoding of linear values in [0, 1] (clipped).

    fastpath must run where colour-science is not installed, and the tests compare this with
    colour.cctf_encoding.

    **Arguments:**

    - `linear`: linear values, any shape.
    - `xp`: numpy (default; in float64, once per texture) or jax.numpy (in the values' dtype:
      the shifted frame, `_shift`).

    **Returns:**

    The encoded values in [0, 1], of the shape of `linear`.
    """
    c = xp.clip(np.asarray(linear, np.float64) if xp is np else linear, 0.0, 1.0)
    return xp.where(
        c <= 0.0031308, 12.92 * c, 1.055 * xp.power(xp.maximum(c, 0.0031308), 1 / 2.4) - 0.055
    )


class PackedTexture(eqx.Module):
    """The sky texture packed for the real-time shader (`pack_texture`).

    **Fields:**

    - `texels`: ((H + 1) * W,) uint64, word k = texel k | texel k+1 << 32 (RGB8 each): rows of
      the (H + 1) x (W + 1) texture with the wrap column and a copy of the last row.
    - `height`: H, the texture's height (static).
    - `width`: W, the texture's width (static).
    """

    texels: jnp.ndarray
    height: int = eqx.field(static=True)
    width: int = eqx.field(static=True)


def pack_texture(texture) -> PackedTexture:
    """Pack a linear float texture into sRGB8 texel pairs for the real-time shader.

    **Arguments:**

    - `texture`: (H, W, 3) linear float RGB (cast to float32).

    **Returns:**

    A `PackedTexture` of H x W texels, replicated on every local device.

    **Raises:**

    - `ValueError` without JAX x64 (64-bit integers are needed).
    """
    if not jax.config.read("jax_enable_x64"):
        raise ValueError("fastpath.display needs JAX_ENABLE_X64=1 (64-bit packed texels).")
    t = np.asarray(texture, np.float32)
    q = np.clip(np.round(srgb_encode(t) * 255.0), 0, 255).astype(np.uint64)
    u = q[..., 0] | (q[..., 1] << np.uint64(8)) | (q[..., 2] << np.uint64(16))
    u = np.concatenate([u, u[:, :1]], axis=1)
    u = np.concatenate([u, u[-1:]], axis=0)
    pair = u[:, :-1] | (u[:, 1:] << np.uint64(32))
    return PackedTexture(
        texels=replicated(jnp.asarray(pair.reshape(-1))), height=t.shape[0], width=t.shape[1]
    )


def replicated(tree):
    """tree copied to every local device (a no-op with one device, or when it already is)."""
    mesh = local_mesh()
    return tree if mesh.size == 1 else jax.device_put(tree, NamedSharding(mesh, P()))


def row_mesh(height):
    """The local mesh when there are several devices and they divide the rows, else None."""
    mesh = local_mesh()
    return mesh if mesh.size > 1 and height % mesh.size == 0 else None


def lon_lat(L):
    """Longitude and latitude of a direction's 3 components (float32, polynomial atan2)."""
    L = [c.astype(jnp.float32) for c in L]
    lon = atan2_poly(L[1], L[0])
    return lon, atan2_poly(L[2], jnp.sqrt(L[0] * L[0] + L[1] * L[1]))


def _texel_rows(lon, lat, xs, th, tw):
    """Per pixel the packed texel index k (bilinear footprint k, k+1, k+W, k+W+1) and one
    word w = tx | ty << 9 | on_sphere << 18 (8-bit weights in 256ths, 0..256), int32."""
    # Texel centres as in scene.sample: column i at longitude (i + 1/2)/W 2 pi - pi.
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


def over_rows(mesh, body, shared, per_row):
    """body(*shared, *per_row) on this device's share of the leading axis of per_row
    (jax.shard_map over mesh), or on all of it when mesh is None."""
    if mesh is None:
        return body(*shared, *per_row)
    specs = (P(),) * len(shared) + (P(MESH_AXIS),) * len(per_row)
    out = P(MESH_AXIS)
    return jax.shard_map(body, mesh=mesh, in_specs=specs, out_specs=out)(*shared, *per_row)


@ft.partial(jax.jit, static_argnames=("th", "tw", "mesh"))
def texel_program(lon, lat, xs, th, tw, mesh):
    return over_rows(mesh, ft.partial(_texel_rows, th=th, tw=tw), (), (lon, lat, xs))


@ft.partial(jax.jit, static_argnames=("tw", "mesh"))
def _gather_program(texels, k, tw, mesh):
    return over_rows(mesh, lambda t, k: _gather_rows(t, tw, k), (texels,), (k,))


@ft.partial(jax.jit, static_argnames=("mesh",))
def _blend_program(pa, pb, w, mesh):
    return over_rows(mesh, _blend_rows, (), (pa, pb, w))


def texels_to_pixels(texels, k, w, tex: PackedTexture, mesh):
    """The gathers and the blend: RGBA8 pixels from the texel words (`texel_program`)."""
    pa, pb = _gather_program(texels, k, tex.width, mesh)
    return _blend_program(pa, pb, w, mesh)


def rgba8(framebuffer):
    """Split a frame's uint32 pixels into bytes.

    **Arguments:**

    - `framebuffer`: (H, W) uint32 RGBA8 pixels (R in the low byte; `frame`).

    **Returns:**

    An (H, W, 4) uint8 numpy array, channels (R, G, B, A).
    """
    return np.asarray(framebuffer).view(np.uint8).reshape(*np.shape(framebuffer), 4)
