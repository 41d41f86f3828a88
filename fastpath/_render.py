"""The thesis's per-pixel pipeline (§5.1-§5.2) and the per-ray API.

Per pixel: rest-space direction of the moving observer (the shared camera model) -> aberration
into the canonic observer's rest space (5.2.1, with beta from psi = <O_can, O_moving>^2,
5.2.2-5.2.3; written as the boost of the direction, which is what the thesis's rotation to
the direction of motion, aberration and rotation back compute) -> angle psi to C_can ->
table lookup -> landing point rotated by dphi in the plane of the ray -> texture.
Orbiting observers: the tilt (5.3.7), `thesis_tilt`.
G = c = 1; lengths in units of R."""

import functools as ft
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import scene as sc
from scene import RenderResult, Status

from ._config import FastConfig, resolve
from ._sigma import (
    SigmaConstants,
    SigmaTable,
    build_sigma_table,
    coordinate_of,
    interpolate,
    interpolate_columns,
    node_columns,
    sigma_constants,
    sigma_coordinate,
    sigma_status,
    status_of,
)
from ._table import Table, build_table

_SUPPORTED = ("canonic", "fall", "rain")


def thesis_tilt(beta, obs):
    """The thesis's tilt (5.3.7) applied to the velocity relative to the canonic observer
    (right = phi-hat, up = theta-hat, forward): the pipeline orients the plane of motion with
    gamma = zeta cos(phi), the small-zeta form of the exact sin(gamma) = sin(zeta) cos(phi)
    (zeta: inclination of the orbit plane, phi: azimuth from its ascending node). The net
    effect is the tangential velocity turned about the direction of centre by the difference;
    docs/physics.md §9."""
    r_hat, th_hat, ph_hat = sc.unit_vectors(obs.theta, obs.phi)
    vt = beta[0] * ph_hat + beta[1] * th_hat
    n = jnp.cross(r_hat, vt)
    nn = jnp.sqrt(jnp.sum(n * n))
    n = n / jnp.where(nn > 0, nn, 1.0)
    zeta = jnp.arccos(jnp.clip(n[2], -1.0, 1.0))
    phi_node = jnp.arctan2(n[0], -n[1])  # ascending node along z-hat x n
    cphi = jnp.cos(obs.phi - phi_node)
    delta = zeta * cphi - jnp.arcsin(jnp.clip(jnp.sin(zeta) * cphi, -1.0, 1.0))
    delta = jnp.where(nn > 0, delta, 0.0)
    c, s = jnp.cos(delta), jnp.sin(delta)
    return jnp.stack([c * beta[0] - s * beta[1], s * beta[0] + c * beta[1], beta[2]])


def relative_velocity(r, u, R):
    """Velocity (right, up, forward components, the canonic standard frame) of an observer
    with 4-velocity u ((v, r, th, ph) components) relative to the canonic observer at r.
    gamma = -<u, O_can> (the thesis's psi = gamma^2); undefined at r = R."""
    hr = 1.0 - R / r
    s = jnp.sqrt(jnp.abs(hr))
    z = jnp.zeros_like(s)
    O = jnp.where(hr > 0, jnp.stack([1 / s, z, z, z]), jnp.stack([1 / s, -s, z, z]))
    N = jnp.where(hr > 0, jnp.stack([1 / s, s, z, z]), jnp.stack([1 / s, z, z, z]))
    gamma = -sc.ef_inner(u, O, hr)
    return jnp.stack([u[3], u[2], -sc.ef_inner(u, N, hr)]) / gamma


def aberrate(d, beta):
    """Viewing direction d (..., 3) of an observer moving with velocity beta relative to the
    canonic one -> the canonic observer's viewing direction of the same photon (5.2.1).
    With n = -d the propagation direction: n_can = (n + ((gamma - 1) n.b_hat + gamma |beta|)
    b_hat) / (gamma (1 + beta.n))."""
    return jnp.stack(aberrate_components([d[..., k] for k in range(3)], beta), axis=-1)


def aberrate_components(d, beta):
    """`aberrate` on directions given as 3 arrays (the per-pixel form, see
    `scene.pixel_direction_components`); returns 3 arrays."""
    b2 = jnp.sum(beta * beta)
    bm = jnp.sqrt(b2)
    gamma = 1.0 / jnp.sqrt(1.0 - b2)
    b_hat = jnp.where(bm > 0, beta / jnp.where(bm > 0, bm, 1.0), jnp.zeros_like(beta))
    n = [-c for c in d]
    nb = n[0] * b_hat[0] + n[1] * b_hat[1] + n[2] * b_hat[2]
    nbeta = n[0] * beta[0] + n[1] * beta[1] + n[2] * beta[2]
    f = (gamma - 1.0) * nb + gamma * bm
    den = gamma * (1.0 + nbeta)
    n_can = [(n[k] + f * b_hat[k]) / den for k in range(3)]
    inv = 1.0 / jnp.sqrt(n_can[0] * n_can[0] + n_can[1] * n_can[1] + n_can[2] * n_can[2])
    return [-c * inv for c in n_can]


def lookup(table: Table, psi):
    """Status and dphi at angles psi from the table: dphi interpolated linearly between the
    two neighbouring samples where both reach the sphere; otherwise the nearest sample's
    status (the thesis's ring "vibration" comes from this switch, §4)."""
    N = table.psi.shape[0]
    dpsi = math.pi / (N - 1)
    x = jnp.clip(psi / dpsi, 0.0, N - 1.0)
    i = jnp.clip(jnp.floor(x).astype(jnp.int32), 0, N - 2)
    t = (x - i).astype(psi.dtype)
    s0, s1 = table.status[i], table.status[i + 1]
    d0, d1 = table.dphi[i].astype(psi.dtype), table.dphi[i + 1].astype(psi.dtype)
    both = (s0 == Status.SPHERE) & (s1 == Status.SPHERE)
    near0 = t < 0.5
    status = jnp.where(both, Status.SPHERE, jnp.where(near0, s0, s1)).astype(jnp.int32)
    dphi = jnp.where(both, d0 + t * (d1 - d0), jnp.where(near0, d0, d1))
    return status, jnp.where(status == Status.SPHERE, dphi, 0.0)


def _check_observer(observer):
    if float(observer.r) == float(observer.R):
        raise ValueError(
            f"the thesis's pipeline goes through the canonic observer, undefined "
            f"at r = R = {float(observer.R)}; move the observer to R(1 +- 1e-6)."
        )


def _canonic_directions(obs, camera, cfg: FastConfig):
    """Per pixel, the canonic observer's viewing direction (right, up, forward = C_can) of the
    photon the moving observer sees: the thesis's aberration (5.2.1) and tilt (5.3.7); three
    (height, width) arrays."""
    beta = relative_velocity(obs.r, obs.u, obs.R)
    if cfg.tilt == "thesis":
        beta = thesis_tilt(beta, obs)
    # float16 directions are made in float32 and cast: the camera's trig stays accurate.
    dirs = sc.pixel_direction_components(
        camera, jnp.float32 if cfg.dtype == "float16" else cfg.dtype
    )
    dt = jnp.dtype(cfg.dtype)
    return aberrate_components([c.astype(dt) for c in dirs], beta.astype(dt))


@ft.partial(jax.jit, static_argnames=("cfg",))
def _psi_coordinate(table: Table, obs, camera, cfg: FastConfig):
    d = _canonic_directions(obs, camera, cfg)
    psi = jnp.arccos(jnp.clip(d[2], -1.0, 1.0))
    return psi.astype(jnp.float64 if jax.config.jax_enable_x64 else jnp.float32) * (
        (table.psi.shape[0] - 1) / math.pi
    )


@jax.jit
def _sigma_coordinate(sf):
    return sigma_geometry(sf, sf.co.y1)[1]


def table_coordinate(scene: sc.Scene, config="thesis", *, table=None):
    """Per pixel (height, width), the continuous table coordinate the configuration reads:
    psi/dpsi (psi tables) or the graded node coordinate x (sigma tables), in units of one
    table interval. Its pixel-to-pixel differences say how many table samples cover a pixel
    (the thesis's blockiness where few samples cover many pixels, §5.2)."""
    cfg = resolve(config)
    obs = scene.observer
    if cfg.table == "exact":
        raise ValueError("config table='exact' reads no table; it has no table coordinate.")
    table = _checked_table(scene, cfg, table)
    if cfg.table == "psi":
        return _psi_coordinate(table, obs, scene.camera, cfg)
    return _sigma_coordinate(sigma_frame(table, obs, scene.camera, cfg, obs.radial))


@ft.partial(jax.jit, static_argnames=("cfg",))
def _psi_rays(table, obs, camera, cfg: FastConfig):
    """Per pixel before the landing point: directions, aberration, psi, lookup (status,
    dphi), the unit transverse direction t of the ray's plane (3 arrays), and r_hat."""
    d = _canonic_directions(obs, camera, cfg)
    dt = d[0].dtype
    _, th_hat, ph_hat = sc.unit_vectors(obs.theta, obs.phi)
    frame3 = jnp.stack([ph_hat, th_hat]).astype(dt)
    r_hat = (obs.position() / obs.r).astype(dt)
    psi = jnp.arccos(jnp.clip(d[2], -1.0, 1.0))
    status, dphi = lookup(table, psi)
    # Plane of the ray: its transverse direction in global coordinates (right = phi-hat,
    # up = theta-hat of the canonic frame).
    t = [d[0] * frame3[0, j] + d[1] * frame3[1, j] for j in range(3)]
    tn = jnp.sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2])
    safe = jnp.where(tn > 0, tn, 1.0)
    t = [jnp.where(tn > 0, t[j] / safe, frame3[0, j]) for j in range(3)]
    return status, dphi, t, r_hat


@jax.jit
def _cos_sin(dphi):
    """cos and sin of dphi in a program of their own: in one with the landing components,
    XLA CPU (no multi-output fusion; an optimization_barrier does not survive its pipeline)
    evaluates both again in each component's loop (1920x1080 float32, 2-core CPU: three
    loops of 6.3-7.0 ms)."""
    return jnp.cos(dphi), jnp.sin(dphi)


def _psi_landing(status, cd, sd, t, r_hat):
    """cos(dphi) r_hat + sin(dphi) t (3 arrays), 0 off the sphere."""
    ok = status == Status.SPHERE
    return [jnp.where(ok, cd * r_hat[j] + sd * t[j], 0.0) for j in range(3)]


_psi_landing_program = jax.jit(_psi_landing)


def _shade_geometry(table, obs, camera, cfg: FastConfig):
    """Per pixel after the table: directions, aberration, lookup, landing points (status,
    3 landing components, dphi), in three programs (`_psi_rays`, `_cos_sin`, the landing)."""
    status, dphi, t, r_hat = _psi_rays(table, obs, camera, cfg)
    cd, sd = _cos_sin(dphi)
    return status, _psi_landing_program(status, cd, sd, t, r_hat), dphi


@jax.jit
def _shade_colour(texture, status, landing):
    """The landing components stacked and the shared sky sampled there (black off the
    sphere)."""
    landing = jnp.stack(landing, axis=-1)
    colour = sc.sample(texture, landing.astype(jnp.float32))
    ok = (status == Status.SPHERE)[..., None]
    return landing, jnp.where(ok, colour, 0.0).astype(jnp.float32)


def _shade(table, obs, camera, texture, cfg: FastConfig):
    """Everything per frame after the table, in four compiled programs: pixel directions,
    aberration, lookup (`_psi_rays`); cos and sin of dphi; landing points; then the texture
    (`_shade_colour`). In one program XLA CPU evaluated each landing component's whole chain
    (arccos, lookup, cos, sin) again for the (..., 3) array the texture reads: 1920x1080
    float32, 2-core CPU, with the component-wise directions of
    `scene.pixel_direction_components`: 120 ms in one program."""
    status, landing, dphi = _shade_geometry(table, obs, camera, cfg)
    landing, colour = _shade_colour(texture, status, landing)
    return status, landing, colour, dphi


def _energy_row(obs):
    """Kerr-Schild covariant g_t mu = eta_t mu + H l_t l_mu (l = (1, x/r), H = R/r) at the
    observer, so that E = g_t mu K^mu; and r_hat."""
    H = obs.R / obs.r
    r_hat = obs.position() / obs.r
    return jnp.concatenate([jnp.reshape(-1.0 + H, (1,)), H * r_hat]), r_hat


class MomentumCoefficients(eqx.Module):
    """The per-frame part of `pixel_momenta`, in the pixel dtype: NDC axes x1 (width,) and
    y1 (height,), the coefficients of k = [k_r, k_theta, k_phi] and n E in (x, y, 1, n - 1),
    and the local basis (rows r_hat, theta_hat, phi_hat)."""

    x1: jnp.ndarray
    y1: jnp.ndarray
    Cl: jnp.ndarray
    c1: jnp.ndarray
    ul: jnp.ndarray
    ce: jnp.ndarray
    e1: jnp.ndarray
    ue: jnp.ndarray
    basis: jnp.ndarray


def momentum_coefficients(obs, camera, dt, radial=None) -> MomentumCoefficients:
    """Per frame, from the observer's own tetrad (the reference's camera model): see
    `pixel_momenta`. radial: static, as in `scene.tetrad`."""
    frame = sc.tetrad(obs, radial)
    rot = sc.camera_rotation(camera)
    C = rot.T @ frame[1:4]  # rows: coefficients of x, y and 1
    u = frame[0]
    g_t, _ = _energy_row(obs)
    basis = jnp.stack(sc.unit_vectors(obs.theta, obs.phi))  # rows r_hat, theta_hat, phi_hat
    ce = C @ g_t
    ue = g_t @ u
    Cl = C[:, 1:4] @ basis.T  # (3 NDC terms, 3 local components), float64 per frame
    ul = basis @ u[1:4]
    x1, y1 = sc.ndc_axes(camera, jnp.float32 if dt == jnp.float16 else dt)
    # -n u + C_1 = (C_1 - u) - (n - 1) u: for fast observers C_1 and u are O(gamma) and
    # their difference, formed here in float64, is O(1/gamma); n - 1 = (X^2 + Y^2)/(n + 1)
    # has no cancellation either (docs/physics.md §11).
    return MomentumCoefficients(
        x1=x1.astype(dt),
        y1=y1.astype(dt),
        Cl=Cl.astype(dt),
        c1=(Cl[2] - ul).astype(dt),
        ul=ul.astype(dt),
        ce=ce.astype(dt),
        e1=(ce[2] - ue).astype(dt),
        ue=ue.astype(dt),
        basis=basis.astype(dt),
    )


def momenta(co: MomentumCoefficients, X, Y):
    """Per pixel: k (3 arrays) and n E at NDC (X, Y) (broadcasting arrays in the dtype of
    co), linear in (X, Y, 1, n - 1)."""
    q = X * X + Y * Y
    m = q / (jnp.sqrt(q + 1.0) + 1.0)
    k = [X * co.Cl[0, j] + Y * co.Cl[1, j] + co.c1[j] - m * co.ul[j] for j in (0, 1, 2)]
    e = X * co.ce[0] + Y * co.ce[1] + co.e1 - m * co.ue
    return k, e


def pixel_momenta(obs, camera, dt, rows=None, radial=None):
    """Per pixel, from the observer's own tetrad (the reference's camera model): the spatial
    Kerr-Schild components of n K, where K = d - u is the backward tangent of the unit viewing
    direction d and n = |(x, y, 1)| its NDC length, in the local basis (r_hat, theta_hat,
    phi_hat): k = [k_r, k_theta, k_phi] (3 arrays, (height, width)); and n E (E = g(K, d/dt),
    the photon's energy). Linear in the NDC (x, y, 1, n) with per-frame coefficients
    (`momentum_coefficients`), so nothing here needs trig or a normalised direction; and the
    local basis makes k_perp = (k_theta, k_phi) free of cancellation where it is tiny against
    |k| (far observers looking at the hole: docs/physics.md §11). Also returns the basis
    (r_hat, theta_hat, phi_hat) as dt vectors.
    rows: optional NDC y values of some rows instead of the whole image (no caller in this
    repository passes it since the shader stopped tiling; kept for the exported API).
    radial: static, as in `scene.tetrad` (decide it on the host: `observer.radial`)."""
    co = momentum_coefficients(obs, camera, dt, radial)
    y1 = co.y1 if rows is None else rows.astype(dt)
    k, e = momenta(co, co.x1[None, :], y1[:, None])
    return k, e, co.basis


def _sigma_of(k):
    """(sigma, omega, p): sigma = -k_r/|k|, omega = |k_perp|^2/|k|^2 = 1 - sigma^2 without
    cancellation, p = k_perp/|k| (2 arrays), for k = [k_r, k_theta, k_phi] local components."""
    inv = 1.0 / jnp.sqrt(k[0] * k[0] + k[1] * k[1] + k[2] * k[2])
    p = [k[1] * inv, k[2] * inv]
    return -k[0] * inv, p[0] * p[0] + p[1] * p[1], p


def sigma_rays(obs, camera, dt, rows=None, radial=None):
    """(sigma, omega, p, E > 0, basis) per pixel; see `_sigma_of` and `fastpath._sigma`."""
    k, e, basis = pixel_momenta(obs, camera, dt, rows, radial)
    sigma, omega, p = _sigma_of(k)
    return sigma, omega, p, e > 0, basis


def sigma_landing(table: SigmaTable, sigma, omega, p, e_pos, basis, interp):
    """Status, node coordinate x, and the landing direction's 3 Cartesian components
    A r_hat + Q (p_theta theta_hat + p_phi phi_hat) (unit up to the interpolation error),
    read from the table, for rays given by `sigma_rays` (one program; `render` and the
    real-time shader use the same arithmetic from per-frame constants, `sigma_frame`)."""
    status = sigma_status(sigma, e_pos, table, omega)
    x = sigma_coordinate(sigma, table, omega)
    A = interpolate(table.A, x, interp)
    Q = interpolate(table.Q, x, interp)
    return status, x, landing_direction(basis, A, Q, p[0], p[1])


def landing_direction(basis, A, Q, p0, p1):
    """A r_hat + Q (p_theta theta_hat + p_phi phi_hat), 3 Cartesian components."""
    q1, q2 = Q * p0, Q * p1
    return [A * basis[0, j] + q1 * basis[1, j] + q2 * basis[2, j] for j in range(3)]


class SigmaFrame(eqx.Module):
    """Per frame, in the pixel dtype, everything the per-pixel sigma pipeline reads: the
    momenta's coefficients, the table's scalars and its interpolation columns
    (`_sigma.node_columns`) for A, Q and dphi. Built by its own program (`sigma_frame`) and
    passed to the per-pixel ones, which `render` and `fastpath.frame` share: fused into a
    per-pixel program, XLA CPU evaluates such scalar work (tan of the field of view, casts,
    1/r_obs) inside every per-pixel loop, at a cost and with results that depend on the
    fusion (1-2 float32 ulp in k)."""

    co: MomentumCoefficients
    sk: SigmaConstants
    A: tuple
    Q: tuple
    dphi: tuple


@ft.partial(jax.jit, static_argnames=("cfg", "radial"))
def sigma_frame(table: SigmaTable, obs, camera, cfg: FastConfig, radial: bool) -> SigmaFrame:
    """`SigmaFrame` of (table, observer, camera) for configuration cfg (static radial: as in
    `scene.tetrad`)."""
    dt = jnp.dtype(cfg.dtype)
    return SigmaFrame(
        co=momentum_coefficients(obs, camera, dt, radial),
        sk=sigma_constants(table, dt),
        A=node_columns(table.A, cfg.interp, dt),
        Q=node_columns(table.Q, cfg.interp, dt),
        dphi=node_columns(table.dphi, cfg.interp, dt),
    )


def sigma_geometry(sf: SigmaFrame, y):
    """Rows at NDC y (the pixel dtype): status, node coordinate x, and p = k_perp/|k|
    (2 arrays)."""
    k, e = momenta(sf.co, sf.co.x1[None, :], y[:, None])
    sigma, omega, p = _sigma_of(k)
    return status_of(sf.sk, sigma, omega, e > 0), coordinate_of(sf.sk, sigma, omega), p


def _exact_fates(k, e, basis, obs, r_sphere):
    """Per-ray (status, dphi, t_hat) by the elliptic solution from the local momenta
    k = [k_r, k_theta, k_phi]: b = r |k_perp| / |E|, outward <=> k_r >= 0, E <= 0 inside the
    horizon: OTHER_UNIVERSE; t_hat = k_perp/|k_perp| in Cartesian components (3 arrays)."""
    kpn = jnp.sqrt(k[1] * k[1] + k[2] * k[2])
    b = obs.r * kpn / jnp.abs(e)
    b = jnp.where(jnp.isfinite(b), b, 1e300)
    u_s = jnp.where(jnp.isfinite(r_sphere), 1.0 / r_sphere, 0.0)
    status, dphi = sc.swept_angle(1.0 / obs.r, u_s, b, k[0] >= 0, obs.R)
    status = jnp.where((obs.r < obs.R) & (e <= 0), int(Status.OTHER_UNIVERSE), status)
    safe = jnp.where(kpn > 0, kpn, 1.0)
    t_hat = [(k[1] * basis[1, j] + k[2] * basis[2, j]) / safe for j in range(3)]
    return status.astype(jnp.int32), dphi, t_hat


@ft.partial(jax.jit, static_argnames=("interp",))
def _shade_sigma(sf: SigmaFrame, texture, interp: str):
    status, x, p = sigma_geometry(sf, sf.co.y1)
    A = interpolate_columns(sf.A, x, interp)
    Q = interpolate_columns(sf.Q, x, interp)
    dphi = interpolate_columns(sf.dphi, x, interp)
    L = landing_direction(sf.co.basis, A, Q, p[0], p[1])
    inv = 1.0 / jnp.sqrt(L[0] * L[0] + L[1] * L[1] + L[2] * L[2])
    ok = status == Status.SPHERE
    landing = jnp.stack([jnp.where(ok, c * inv, 0.0) for c in L], axis=-1)
    colour = sc.sample(texture, landing.astype(jnp.float32))
    colour = jnp.where(ok[..., None], colour, 0.0).astype(jnp.float32)
    return status, landing, colour, jnp.where(ok, dphi, 0.0)


@ft.partial(jax.jit, static_argnames=("cfg", "radial"))
def _shade_exact(obs, camera, texture, r_sphere, cfg: FastConfig, radial: bool):
    """The per-pixel analytic variant: b and the ray plane from the same momenta, the swept
    angle from Carlson's R_F (float64), the landing point by cos/sin."""
    k, e, basis = pixel_momenta(obs, camera, jnp.float64, radial=radial)
    status, dphi, t_hat = _exact_fates(k, e, basis, obs, r_sphere)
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


def check_precision(table, cfg: FastConfig, observer):
    """Where float16 cannot give a sigma table's statuses, refuse with a ValueError naming
    the values and the rule (docs/physics.md §11):
    - omega* (the critical ray's sin^2 psi~, about 27 R^2 / 4 r_obs^2 far away) must be a
      normal float16 (>= 6.1e-5, r_obs below about 330 R); below, float16 has fewer than 11
      significant bits and then none;
    - the observer's 4-velocity in Kerr-Schild components must stay below 32: the per-pixel
      momenta cancel terms of size |u| down to results of size 1/|u|, a relative rounding of
      eps |u|^2, which reaches 1 at |u| = 32 in float16 (eps = 9.8e-4)."""
    if cfg.table != "sigma" or cfg.dtype != "float16":
        return
    om_c, tiny = float(table.om_c), float(np.finfo(np.float16).tiny)
    if om_c < tiny:
        raise ValueError(
            f"dtype float16 cannot resolve the shadow seen from r_obs = {float(table.r_obs):g}: "
            f"its critical omega* = sin^2(psi~_c) = {om_c:.3g} is below float16's smallest "
            f"normal number {tiny:.3g} (r_obs must be below about 330 R); use float32 or "
            "float64."
        )
    u = float(np.max(np.abs(np.asarray(sc.tetrad(observer)[0]))))
    if u > 32.0:
        raise ValueError(
            f"dtype float16 cannot represent the pixel momenta of an observer whose "
            f"Kerr-Schild 4-velocity reaches {u:.3g}: it must stay <= 32 (float16 rounding "
            "times |u|^2 below 1); use float32 or float64."
        )


def _checked_table(scene: sc.Scene, cfg: FastConfig, table):
    """The scene's checks before any per-pixel work (the psi pipeline's r = R refusal, the
    float16 limits), and its table: the one passed in, or a new one."""
    obs = scene.observer
    if cfg.table == "psi":
        _check_observer(obs)
    if table is None:
        table = make_table(float(obs.r), float(scene.r_sphere), float(scene.R), cfg)
    check_precision(table, cfg, obs)
    return table


def make_table(r_obs, r_sphere, R, config="thesis"):
    """The table a configuration reads for (r_obs, r_sphere): a psi `Table`, a `SigmaTable`,
    or None for "exact"."""
    cfg = resolve(config)
    if cfg.table == "psi":
        return build_table(r_obs, r_sphere, R, cfg)
    if cfg.table == "sigma":
        return build_sigma_table(r_obs, r_sphere, R, table_size=cfg.table_size, grading=cfg.grading)
    return None


def render(
    scene: sc.Scene, config="thesis", *, table: Table | SigmaTable | None = None
) -> RenderResult:
    """Fast-path render with a named configuration (or a FastConfig); returns the reference's
    result type. Pass `table` (from `make_table`, for the same configuration, r_obs and
    r_sphere) to reuse it."""
    cfg = resolve(config)
    obs = scene.observer
    cam = scene.camera
    table = _checked_table(scene, cfg, table)
    if cfg.table == "psi":
        status, landing, colour, dphi = _shade(table, obs, cam, scene.sky.texture, cfg)
    elif cfg.table == "sigma":
        sf = sigma_frame(table, obs, cam, cfg, obs.radial)
        status, landing, colour, dphi = _shade_sigma(sf, scene.sky.texture, cfg.interp)
    else:
        status, landing, colour, dphi = _shade_exact(
            obs, cam, scene.sky.texture, scene.r_sphere, cfg, obs.radial
        )
    z = np.zeros((cam.height, cam.width))
    return RenderResult(
        status=status,
        landing=landing,
        colour=colour,
        dphi=dphi,
        impact=z,
        steps=np.zeros((cam.height, cam.width), np.int32),
        null_residual=z,
        ang_mom_residual=z,
    )


def _deflection_momenta(o, d, r_sphere, cfg: FastConfig):
    """(status, dphi) of unit rest-space directions d (n, 3) for the sigma and exact
    configurations: the same momenta as `pixel_momenta`, for given directions."""
    table = None if cfg.table == "exact" else make_table(float(o.r), r_sphere, float(o.R), cfg)
    if table is not None:
        check_precision(table, cfg, o)
    return _deflection_rays(o, d, jnp.asarray(r_sphere), table, cfg)


@ft.partial(jax.jit, static_argnames=("cfg",))
def _deflection_rays(o, d, r_sphere, table, cfg: FastConfig):
    frame = sc.tetrad(o)
    K = d @ frame[1:4] - frame[0]
    basis = jnp.stack(sc.unit_vectors(o.theta, o.phi))
    kl = K[:, 1:4] @ basis.T
    k = [kl[:, 0], kl[:, 1], kl[:, 2]]
    g_t, _ = _energy_row(o)
    e = K @ g_t
    if cfg.table == "exact":
        st_, dp, _ = _exact_fates(k, e, basis, o, r_sphere)
        return st_, jnp.where(st_ == Status.SPHERE, dp, 0.0)
    dt = jnp.dtype(cfg.dtype)
    sigma, omega, _ = _sigma_of([c.astype(dt) for c in k])
    st_ = sigma_status(sigma, e > 0, table, omega)
    dp = interpolate(table.dphi, sigma_coordinate(sigma, table, omega), cfg.interp)
    return st_, jnp.where(st_ == Status.SPHERE, dp, 0.0)


def deflection(alpha, r_obs, r_sphere, *, config="thesis", observer="canonic", r_start=None, R=1.0):
    """Per-ray fast path mirroring `reference.deflection`: (status, dphi) through the table.
    One table is built per distinct (r_obs, r_sphere, r_start)."""
    cfg = resolve(config)
    if observer not in _SUPPORTED:
        raise ValueError(f"observer must be one of {_SUPPORTED}, got {observer!r}.")
    a, ro, rs = np.broadcast_arrays(
        np.asarray(alpha, float), np.asarray(r_obs, float), np.asarray(r_sphere, float)
    )
    rst = np.broadcast_to(np.asarray(r_start if r_start is not None else np.nan, float), a.shape)
    if np.any((a < 0) | (a > math.pi) | ~np.isfinite(a)):
        raise ValueError("alpha must lie in [0, pi] rad.")
    status = np.zeros(a.shape, np.int32)
    dphi = np.zeros(a.shape)
    keys = np.stack([ro.ravel(), rs.ravel(), rst.ravel()], axis=-1)
    uniq, inv = np.unique(keys, axis=0, return_inverse=True)
    inv = inv.reshape(a.shape)
    for j, (r0, r1, r2) in enumerate(uniq):
        o = sc.radial_observer(observer, r0, r2 if observer == "fall" else None, R=R)
        if cfg.table == "psi":
            _check_observer(o)
        if not (r1 > R) or r1 == r0:
            raise ValueError(f"r_sphere must be > R = {R} and differ from r_obs, got {r1}.")
        m = inv == j
        dt = jnp.dtype(cfg.dtype)
        d = jnp.stack([jnp.sin(a[m]), jnp.zeros(m.sum()), jnp.cos(a[m])], axis=-1)
        if cfg.table == "psi":
            table = build_table(r0, r1, R, cfg)
            d = aberrate(d.astype(dt), relative_velocity(o.r, o.u, o.R).astype(dt))
            st_, dp = lookup(table, jnp.arccos(jnp.clip(d[..., 2], -1.0, 1.0)))
        else:
            st_, dp = _deflection_momenta(o, d, r1, cfg)
        status[m], dphi[m] = np.asarray(st_), np.asarray(dp, float)
    return status, dphi
