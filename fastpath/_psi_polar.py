"""The thesis's per-pixel arithmetic as it ran (Fig. 5.1.3 and 5.3.5), for its psi table: the
program of `PsiConfig` with arithmetic = "polar" (`_families`; issue 19, docs/physics.md §15).

The port ("psi", `_psi`) carries each direction as a vector and applies the aberration as a
boost of it. The thesis's program instead switches between Cartesian and polar coordinates
(Def. 14: (phi, theta) -> (cos theta cos phi, cos theta sin phi, sin theta), theta the
latitude, back by atan2 and arcsin(z)) around three matrix products, all in the GPU's
precision (here PsiConfig.dtype):

1. the pixel's polar form (atan2(y, x), arctan |(x, y)|) and its Cartesian direction in the
   camera's axes (the shared camera model, docs/physics.md §3);
2. M1 (computed per frame in float64, as the C++ side would, then cast): camera axes -> the
   moving observer's standard frame (PsiConfig.standard_frame) -> the frame of the direction
   of motion (z along it); there arcsin(z) gives the latitude theta, the aberration (5.2.1)
   sin theta' = (sin theta - beta)/(1 - beta sin theta), arcsin again and back to Cartesian:
   this arcsin near z = +-1, i.e. around the direction of motion and its opposite, is §7.3's
   artifact, an error ~ sqrt(eps/2) at the axis (2.2e-2 rad in float16, 2.4e-4 in float32);
3. M2: the motion frame -> the canonic observer's frame of the direction of centre (the
   rotation by alpha_hat and the untilt); the angle psi to C_can = pi/2 - arcsin(z);
4. the table read (PsiConfig.storage, filtering, addressing: `_psi.texture_read`);
5. the landing point in polar form in the frame introduced by the observer's position (its y
   inverted, Fig. 5.1.2): (-phi_c, pi/2 - dphi); M3 to the global axes; arcsin(z) and atan2
   for the texture's latitude and longitude.

A static observer (beta = 0) skips step 2's aberration, as the thesis's canonic pipeline
does (5 polar <-> Cartesian switches instead of 7). The landing direction scored is the one
the texture is read at, (lon, lat). G = c = 1; lengths in units of R."""

import functools as ft
import math

import jax
import jax.numpy as jnp

import scene as sc
from scene import Status

from . import _shift
from ._config import FastConfig, pixel_dtype
from ._psi import (
    TILT_RULES,
    lookup,
    mat_components,
    relative_velocity,
    thesis_basis,
)

STATIC_BETA = 1e-12  # |beta| below which an observer is static here (matrices)


def _to_polar(x, y, z):
    """Cartesian -> the thesis's polar (phi, theta), theta the latitude (Def. 14)."""
    return jnp.arctan2(y, x), jnp.arcsin(jnp.clip(z, -1.0, 1.0))


def _to_cartesian(phi, theta):
    """The thesis's polar (phi, theta) -> Cartesian (Def. 14)."""
    c = jnp.cos(theta)
    return c * jnp.cos(phi), c * jnp.sin(phi), jnp.sin(theta)


def _motion(obs, cfg: FastConfig):
    """The velocity relative to the canonic observer after the tilt rule, the frame turn
    (`_psi.thesis_basis`, or the identity) and |beta|, float64."""
    beta = TILT_RULES[cfg.tilt](relative_velocity(obs.r, obs.u, obs.R), obs)
    F = thesis_basis(beta) if cfg.standard_frame == "thesis" else jnp.eye(3)
    return beta, F, jnp.sqrt(jnp.sum(beta * beta))


def matrices(obs, cfg: FastConfig, camera_rotation):
    """The per-frame uniforms, float64: (M1, M2, M3, beta, moving).

    A = F R_cam takes camera axes to the boosted canonic frame's components (F the thesis's
    frame turn, `_psi.thesis_basis`, or the identity); with B the motion frame's axes as
    columns (z along the velocity, x the normal of the plane of motion), M1 = B^T A and
    M2 = B; a static observer has M1 = A, M2 = I. M3's columns are the landing frame's axes
    (phi-hat, -theta-hat, r-hat) in global components."""
    beta, F, bm = _motion(obs, cfg)
    A = F @ camera_rotation
    # A static observer's beta is rounding (|beta| ~ 1e-16 for the canonic one): below
    # STATIC_BETA the aberration is under every dtype's resolution, and the thesis's canonic
    # pipeline has no motion frame, whose arbitrary axis would carry the cone.
    moving = bm > STATIC_BETA
    bm = jnp.where(moving, bm, 0.0)
    z = jnp.where(moving, beta / jnp.where(moving, bm, 1.0), jnp.array([0.0, 0.0, 1.0]))
    n = jnp.cross(jnp.array([0.0, 0.0, 1.0]), z)  # forward x motion: the plane's normal
    nn = jnp.sqrt(jnp.sum(n * n))
    x = jnp.where(nn > 1e-12, n / jnp.where(nn > 1e-12, nn, 1.0), jnp.array([0.0, 1.0, 0.0]))
    x = x - jnp.dot(x, z) * z
    x = x / jnp.sqrt(jnp.sum(x * x))
    y = jnp.cross(z, x)
    B = jnp.stack([x, y, z], axis=1)
    M1 = jnp.where(moving, B.T @ A, A)
    M2 = jnp.where(moving, B, jnp.eye(3))
    r_hat, th_hat, ph_hat = sc.unit_vectors(obs.theta, obs.phi)
    M3 = jnp.stack([ph_hat, -th_hat, r_hat], axis=1)
    return M1, M2, M3, bm, moving


def motion_axis(obs, cfg: FastConfig):
    """The direction of motion as the pipeline uses it (after PsiConfig.tilt), in the moving
    observer's standard frame (right, up, forward; PsiConfig.standard_frame), float64: the axis of
    §7.3's cone (and its opposite). None-like zeros for a static observer."""
    beta, F, bm = _motion(obs, cfg)
    return jnp.where(bm > STATIC_BETA, F.T @ (beta / jnp.where(bm > 0, bm, 1.0)), 0.0)


def _centre_frame(c, M1, M2, bm, moving):
    """Steps 2-3 up to the table: camera-axis directions c (3 arrays in dtype) -> the
    canonic observer's direction of centre frame, and its polar form (phi_c, psi)."""
    dt = c[0].dtype
    M1, M2, bm = (x.astype(dt) for x in (M1, M2, bm))
    m = mat_components(M1, c)
    # step 2: the motion frame's latitude, the aberration (5.2.1), back to Cartesian
    ph_m, th_m = _to_polar(*m)
    sm = jnp.sin(th_m)
    s_can = (sm - bm) / (1.0 - bm * sm)
    th_can = jnp.arcsin(jnp.clip(s_can, -1.0, 1.0))
    k = mat_components(M2, list(_to_cartesian(ph_m, th_can)))
    k = [jnp.where(moving, k[j], m[j]) for j in range(3)]
    # step 3: the angle to the direction of centre
    ph_c, th_c = _to_polar(*k)
    return ph_c, jnp.asarray(math.pi / 2, dt) - th_c


def _polar_chain(c, table, M1, M2, M3, bm, moving, cfg: FastConfig):
    """From camera-axis directions c (3 arrays in dtype) to (status, dphi, lon, lat), every
    step in dtype (steps 2-5 of the module's docstring)."""
    dt = c[0].dtype
    ph_c, psi = _centre_frame(c, M1, M2, bm, moving)
    status, dphi = lookup(table, psi, cfg)
    # step 5: the landing point's polar form in the frame of the observer's position
    L = mat_components(
        M3.astype(dt), list(_to_cartesian(-ph_c, jnp.asarray(math.pi / 2, dt) - dphi))
    )
    lon, lat = _to_polar(*L)
    return status, dphi, lon, lat


def _screen_directions(camera, dt):
    """Step 1: the pixel's polar form (atan2(y, x), arctan |(x, y)|) and its Cartesian
    direction in the camera's axes (right, up, forward), in dtype."""
    X, Y = sc.ndc(camera, pixel_dtype(dt))
    X, Y = X.astype(dt), Y.astype(dt)
    ph = jnp.arctan2(Y, X)
    th = jnp.arctan(jnp.sqrt(X * X + Y * Y))
    st = jnp.sin(th)
    return [st * jnp.cos(ph), st * jnp.sin(ph), jnp.cos(th)]


@ft.partial(jax.jit, static_argnames=("cfg",))
def _rays(table, obs, camera, cfg: FastConfig):
    dt = jnp.dtype(cfg.dtype)
    M1, M2, M3, bm, moving = matrices(obs, cfg, sc.camera_rotation(camera))
    return _polar_chain(_screen_directions(camera, dt), table, M1, M2, M3, bm, moving, cfg)


@jax.jit
def _landing(status, lon, lat, texture):
    """The direction the texture is read at, (lon, lat) -> unit vector (float64 where x64 is
    on, from the pipeline's values), 0 off the sphere, and the shared sky sampled there."""
    ft_ = jnp.float64 if jax.config.jax_enable_x64 else jnp.float32
    L = jnp.stack(_to_cartesian(lon.astype(ft_), lat.astype(ft_)), -1)
    ok = (status == Status.SPHERE)[..., None]
    L = jnp.where(ok, L, 0.0)
    colour = jnp.where(ok, sc.sample(texture, L.astype(jnp.float32)), 0.0)
    return L, colour.astype(jnp.float32)


@ft.partial(jax.jit, static_argnames=("cfg",))
def canonic_directions(obs, camera, cfg: FastConfig):
    """Per pixel the canonic observer's viewing direction (right, up, forward) as the polar
    chain computes it (steps 1-3), (height, width, 3) float64 from the pipeline's (phi_c, psi):
    where §7.3's arcsin steps leave their error, before any table."""
    dt = jnp.dtype(cfg.dtype)
    M1, M2, _, bm, moving = matrices(obs, cfg, sc.camera_rotation(camera))
    ph_c, psi = _centre_frame(_screen_directions(camera, dt), M1, M2, bm, moving)
    ph_c, psi = ph_c.astype(jnp.float64), psi.astype(jnp.float64)
    return jnp.stack([jnp.sin(psi) * jnp.cos(ph_c), jnp.sin(psi) * jnp.sin(ph_c), jnp.cos(psi)], -1)


def render(scene: sc.Scene, cfg: FastConfig, table):
    """(status, landing, colour, dphi) per pixel."""
    status, dphi, lon, lat = _rays(table, scene.observer, scene.camera, cfg)
    landing, colour = _landing(status, lon, lat, scene.sky.texture)
    return status, landing, colour, dphi


@ft.partial(jax.jit, static_argnames=("cfg",))
def _deflection(table, observer, d, cfg: FastConfig):
    dt = jnp.dtype(cfg.dtype)
    M1, M2, M3, bm, moving = matrices(observer, cfg, jnp.eye(3))
    c = [d[..., j].astype(dt) for j in range(3)]
    status, dphi, _, _ = _polar_chain(c, table, M1, M2, M3, bm, moving, cfg)
    return status, dphi


def deflection(observer, d, r_sphere, cfg: FastConfig, table):
    """(status, dphi) of unit rest-space directions d (n, 3) (right, up, forward): steps 2-4."""
    return _deflection(table, observer, jnp.asarray(d), cfg)


@ft.partial(jax.jit, static_argnames=("cfg",))
def _coordinate(table, obs, camera, cfg: FastConfig):
    dt = jnp.dtype(cfg.dtype)
    M1, M2, _, bm, moving = matrices(obs, cfg, sc.camera_rotation(camera))
    _, psi = _centre_frame(_screen_directions(camera, dt), M1, M2, bm, moving)
    psi = psi.astype(jnp.float64 if jax.config.jax_enable_x64 else jnp.float32)
    return psi * ((table.psi.shape[0] - 1) / math.pi)


def coordinate(scene: sc.Scene, cfg: FastConfig, table):
    """psi / dpsi per pixel, in table intervals (the sample index, whatever the addressing)."""
    return _coordinate(table, scene.observer, scene.camera, cfg)


@ft.partial(jax.jit, static_argnames=("cfg",))
def _ratio(obs, camera, r_sphere, cfg: FastConfig):
    """g per pixel in the polar chain's own terms: the aberration's denominator gamma (1 -
    beta sin theta_m) from the motion frame's latitude theta_m (step 2), times the canonic
    observer's ratio at the forward component cos psi (step 3) (`_shift`)."""
    dt = jnp.dtype(cfg.dtype)
    M1, M2, _, bm, moving = matrices(obs, cfg, sc.camera_rotation(camera))
    c = _screen_directions(camera, dt)
    m = mat_components(M1.astype(dt), c)
    sm = jnp.sin(_to_polar(*m)[1])
    gamma = (1.0 / jnp.sqrt(1.0 - bm * bm)).astype(dt)
    den = jnp.where(moving, gamma * (1.0 - bm.astype(dt) * sm), jnp.ones_like(sm))
    _, psi = _centre_frame(c, M1, M2, bm, moving)
    return _shift.canonic_ratio(_shift.canonic_energies(obs, r_sphere, dt), den, jnp.cos(psi))


def ratio(scene: sc.Scene, cfg: FastConfig, table):
    """g per pixel (`FastConfig.ratio`)."""
    return _ratio(scene.observer, scene.camera, scene.r_sphere, cfg)
