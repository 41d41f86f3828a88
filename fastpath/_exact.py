"""The per-pixel analytic variant (no table) as `ExactConfig`'s program (`_families`): per pixel the
momenta from the observer's own tetrad (`_momenta`, float64), b = r |k_perp| / |E| and the ray's
plane from them, the status and swept angle from the elliptic solution (`analytic.swept_angle`,
Carlson's R_F), the landing point by cos/sin. The fast path's exact end: its error against the
reference is rounding only; seconds a frame, so it has no real-time shader. The disk (issue 33):
each crossing of z = 0 solved analytically per pixel, the line of nodes from the same t_hat and
the radius there from the ray's own orbit (`analytic.ray_orbit`, `x_at` with the Newton step),
the reference's rules (`reference._disk`) without its gathers.
G = c = 1; lengths in units of R."""

import functools as ft
import math

import jax
import jax.numpy as jnp
import numpy as np

import scene as sc
from analytic import line_of_nodes, ray_orbit, swept_angle, x_at
from scene import Status

from ._config import FastConfig
from ._momenta import direction_momenta, pixel_momenta
from ._sigma_disk import plane_tol


def _ray(k, e, obs, r_sphere):
    """(u0, u_s, b, v2, kpn) of each ray from the local momenta k = [k_r, k_theta, k_phi]:
    b = r |k_perp| / |E| (1e300 where E = 0), (du/dphi)^2 at the observer from the radial
    momentum (the stable form, as the reference), |k_perp|."""
    kpn = jnp.sqrt(k[1] * k[1] + k[2] * k[2])
    b_raw = obs.r * kpn / jnp.abs(e)
    b = jnp.where(jnp.isfinite(b_raw), b_raw, 1e300)
    u_s = jnp.where(jnp.isfinite(r_sphere), 1.0 / r_sphere, 0.0)
    u0 = 1.0 / obs.r
    # (du/dphi)^2 at the observer from the radial momentum (the stable form, as the reference;
    # photons with E = 0 keep the form from b)
    v0 = u0 * k[0] / jnp.where(kpn > 0, kpn, 1.0)
    v2_b = jnp.maximum(1.0 / (b * b) - u0 * u0 * (1.0 - obs.R * u0), 0.0)
    v2 = jnp.where(jnp.isfinite(b_raw) & (kpn > 0), v0 * v0, v2_b)
    return u0, u_s, b, v2, kpn


def _tangent(k, basis, kpn):
    """t_hat = k_perp / |k_perp| in Cartesian components (3 arrays)."""
    safe = jnp.where(kpn > 0, kpn, 1.0)
    return [(k[1] * basis[1, j] + k[2] * basis[2, j]) / safe for j in range(3)]


def _fates(k, e, basis, obs, r_sphere):
    """Per-ray (status, dphi, t_hat) by the elliptic solution from the local momenta
    k = [k_r, k_theta, k_phi]: b = r |k_perp| / |E|, outward <=> k_r >= 0, E <= 0 inside the
    horizon: OTHER_UNIVERSE; t_hat = k_perp/|k_perp| in Cartesian components (3 arrays)."""
    u0, u_s, b, v2, kpn = _ray(k, e, obs, r_sphere)
    status, dphi = swept_angle(u0, u_s, b, k[0] >= 0, obs.R, v2, obs.r)
    status = jnp.where((obs.r < obs.R) & (e <= 0), int(Status.OTHER_UNIVERSE), status)
    return status.astype(jnp.int32), dphi, _tangent(k, basis, kpn)


@ft.partial(jax.jit, static_argnames=("cfg", "radial"))
def _shade(obs, camera, texture, r_sphere, cfg: FastConfig, radial: bool):
    """The per-pixel analytic variant: b and the ray plane from the same momenta, the swept
    angle from Carlson's R_F (float64), the landing point by cos/sin."""
    k, e, basis = pixel_momenta(obs, camera, jnp.float64, radial=radial)
    status, dphi, t_hat = _fates(k, e, basis, obs, r_sphere)
    landing = jnp.stack(
        [jnp.cos(dphi) * basis[0, j] + jnp.sin(dphi) * t_hat[j] for j in range(3)], axis=-1
    )
    ok = (status == Status.SPHERE)[..., None]
    landing = jnp.where(ok, landing, 0.0)
    colour = jnp.where(ok, sc.sample(texture, landing.astype(jnp.float32)), 0.0)
    return (
        status,
        landing,
        colour.astype(jnp.float32),
        jnp.where(ok[..., 0], dphi, 0.0),
    )


def render(scene: sc.Scene, cfg: FastConfig, table):
    """(status, landing, colour, dphi) per pixel, in one program."""
    obs = scene.observer
    return _shade(obs, scene.camera, scene.sky.texture, scene.r_sphere, cfg, obs.radial)


@ft.partial(jax.jit, static_argnames=("cfg",))
def _deflection_rays(observer, d, r_sphere, cfg: FastConfig):
    k, e, basis = direction_momenta(observer, d)
    st, dp, _ = _fates(k, e, basis, observer, r_sphere)
    return st, jnp.where(st == Status.SPHERE, dp, 0.0)


def deflection(observer, d, r_sphere, cfg: FastConfig, table):
    """(status, dphi) of unit rest-space directions d (n, 3), analytically."""
    return _deflection_rays(observer, d, jnp.asarray(r_sphere), cfg)


@ft.partial(jax.jit, static_argnames=("radial", "n_orders"))
def _disk_shade(obs, camera, r_sphere, r_inner, r_outer, radial: bool, n_orders: int):
    """Per pixel the first n_orders crossings of z = 0 (r, azimuth, hit, g), each (H, W, K):
    the ray's orbit (`analytic.ray_orbit`, OTHER_UNIVERSE's ending at its first horizon
    crossing), the line of nodes, x at each phi_k by the closed form and one Newton step
    (`analytic.x_at`; NaN past the ray's end), as `reference._disk` decides them."""
    k, e, basis = pixel_momenta(obs, camera, jnp.float64, radial=radial)
    u0, u_s, b, v2, kpn = _ray(k, e, obs, r_sphere)
    other = (obs.r < obs.R) & (e <= 0)
    orb = ray_orbit(u0, u_s, b, k[0] >= 0, obs.R, v2, obs.r, other=other)
    t_hat = _tangent(k, basis, kpn)
    k_norm = jnp.sqrt(k[0] * k[0] + kpn * kpn)
    phi0, in_plane = line_of_nodes(basis[0, 2], t_hat[2], plane_tol(kpn / k_norm, jnp.float64))
    # E and L_z = r (r_hat x k)_z of the backward tangent, both scaled by the pixel's NDC
    # length n (`pixel_momenta`), which `scene.disk_ratio` takes divided out
    v = [k[1] * basis[1, j] + k[2] * basis[2, j] for j in range(3)]
    lz = obs.r * (basis[0, 0] * v[1] - basis[0, 1] * v[0])
    X, Y = sc.ndc_axes(camera, jnp.float64)
    n_ndc = jnp.sqrt(X[None, :] ** 2 + Y[:, None] ** 2 + 1.0)
    rs, azs, hits, gs = [], [], [], []
    for kk in range(n_orders):
        phk = phi0 + kk * math.pi
        u = u0 + x_at(orb, phk, obs.R)
        r = jnp.where(u > 0, 1.0 / jnp.where(u > 0, u, 1.0), jnp.inf)
        ok = jnp.isfinite(u) & ~in_plane
        r = jnp.where(ok, r, jnp.nan)
        c, s = jnp.cos(phk), jnp.sin(phk)
        nx = c * basis[0, 0] + s * t_hat[0]
        ny = c * basis[0, 1] + s * t_hat[1]
        hit = ok & (r >= r_inner) & (r <= r_outer)
        g = sc.disk_ratio(e / n_ndc, lz / n_ndc, jnp.where(hit, r, 2.0 * obs.R), obs.R)
        rs.append(r)
        azs.append(jnp.where(ok, jnp.arctan2(ny, nx), jnp.nan))
        hits.append(hit)
        gs.append(jnp.where(hit, g, 0.0))
    return tuple(jnp.stack(a, axis=-1) for a in (rs, azs, hits, gs))


def render_disk(scene: sc.Scene, cfg: FastConfig, table):
    """The disk's crossings per pixel, (r, azimuth, hit, g), each (H, W, K) numpy float64 (r
    and the azimuth NaN where the ray has ended before the crossing or lies in the plane; g 0
    off the disk)."""
    obs, disk = scene.observer, scene.disk
    out = _disk_shade(obs, scene.camera, jnp.asarray(scene.r_sphere, jnp.float64),
                      jnp.asarray(disk.r_inner, jnp.float64),
                      jnp.asarray(disk.r_outer, jnp.float64), obs.radial,
                      disk.max_order + 1)  # fmt: skip
    return tuple(np.asarray(a) for a in out)
