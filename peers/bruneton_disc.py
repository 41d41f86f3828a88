"""Bruneton 2020's accretion disc (issue 33): its second table U(e, phi), TraceRay's two
crossings and its Doppler factor, as `peers.bruneton`'s module docstring describes them (the
paper §3.3.3, Appendix A; the code's functions.glsl TraceRay and functions.cc
ComputeRayInverseRadiusTexture), reading that module's deflection table, mappings and
texture filtering. Units as the paper's: horizon radius 1 (= R), u = 1/r."""

import functools
import math
import os

import jax
import jax.numpy as jnp
import numpy as np

import scene as sc

from .bruneton_tables import (
    CACHE_VERSION,
    MU,
    _bilinear,
    _cached,
    _unit_range,
    cache_dir,
    tex_u_of,
    tex_v_of,
)

U_WIDTH, U_HEIGHT = 64, 32  # the code's inverse-radius texture (preprocess/definitions.h)


def phi_ub(e2):
    """The upper bound of U's phi axis for the ray e^2 (functions.glsl)."""
    return (1.0 + e2) / (1.0 / 3.0 + 2.0 * e2 * jnp.sqrt(e2))


@functools.partial(jax.jit, static_argnames=("width", "height", "max_steps"))
def _precompute_u(dphi, width, height, max_steps):
    """ComputeRayInverseRadiusTexture: per column e^2 = (1/tex_u - 1)/6 (tex_u = i/(W - 1)
    clamped to [0.001, 0.999]), Euler steps of u'' = 3u^2/2 - u from infinity (u = 0, u' = e,
    phi = 0; u' first, then u, as D's), each texel k crossed by j = phi / phi_ub (H - 1)
    (j_prev <= k < j) filled by linear interpolation in j of the steps' u; texel 0 is u = 0.
    float64."""
    tu = jnp.clip(jnp.arange(width, dtype=jnp.float64) / (width - 1), 0.001, 0.999)
    e2 = (1.0 / tu - 1.0) / 6.0
    ub = phi_ub(e2)
    rows = jnp.arange(width)
    z = jnp.zeros(width)
    state = (0, z, jnp.sqrt(e2), z, z, z, jnp.ones(width, jnp.int32),
             jnp.zeros((width, height)))  # fmt: skip

    def body(st):
        n, u, ud, phi, pu, pj, nk, table = st
        j = phi / ub * (height - 1)
        for _ in range(2):  # at most one texel a step (j grows by < 1e-4 per step)
            k = nk.astype(jnp.float64)
            hit = (k < j) & (nk < height)
            val = pu + (u - pu) * (k - pj) / jnp.where(j > pj, j - pj, 1.0)
            kk = jnp.minimum(nk, height - 1)
            table = table.at[rows, kk].set(jnp.where(hit, val, table[rows, kk]))
            nk = jnp.where(hit, nk + 1, nk)
        ud_n = ud + (1.5 * u * u - u) * dphi
        return n + 1, u + ud_n * dphi, ud_n, phi + dphi, u, j, nk, table

    out = jax.lax.while_loop(lambda st: (st[0] < max_steps) & jnp.any(st[6] < height), body,
                             state)  # fmt: skip
    return out[7], jnp.sum(out[6] < height)


@functools.cache
def inverse_radius_table(width=U_WIDTH, height=U_HEIGHT, dphi=1e-5) -> np.ndarray:
    """U(e, phi) as a (width, height) float32 texture (rows: tex_u; columns: tex_v), computed
    once and kept in `cache_dir()` as `deflection_table` is (the code's 64 x 32 at dphi = 1e-5:
    ~3e5 steps, ~1 s)."""
    path = os.path.join(cache_dir(), f"bruneton-U-v{CACHE_VERSION}-{width}x{height}-{dphi!r}.npy")

    def compute():
        max_steps = int(3.5 / dphi)  # phi_ub <= 3 (e -> 0)
        table, unfinished = _precompute_u(jnp.float64(dphi), width, height, max_steps)
        if int(unfinished):
            raise RuntimeError(f"the precompute of U left {int(unfinished)} rows unfinished.")
        return table

    return _cached(path, (width, height), compute)


def lookup_u(tex_u_table, e2, phi, bits):
    """LookupRayInverseRadius: u of the ray e^2 after sweeping phi from infinity."""
    W, H = tex_u_table.shape
    tu = _unit_range(1.0 / (1.0 + 6.0 * e2), W)
    return _bilinear(tex_u_table, tu, _unit_range(phi / phi_ub(e2), H), bits)


def _pulse(u_oc, u_ic, x, fw=1e-6):
    """FilteredPulse: the fraction of [x - fw/2, x + fw/2] inside [u_oc, u_ic]."""
    x0 = x - fw / 2.0
    return jnp.maximum(0.0, (jnp.minimum(x0 + fw, u_ic) - jnp.maximum(x0, u_oc)) / fw)


@functools.partial(jax.jit, static_argnames=("bits",))
def trace_disc(tex_d, tex_u, u, delta, alpha, u_ic, u_oc, bits):
    """TraceRay's disc crossings (functions.glsl), per ray from u = R/r, the angle delta
    between e_x' and the ray and the disc line's angle alpha: (u0, phi0, a0, u1, phi1, a1),
    u_i = -1 where slot i has no crossing, phi_i the crossing's angle in the camera's ray
    plane from e_x', a_i = FilteredPulse(u_oc, u_ic, u_i) (0: off the disc)."""
    W, H = tex_d.shape
    ud = -u / jnp.tan(delta)
    e2 = ud * ud + u * u * (1.0 - u)
    tu = _unit_range(tex_u_of(e2), W)
    d = _bilinear(tex_d, tu, _unit_range(tex_v_of(e2, u), H), bits)
    d_apsis = _bilinear(tex_d, tu, jnp.full_like(tu, _unit_range(1.0, H)), bits)
    s = jnp.where(ud >= 0.0, 1.0, -1.0)  # the C++ port's sign(0) = +1
    pi = math.pi
    phi = d + jnp.where(s == 1.0, pi - delta, delta) + s * alpha
    phi_apsis = d_apsis + pi / 2.0
    p0 = jnp.mod(phi, pi)
    ui0 = lookup_u(tex_u, e2, p0, bits)
    side = s * (ui0 - u)
    take0 = (p0 < phi_apsis) & ((side > 1e-3) | ((side > -1e-3) & (alpha < delta)))
    phi_m = 2.0 * phi_apsis - phi
    p1 = jnp.mod(phi_m, pi)
    ui1 = lookup_u(tex_u, e2, p1, bits)
    take1 = (e2 < MU) & (s == 1.0) & (p1 < phi_apsis)
    trapped = (e2 < MU) & (u > 2.0 / 3.0)
    u0 = jnp.where(take0 & ~trapped, ui0, -1.0)
    u1 = jnp.where(take1 & ~trapped, ui1, -1.0)
    phi0 = alpha + phi - p0
    phi1 = alpha + phi_m - p1
    return u0, phi0, _pulse(u_oc, u_ic, u0), u1, phi1, _pulse(u_oc, u_ic, u1)


@functools.partial(jax.jit, static_argnames=("bits", "sphere"))
def radius_along(tex_d, tex_u, u, k_r, k_perp, phi, u_s, bits, sphere):
    """The method's radius along one backward ray (the per-ray form of TraceRay's crossing
    lookups, for `Bruneton.radius_at`): u = R/r of the ray from u (the camera), its dr/dl and
    r dphi/dl, after sweeping phi from the camera; -1 where the method says the ray has ended
    before phi. The camera sits at phi_c = D(e, u) + (pi - delta, inward; delta, outward) on
    the reference ray from infinity (TraceRay's phi less the disc line's angle); the ray
    reads U at phi_c + phi inward (mirrored about the apsis phi_a = D(e, u_a) + pi/2 past it,
    e^2 < mu) and at phi_c - phi outward. Ended: past infinity (the angle read < 0), at the
    horizon (e^2 >= mu inward: past phi_ub(e), the table's last column, or U >= 1), trapped
    rays (e^2 < mu, u > 2/3: TraceRay gives them no crossing), and with a sky sphere at u_s
    ("sphere") on the way out past it (U < u_s). Beyond the angles TraceRay reads (U at phi
    mod pi, on each side of the apsis, within U's axis phi < phi_ub(e)) the method has no
    crossing: -1 there too (its second and later windings, the photon ring's)."""
    W, H = tex_d.shape
    delta = jnp.arctan2(k_perp, k_r)
    ud = -u * k_r / jnp.where(k_perp > 0, k_perp, 1.0)  # -u cot(delta)
    e2 = jnp.where(k_perp > 0, ud * ud + u * u * (1.0 - u), jnp.inf)
    e2t = jnp.where(jnp.isfinite(e2), e2, 1e30)  # a radial ray: the table's e -> inf edge
    tu = _unit_range(tex_u_of(e2t), W)
    d = _bilinear(tex_d, tu, _unit_range(tex_v_of(e2t, u), H), bits)
    d_apsis = _bilinear(tex_d, tu, jnp.full_like(tu, _unit_range(1.0, H)), bits)
    inward = ud >= 0.0  # the C++ port's sign(0) = +1
    pi = math.pi
    p = d + jnp.where(inward, pi - delta + phi, delta - phi)
    turning = e2t < MU
    phi_apsis = d_apsis + pi / 2.0
    past = inward & turning & (p > phi_apsis)
    p = jnp.where(past, 2.0 * phi_apsis - p, p)
    outgoing = ~inward | past
    got = lookup_u(tex_u, e2t, jnp.maximum(p, 0.0), bits)
    ended = (p < 0.0) | (turning & (u > 2.0 / 3.0)) | (p >= jnp.minimum(pi, phi_ub(e2t)))
    ended |= inward & ~turning & (got >= 1.0)
    if sphere:
        ended |= outgoing & (got < u_s)
    return jnp.where(ended, -1.0, got)


def disc_crossings(tex_d, tex_u, rh, k, u, R, u_ic, u_oc, bits, n_orders):
    """Per pixel (k: the backward ray's spatial Kerr-Schild components, three arrays; rh: the
    camera's unit position e_x'): the disc's crossings in the suite's form, (r, azimuth,
    hit, g) as lists of n_orders (<= 2) arrays: the crossings along the backward ray (slot 0,
    then slot 1; a slot 1 alone is the first crossing, as the code's test reads them), r = R /
    u_i, the azimuth of the hit point e_x' cos(phi_i) + e_y' sin(phi_i), on the disc where
    a_i > 0, and the code's Doppler factor (module docstring) with e = -sqrt(e^2) and the
    camera's energy of the photon per unit angular momentum 1 / (r |k_perp|) (the backward
    tangent K = d - u has camera energy 1 and angular momentum r |k_perp|)."""
    k_r = k[0] * rh[0] + k[1] * rh[1] + k[2] * rh[2]
    perp = [k[i] - k_r * rh[i] for i in range(3)]
    kp = jnp.sqrt(perp[0] * perp[0] + perp[1] * perp[1] + perp[2] * perp[2])
    inv = 1.0 / jnp.where(kp > 0, kp, 1.0)
    ey = [p * inv for p in perp]  # e_y' = normalize(e_z' x e_x'), in the ray's plane
    # e_z' = e_x' x e_y' (normalised); t = e_z x e_z' = (-e_z'_y, e_z'_x, 0), t . e_y' >= 0
    ezx = rh[1] * ey[2] - rh[2] * ey[1]
    ezy = rh[2] * ey[0] - rh[0] * ey[2]
    ezz = rh[0] * ey[1] - rh[1] * ey[0]
    tn = jnp.sqrt(ezx * ezx + ezy * ezy)
    tinv = 1.0 / jnp.where(tn > 0, tn, 1.0)
    tx, ty = -ezy * tinv, ezx * tinv
    flip = jnp.where(tx * ey[0] + ty * ey[1] < 0, -1.0, 1.0)
    tx, ty = tx * flip, ty * flip
    alpha = jnp.arccos(jnp.clip(rh[0] * tx + rh[1] * ty, -1.0, 1.0))
    delta = jnp.arctan2(kp, k_r)
    uu = jnp.full_like(k_r, u)
    u0, phi0, a0, u1, phi1, a1 = trace_disc(tex_d, tex_u, uu, delta, alpha, u_ic, u_oc, bits)
    edge_on = tn == 0  # the ray's plane is the disc's: no crossing (the suite's rule)
    slots = [(u0, phi0, a0), (u1, phi1, a1)]
    first_missing = u0 < 0
    first = tuple(jnp.where(first_missing, b, a) for a, b in zip(*slots, strict=True))
    second = (jnp.where(first_missing, -1.0, u1), phi1, a1)
    order = [first, second]
    ud = -uu / jnp.tan(delta)
    e = -jnp.sqrt(ud * ud + uu * uu * (1.0 - uu))
    recv = u / jnp.where(kp > 0, kp, 1.0)  # 1 / L, L = r |k_perp| with r = 1 / u (r_s = R = 1)
    rs, azs, hits, gs = [], [], [], []
    for ui, ph, a in order[:n_orders]:
        ok = (ui >= 0) & ~edge_on
        r = jnp.where(ok, R / jnp.where(ok, ui, 1.0), jnp.nan)
        c, s_ = jnp.cos(ph), jnp.sin(ph)
        px = c * rh[0] + s_ * ey[0]
        py = c * rh[1] + s_ * ey[1]
        hit = ok & (a > 0)
        u_e = jnp.where(hit, ui, 0.5)
        src = e * jnp.sqrt(2.0 / (2.0 - 3.0 * u_e)) - u_e * jnp.sqrt(u_e / (2.0 - 3.0 * u_e)) * ezz
        # (the code's e < 0 is the photon's, which travels against the backward ray: its
        # ratio of the two energies is the suite's g with the sign of the backward tangent)
        rs.append(r)
        azs.append(jnp.where(ok, jnp.arctan2(py, px), jnp.nan))
        hits.append(hit)
        gs.append(jnp.where(hit, -recv / src, 0.0))
    return rs, azs, hits, gs


@functools.cache
def device_u_table(width, height, dphi, dtype):
    return jnp.asarray(inverse_radius_table(width, height, dphi), jnp.dtype(dtype))


@functools.partial(jax.jit, static_argnames=("bits", "n_orders"))
def render_disc(tex_d, tex_u, tet, x, camera, R, u_ic, u_oc, bits, n_orders):
    """The disc's crossings per pixel (`disc_crossings`) as the suite's fields, (H, W, K)."""
    dr, du, df = sc.pixel_direction_components(camera, tet.dtype)
    k = [dr * tet[1, i] + du * tet[2, i] + df * tet[3, i] - tet[0, i] for i in (1, 2, 3)]
    r = jnp.sqrt(jnp.sum(x * x))
    rh = [x[i] / r for i in range(3)]
    rs, azs, hits, gs = disc_crossings(tex_d, tex_u, rh, k, R / r, R, u_ic, u_oc, bits,
                                       n_orders)  # fmt: skip
    return {
        "disk_radius": jnp.stack(rs, -1),
        "disk_phi": jnp.stack(azs, -1),
        "disk_hit": jnp.stack(hits, -1),
        "disk_g": jnp.stack(gs, -1),
    }
