"""Footprint filtering (issue 21; docs/physics.md §17): per pixel the exact derivative of the
pipeline's own landing direction by the pixel coordinates (forward-mode autodiff, `jax.jvp`,
through the sigma pipeline's arithmetic and its table interpolant), the texture-space
footprint of the pixel's square that it gives, and the sky filtered over that footprint
from a mip pyramid, as a GPU's anisotropic filtering does with screen-space differences;
and the lensing magnification per pixel from the same Jacobian.

Footprint. With L(px, py) the unit landing direction, (lon, lat) its texture angles and
f = ((lon + pi) W / 2 pi - 1/2, (pi/2 - lat) H / pi - 1/2) its texel coordinates (`Sky`'s
layout), J = d f / d(px, py) maps the pixel's unit square onto a parallelogram of texels; its
singular values s1 >= s2 and major direction come from J J^T in closed form. The longitude's
derivative carries 1/cos(lat), so the footprint widens toward the poles where the
equirectangular map stretches (latitude-aware by construction).

Filter. `probes` trilinear reads spaced evenly along the major axis over its length s1, each
at the mip level whose texel is the minor extent max(s2, s1 / probes) (level 0 and bilinear
where the footprint is below a texel), averaged with equal weights: the box filter of the
pixel's square, approximated along the axis that needs it. The pyramid halves both axes per
level, each coarse texel the solid-angle weighted mean of its four (rows weighted by their
solid angles, so flux is kept), periodic in longitude and clamped in latitude like
`scene.sample`, down to a row of 1 texel or an odd size.

Magnification mu = dOmega_view / dOmega_sky = [(d_x x d_y) . d] / [(L_x x L_y) . L] with the
view's rate in closed form (`scene.view_rate`: +s^2 / (1 + x^2 + y^2)^(3/2)),
signed (negative where the image is mirrored), as the reference defines it."""

import functools as ft
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import scene as sc


class MipPyramid(eqx.Module):
    """texels: (sum of level sizes, 3) float32, the levels' rows one after the other;
    offsets/widths/heights: per level (int32 arrays, read per pixel); levels: their count."""

    texels: jnp.ndarray
    offsets: jnp.ndarray
    widths: jnp.ndarray
    heights: jnp.ndarray
    levels: int = eqx.field(static=True)


def _reduce(level):
    """One level down: 2 x 2 texels to 1, rows weighted by their solid angles."""
    H, W = level.shape[:2]
    w = sc.texel_solid_angles(W, H)[:, None, None]
    pair = (level * w).reshape(H // 2, 2, W // 2, 2, 3).sum(axis=(1, 3))
    return pair / (2 * w.reshape(H // 2, 2, 1, 1).sum(axis=1))


def mip_pyramid(texture) -> MipPyramid:
    """The pyramid of a linear float (H, W, 3) equirectangular texture (module doc), built in
    float64 and held in float32."""
    lv = [np.asarray(texture, np.float64)]
    while lv[-1].shape[0] % 2 == 0 and lv[-1].shape[1] % 2 == 0 and lv[-1].shape[0] >= 2:
        lv.append(_reduce(lv[-1]))
    sizes = [a.shape[0] * a.shape[1] for a in lv]
    return MipPyramid(
        texels=jnp.asarray(np.concatenate([a.reshape(-1, 3) for a in lv]), jnp.float32),
        offsets=jnp.asarray(np.cumsum([0, *sizes[:-1]]), jnp.int32),
        widths=jnp.asarray([a.shape[1] for a in lv], jnp.int32),
        heights=jnp.asarray([a.shape[0] for a in lv], jnp.int32),
        levels=len(lv),
    )


_PYRAMIDS: dict = {}


def pyramid_of(texture) -> MipPyramid:
    """`mip_pyramid`, kept for the last two textures (held, so their ids stay theirs)."""
    key = id(texture)
    if key not in _PYRAMIDS:
        while len(_PYRAMIDS) >= 2:
            _PYRAMIDS.pop(next(iter(_PYRAMIDS)))
        _PYRAMIDS[key] = (texture, mip_pyramid(texture))
    return _PYRAMIDS[key][1]


def _bilinear(pyr: MipPyramid, level, fx0, fy0):
    """Bilinear read of one level at level-0 texel coordinates (fx0, fy0) (per pixel)."""
    W = pyr.widths[level]
    H = pyr.heights[level]
    scale = jnp.exp2(-level.astype(fx0.dtype))
    fx = (fx0 + 0.5) * scale - 0.5
    fy = (fy0 + 0.5) * scale - 0.5
    x0 = jnp.floor(fx)
    y0 = jnp.floor(fy)
    tx = (fx - x0)[..., None]
    ty = (fy - y0)[..., None]
    xi = jnp.mod(x0.astype(jnp.int32), W)
    x1 = jnp.mod(xi + 1, W)
    yi = jnp.clip(y0.astype(jnp.int32), 0, H - 1)
    y1 = jnp.clip(y0.astype(jnp.int32) + 1, 0, H - 1)
    base = pyr.offsets[level]
    t = pyr.texels

    def at(y, x):
        return t.at[base + y * W + x].get(mode="clip")

    top = at(yi, xi) * (1 - tx) + at(yi, x1) * tx
    bot = at(y1, xi) * (1 - tx) + at(y1, x1) * tx
    return top * (1 - ty) + bot * ty


def _trilinear(pyr: MipPyramid, lam, fx0, fy0):
    lo = jnp.clip(jnp.floor(lam), 0, pyr.levels - 1)
    hi = jnp.minimum(lo + 1, pyr.levels - 1)
    t = jnp.clip(lam - lo, 0.0, 1.0)[..., None]
    a = _bilinear(pyr, lo.astype(jnp.int32), fx0, fy0)
    b = _bilinear(pyr, hi.astype(jnp.int32), fx0, fy0)
    return a * (1 - t) + b * t


def texel_jacobian(L, Lx, Ly, width, height):
    """Texel coordinates (fx, fy) of unit directions L (3 arrays) and their derivatives by
    px and py (from those of L): (fx, fy, [[fx_x, fx_y], [fy_x, fy_y]])."""
    rho2 = L[0] * L[0] + L[1] * L[1]
    rho = jnp.sqrt(rho2)
    lon = jnp.arctan2(L[1], L[0])
    lat = jnp.arctan2(L[2], rho)
    sx = width / (2 * math.pi)
    sy = height / math.pi
    fx = (lon + math.pi) * sx - 0.5
    fy = (math.pi / 2 - lat) * sy - 0.5
    tiny = jnp.finfo(rho.dtype).tiny
    J = []
    for d in (Lx, Ly):
        dlon = (L[0] * d[1] - L[1] * d[0]) / jnp.maximum(rho2, tiny)
        drho = (L[0] * d[0] + L[1] * d[1]) / jnp.maximum(rho, tiny)
        dlat = (rho * d[2] - L[2] * drho) / (rho2 + L[2] * L[2])
        J.append((dlon * sx, -dlat * sy))
    return fx, fy, [[J[0][0], J[1][0]], [J[0][1], J[1][1]]]


def footprint_axes(J):
    """Singular values s1 >= s2 >= 0 of the 2 x 2 J and the unit major direction (ux, uy):
    the eigen-decomposition of J J^T in closed form."""
    a = J[0][0] * J[0][0] + J[0][1] * J[0][1]
    c = J[1][0] * J[1][0] + J[1][1] * J[1][1]
    b = J[0][0] * J[1][0] + J[0][1] * J[1][1]
    half_tr = 0.5 * (a + c)
    disc = jnp.sqrt(jnp.maximum(0.25 * (a - c) ** 2 + b * b, 0.0))
    l1 = half_tr + disc
    l2 = jnp.maximum(half_tr - disc, 0.0)
    # eigenvector of l1: (b, l1 - a) or (l1 - c, b), whichever is larger
    v1 = (b, l1 - a)
    v2 = (l1 - c, b)
    use1 = v1[0] * v1[0] + v1[1] * v1[1] >= v2[0] * v2[0] + v2[1] * v2[1]
    ux = jnp.where(use1, v1[0], v2[0])
    uy = jnp.where(use1, v1[1], v2[1])
    n = jnp.sqrt(ux * ux + uy * uy)
    ok = n > 0
    ux = jnp.where(ok, ux / jnp.where(ok, n, 1.0), 1.0)
    uy = jnp.where(ok, uy / jnp.where(ok, n, 1.0), 0.0)
    return jnp.sqrt(l1), jnp.sqrt(l2), ux, uy


def filtered(pyr: MipPyramid, fx, fy, J, probes: int):
    """The sky over the pixel's footprint (module doc): (..., 3) linear RGB."""
    s1, s2, ux, uy = footprint_axes(J)
    W0 = pyr.widths[0].astype(fx.dtype)
    s1 = jnp.minimum(s1, W0)  # a footprint longer than the sky's circumference wraps
    minor = jnp.maximum(jnp.maximum(s2, s1 / probes), 1.0)
    lam = jnp.log2(minor)
    n = jnp.clip(jnp.ceil(s1 / minor), 1, probes)
    out = jnp.zeros((*fx.shape, 3), jnp.float32)
    for k in range(probes):
        t = ((k + 0.5) / n - 0.5) * s1  # probe k's offset along the major axis (k < n)
        c = _trilinear(pyr, lam, fx + t * ux, fy + t * uy)
        out = out + jnp.where((k < n)[..., None], c, 0.0)
    return out / n[..., None]


def magnification(camera, X, Y, L, Lx, Ly):
    """Signed mu per pixel (module doc) from the landing direction and its derivatives."""
    cx = [Lx[(j + 1) % 3] * Ly[(j + 2) % 3] - Lx[(j + 2) % 3] * Ly[(j + 1) % 3] for j in range(3)]
    sky = cx[0] * L[0] + cx[1] * L[1] + cx[2] * L[2]
    return sc.view_rate(camera, X, Y) / sky


@ft.partial(jax.jit, static_argnames=("landing", "probes"))
def footprint_program(args, X, Y, pyr: MipPyramid, camera, landing, probes: int):
    """Per pixel at NDC (X, Y): landing(args, X, Y) -> (unit L (3 arrays), status, extra)
    differentiated by px and py (jvp; d X/d px = s, d Y/d py = -s), then the filtered colour
    and the magnification: (status, L, colour, mu, extra)."""
    s = sc.ndc_per_pixel(camera, X.dtype).astype(X.dtype)
    one, zero = jnp.full_like(X, s), jnp.zeros_like(X)

    def f(X, Y):
        L, status, extra = landing(args, X, Y)
        return L, (status, extra)

    L, Lx, (status, extra) = jax.jvp(f, (X, Y), (one, zero), has_aux=True)
    _, Ly, _ = jax.jvp(f, (X, Y), (zero, -one), has_aux=True)
    W = pyr.widths[0].astype(X.dtype)
    H = pyr.heights[0].astype(X.dtype)
    fx, fy, J = texel_jacobian(L, Lx, Ly, W, H)
    colour = filtered(pyr, fx, fy, J, probes)
    mu = magnification(camera, X, Y, L, Lx, Ly)
    return status, L, colour, mu, extra
