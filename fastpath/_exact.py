"""The per-pixel analytic variant (no table) as `ExactConfig`'s program (`_families`): per pixel the
momenta from the observer's own tetrad (`_momenta`, float64), b = r |k_perp| / |E| and the ray's
plane from them, the status and swept angle from the elliptic solution (`analytic.swept_angle`,
Carlson's R_F), the landing point by cos/sin. The fast path's exact end: its error against the
reference is rounding only; seconds a frame, so it has no real-time shader.
G = c = 1; lengths in units of R."""

import functools as ft

import jax
import jax.numpy as jnp

import scene as sc
from analytic import swept_angle
from scene import Status

from ._config import FastConfig
from ._momenta import direction_momenta, pixel_momenta


def _fates(k, e, basis, obs, r_sphere):
    """Per-ray (status, dphi, t_hat) by the elliptic solution from the local momenta
    k = [k_r, k_theta, k_phi]: b = r |k_perp| / |E|, outward <=> k_r >= 0, E <= 0 inside the
    horizon: OTHER_UNIVERSE; t_hat = k_perp/|k_perp| in Cartesian components (3 arrays)."""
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
    status, dphi = swept_angle(u0, u_s, b, k[0] >= 0, obs.R, v2, obs.r)
    status = jnp.where((obs.r < obs.R) & (e <= 0), int(Status.OTHER_UNIVERSE), status)
    safe = jnp.where(kpn > 0, kpn, 1.0)
    t_hat = [(k[1] * basis[1, j] + k[2] * basis[2, j]) / safe for j in range(3)]
    return status.astype(jnp.int32), dphi, t_hat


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
