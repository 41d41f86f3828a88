"""The sigma family's disk (issue 33, part 1): beside the sigma -> landing table, a table of the
radius along each sigma node's ray against the swept angle, so that a pixel's crossings of the
disk's plane z = 0 are the line of nodes (per-pixel arithmetic) and one table read each.
docs/physics.md §20. G = c = 1; lengths in units of R.

The table. Node i is the sky table's node ray (`_sigma_table.node_rays`: the same sigma_i, b_i
and (du/dphi)^2 at the observer); along it x = u - u_obs is sampled at phi_j = (j - 1) h, j = 0
.. M + 2, h = pi / P, M = K P for K crossings (P = `PER_PI` of the dtype; one sample before 0
and two past K pi for the cubic stencils), from the exact solution (`analytic.ray_orbit`,
`x_at`: the Jacobi form and one Newton step on Carlson's swept angle) up to the ray's end, and
past it by the Jacobi form's own continuation (smooth; clipped to u in [-1/R, max(2/R, 2
u_obs)] where it runs to the singularity, which only a stencil at the end of a nearly radial
ray reaches). At fixed phi, x depends smoothly on sigma across the critical ray (the orbit
equation's flow is analytic in its initial data: rays on either side of sigma* differ only
after their windings), so the nodes' grading toward sigma*, made for the swept angle's log
divergence, is where x(sigma) also varies fastest. Beside it, per node the angle where its ray
ends (the sky sphere for SPHERE, the horizon for HOLE and OTHER_UNIVERSE, u = 0 for ESCAPE),
carried per status as the sky table carries its values: `ends[S]` holds each node's own end
where the node's status is S, else the nearest such node's, so that a pixel reads the end of
rays of its own status.

Per pixel (the sigma pipeline's k, E and basis): t_hat = k_perp / |k_perp| in Cartesian
components, the line of nodes phi_0 = atan2(-r_hat_z, t_hat_z) mod pi (phi_0 = pi for an
observer in the plane), phi_k = phi_0 + k pi; crossing k exists where phi_k <= the end read for
the pixel's (exact) status, and an observer in the plane looking along it crosses nowhere
(`reference._disk`'s rules); x_k is read cubically (4-point Lagrange) in phi on the four nodes
around the pixel's node coordinate, then cubically between them (16 samples, one stencil:
linear in sigma left 4e-6 of r at the median on the M87* view at 2048 nodes; the samples per pi
in phi: `PER_PI`), r_k = 1 / (u_obs + x_k); the direction there n = cos phi_k r_hat + sin
phi_k t_hat gives the azimuth; the crossing is on the disk where r_inner <= r_k <= r_outer; g =
1 / (u^t (E + Omega L_z)) (`scene.disk_ratio`), with E and L_z = r (r_hat x k)_z of the
backward tangent, both scaled by the pixel's NDC length n as the momenta are, which the ratio
divides out.

Measured (issue 33, 24x14 on the disk catalogue, against `reference.render`): no crossing
that exists in one and not the other, none on the disk in one only; float64 (8192 nodes, 256
samples per pi) median |dr|/r <= 4.2e-10, max 5.4e-9 where a disk can lie (r >= 1.5 R), and
up to 8.3e-6 inside the horizon on rays of E near 0 seen from inside it (their neighbouring
nodes hold no photon, z = 1/b^2 < 0, and the stencil straddles them); float32 k = 0 median
<= 7.9e-7, p99 <= 3.4e-5, k = 1 median 4e-6 to 8.5e-6: the pixel's float32 sigma rounding,
amplified e^pi per half winding as the photon ring demagnifies its images."""

import functools as ft
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import scene as sc
from analytic import line_of_nodes, ray_orbit, x_clamp, x_closed, x_ends, x_newton
from scene import Status

from ._momenta import direction_momenta, momenta
from ._sigma import _sigma_of
from ._sigma_table import (
    SigmaTable,
    coordinate_of,
    nearest_source,
    node_bucket,
    padded_nodes,
    sigma_constants,
    sigma_status,
    status_of,
)
from ._texture import atan2_poly

# phi samples per pi, by the pipeline's dtype: the cubic's error ~ h^4 (3/128) |x^(4)| fell 16x
# from 64 to 128 per pi on the M87* view (sigma-f64: median |dr|/r 7.1e-8 -> 4.4e-9), and 256
# with 8192 nodes gave 2.8e-10; at float32 64 and 32 per pi gave the same (rounding rules).
PER_PI = {"float16": 64, "float32": 64, "float64": 256}
N_STATUS = len(Status)


class SigmaDiskTable(eqx.Module):
    """The radius along each sigma node's ray against the swept angle (`build_disk_table`).

    **Fields:**

    - `xw`: (N, M + 3) x sqrt(1 - sigma_i^2), x = u - u_obs at phi_j = (j - 1) h, j = 0 ..
      M + 2 (M = K per_pi), sigma_i the node's (1 - sigma_i^2 floored as the sky table's
      `one_m`: min(1e-6 om_c, 1e-12)).
    - `ends`: (len(Status), N) the swept angle where the ray ends, per status S: each node's
      own where its status is S, else the nearest such node's (0 where no node has S).
    - `h`: () the sample spacing pi / per_pi.
    - `u_obs`: () 1 / r_obs.
    - `n_orders`: K, the crossings the table reaches (static).
    """

    xw: jnp.ndarray
    ends: jnp.ndarray
    h: jnp.ndarray
    u_obs: jnp.ndarray
    n_orders: int = eqx.field(static=True)


def build_disk_table(table: SigmaTable, n_orders: int, per_pi: int = 64) -> SigmaDiskTable:
    """The disk table beside a sigma table, for crossings k = 0 .. n_orders - 1.

    **Arguments:**

    - `table`: the `SigmaTable` (its nodes and its observer, sphere and R).
    - `n_orders`: K, the number of crossings (the disk's max_order + 1).
    - `per_pi`: samples in phi per pi (default 64; `PER_PI` by dtype).

    **Returns:**

    A `SigmaDiskTable` (float64; float32 where JAX's x64 is off).
    """
    n = table.A.shape[0]
    return _build(table.r_obs, table.r_sphere, table.R, n, table.grading, table.n_far,
                  int(n_orders), int(per_pi))  # fmt: skip


def _carried(values, status):
    """(len(Status), N): per status S, values where the node's status is S, else the nearest
    such node's (`_sigma_table.nearest_source`, as the sky table carries A and Q; 0 where
    none has S)."""
    rows = []
    for s in range(N_STATUS):
        ok = status == s
        rows.append(jnp.where(jnp.any(ok), values[nearest_source(ok)], 0.0))
    return jnp.stack(rows)


@jax.jit
def _rows(u0, u_s, b, outward, R, v2, r_obs, one_m, phi):
    """The table's rows x sqrt(1 - sigma^2) at swept angles phi for the (padded) nodes, and
    the ends' inputs: one program for every table (`_sigma_table.node_bucket`: the orbits are
    computed here too, as the rows read them, so that the rows are the same bit for bit
    whatever the bucket)."""
    orb = ray_orbit(u0, u_s, b, outward, R, v2, r_obs)
    # OTHER_UNIVERSE (E <= 0 inside the horizon): the same orbit, ended at its first horizon
    # crossing (`analytic.ray_orbit`'s `other`)
    other = ray_orbit(u0, u_s, b, outward, R, v2, r_obs, other=jnp.ones_like(outward))
    phi = phi[None, :]
    o, oo = (jax.tree.map(lambda a: a[:, None], ob) for ob in (orb, other))  # (N, 1) fields
    xc, apsi = x_closed(o, phi)  # (one Jacobi form for both: the same orbit)
    p0 = jnp.maximum(phi, 0.0)
    # on the ray (`x_refine`: clamped, one Newton step, NaN past its end), up to the farther
    # of the two ends: the Newton step is the orbit's, taken once for both
    xn = x_newton(o, x_clamp(o, xc), apsi, R)
    on_ray = x_ends(o, p0, xn)
    on_ray = jnp.where(jnp.isfinite(on_ray), on_ray, x_ends(oo, p0, xn))
    # the continuation past the end (and before 0): the nearly radial rays' line, else the
    # Jacobi form itself
    cont = jnp.where(o.small, jnp.where(o.sigma > 0, 1.0, -1.0) * phi / o.b, xc)
    inside = (phi >= 0) & (phi <= jnp.maximum(o.phi_end, oo.phi_end)) & jnp.isfinite(on_ray)
    x = jnp.where(inside, on_ray, cont)
    u_hi = jnp.maximum(2.0 / R, 2.0 * u0)  # (an observer inside the horizon: u_obs > 1/R)
    x = jnp.clip(jnp.where(jnp.isfinite(x), x, u_hi - u0), -1.0 / R - u0, u_hi - u0)
    # tabulated as x sqrt(1 - sigma^2): a nearly radial ray's x runs like -+phi cot(psi) u_obs,
    # steeper without bound as its sigma -> +-1, which a stencil across nodes of other sigma
    # cannot follow; times sin(psi) = sqrt(1 - sigma^2) it is smooth in sigma (docs/physics.md
    # §20), and a pixel divides its own factor back out
    xw = x * jnp.sqrt(one_m)[:, None]
    return xw, (orb.phi_end, orb.status, other.phi_end, other.status)


@ft.partial(jax.jit, static_argnames=("n", "n_orders"))
def _finish(xw, ends_in, h, u0, n, n_orders):
    xw = xw[:n]
    phi_end, status, o_end, o_status = (a[:n] for a in ends_in)
    # the exactly radial nodes (sigma = -1, +1: the first and last) sweep no angle (their rays
    # end at phi ~ 0), so their whole row is continuation, which for b -> 0 runs to a pole
    # within phi ~ b: they hold the quadratic extrapolation, in node index, of the next three
    # nodes' rows, the smooth extension a stencil reaching them reads
    xw = xw.at[0].set(3.0 * xw[1] - 3.0 * xw[2] + xw[3])
    xw = xw.at[-1].set(3.0 * xw[-2] - 3.0 * xw[-3] + xw[-4])
    ends = _carried(phi_end, status)
    o_u = int(Status.OTHER_UNIVERSE)
    ends = ends.at[o_u].set(_carried(o_end, o_status)[o_u])
    return SigmaDiskTable(xw=xw, ends=ends, h=h, u_obs=u0, n_orders=n_orders)


def _build(r_obs, r_sphere, R, n, grading, n_far, n_orders, per_pi, bucket=None):
    """The disk table of the n-node sigma table's nodes, its rows' program run at `bucket`
    nodes (default `_sigma_table.node_bucket(n)`; any bucket >= n gives the same table) and
    at the M + 3 angles phi_j = (j - 1) h (the same products the program used to form)."""
    bucket = node_bucket(n) if bucket is None else int(bucket)
    nr, p = padded_nodes(r_obs, r_sphere, R, n, grading, n_far, bucket)
    dt = np.dtype(r_obs.dtype)
    h = dt.type(math.pi / per_pi)
    phi = (np.arange(n_orders * per_pi + 3, dtype=dt) - dt.type(1.0)) * h
    xw, ends_in = _rows(nr["u0"], nr["u_s"], p["b"], p["outward"], R, p["v2"], r_obs,
                        p["one_m"], phi)  # fmt: skip
    return _finish(xw, ends_in, jnp.asarray(h), nr["u0"], n, n_orders)


class DiskUniforms(eqx.Module):
    """The disk table and the frame's constants in the pixel dtype (`disk_uniforms`)."""

    xw: jnp.ndarray  # (N (M + 3),) flattened
    ends: jnp.ndarray  # (len(Status) + 1, N): the table's, and -inf (the rays in the plane)
    inv_h: jnp.ndarray
    u_obs: jnp.ndarray
    r_obs: jnp.ndarray
    r_hat_z: jnp.ndarray
    r_inner: jnp.ndarray
    r_outer: jnp.ndarray
    R: jnp.ndarray
    stride: int = eqx.field(static=True)
    n_orders: int = eqx.field(static=True)
    per_pi: int = eqx.field(static=True)


def disk_uniforms(dtab: SigmaDiskTable, scene, dt) -> DiskUniforms:
    """`DiskUniforms` of a disk table and a disk scene in dtype dt."""
    obs, disk = scene.observer, scene.disk
    basis = jnp.stack(sc.unit_vectors(obs.theta, obs.phi))
    return table_uniforms(dtab, dt, obs.r, basis[0, 2], disk.r_inner, disk.r_outer, scene.R)


def table_uniforms(dtab: SigmaDiskTable, dt, r_obs, r_hat_z, r_inner, r_outer, R) -> DiskUniforms:
    """`DiskUniforms` of a disk table and the frame's scalars (each cast to dt): the
    observer's radius, the z component of its r_hat, the disk's radii and the horizon's."""
    return DiskUniforms(
        xw=dtab.xw.reshape(-1).astype(dt),
        ends=jnp.concatenate([dtab.ends, jnp.full((1, dtab.ends.shape[1]), -jnp.inf)]).astype(dt),
        inv_h=(1.0 / dtab.h).astype(dt),
        u_obs=dtab.u_obs.astype(dt),
        r_obs=jnp.asarray(r_obs).astype(dt),
        r_hat_z=jnp.asarray(r_hat_z).astype(dt),
        r_inner=jnp.asarray(r_inner).astype(dt),
        r_outer=jnp.asarray(r_outer).astype(dt),
        R=jnp.asarray(R).astype(dt),
        stride=dtab.xw.shape[1],
        n_orders=dtab.n_orders,
        per_pi=(dtab.xw.shape[1] - 3) // dtab.n_orders,
    )


def plane_tol(kp, dt):
    """The tolerance on t_hat_z below which an observer in the plane sees a ray in it
    (`analytic.line_of_nodes`), for kp = |k_perp| / |k|: k's components are sums of four
    products of per-frame coefficients (each rounded to dt once) with the NDC terms, so an
    exact 0 of (k_perp)_z comes out within ~8 eps |k| (on the edge-on view at 48x27 the
    float64 middle row's was 1.3e-18 |k|, 0.006 eps), and t_hat_z divides it by |k_perp|."""
    return 8.0 * float(jnp.finfo(dt).eps) / jnp.where(kp > 0, kp, 1.0)


def _cubic(t):
    """The 4-point Lagrange weights at t in [0, 1] between the stencil's samples 1 and 2."""
    return (
        -t * (t - 1.0) * (t - 2.0) / 6.0,
        (t + 1.0) * (t - 1.0) * (t - 2.0) / 2.0,
        -(t + 1.0) * t * (t - 2.0) / 2.0,
        (t + 1.0) * t * (t - 1.0) / 6.0,
    )


class PixelGeometry(eqx.Module):
    """Per pixel what a disk's crossings read (`pixel_geometry`), each (H, W) in the pixel
    dtype: the node coordinate `xn`, the line of nodes `phi0`, the row of the disk table's
    ends the pixel reads `row` (int32: its status; `N_STATUS`, whose ends are -inf, for a ray in
    the plane: no crossing), the
    direction at phi_0 in the plane `nx`, `ny` (global x, y), E and L_z of the backward
    tangent divided by the pixel's NDC length, `e`, `lz`, and the pixel's sqrt(1 - sigma^2),
    `w` (`weight_of`), which divides the table's x sqrt(1 - sigma^2) back to x."""

    xn: jnp.ndarray
    phi0: jnp.ndarray
    row: jnp.ndarray
    nx: jnp.ndarray
    ny: jnp.ndarray
    e: jnp.ndarray
    lz: jnp.ndarray
    w: jnp.ndarray


def weight_of(sk, omega):
    """A ray's sqrt(1 - sigma^2) from omega = |k_perp|^2 / |k|^2 (`_sigma._sigma_of`: the
    same quantity without cancellation), floored as the nodes' `one_m` is (min(1e-6 om_c,
    1e-12), `_sigma_table.node_rays`): the factor the disk table's x carries."""
    return jnp.sqrt(jnp.maximum(omega, jnp.minimum(1e-6 * sk.om_c, 1e-12)))


def pixel_geometry(du: DiskUniforms, sk, co, X, Y) -> PixelGeometry:
    """The `PixelGeometry` at NDC (X, Y) (the sigma pipeline's k, E and basis)."""
    k, e = momenta(co, X, Y)
    sigma, omega, p = _sigma_of(k)
    status = status_of(sk, sigma, omega, e > 0)
    xn = coordinate_of(sk, sigma, omega)
    basis = co.basis
    kp = jnp.sqrt(omega)
    safe = jnp.where(kp > 0, kp, 1.0)
    t_hat = [(p[0] * basis[1, j] + p[1] * basis[2, j]) / safe for j in range(3)]
    phi0, in_plane = line_of_nodes(du.r_hat_z, t_hat[2], plane_tol(kp, kp.dtype), _atan2)
    # E and L_z = r (r_hat x k)_z of the backward tangent, both scaled by n = |(X, Y, 1)| (the
    # momenta's NDC length), which `scene.disk_ratio` takes divided out
    v = [k[1] * basis[1, j] + k[2] * basis[2, j] for j in range(3)]
    lz = du.r_obs * (basis[0, 0] * v[1] - basis[0, 1] * v[0])
    q = X * X + Y * Y
    n_ndc = 1.0 + q / (jnp.sqrt(q + 1.0) + 1.0)
    # the direction at phi_0, cos(phi_0) r_hat + sin(phi_0) t_hat, without trig: the orbit
    # plane's vector with no z component is t_hat_z r_hat - r_hat_z t_hat (norm rho, r_hat and
    # t_hat orthonormal), which is the direction at atan2(-r_hat_z, t_hat_z); phi_0 adds pi
    # to that angle where it is negative (r_hat_z > 0), and is pi for an observer in the plane
    # (the direction -r_hat); at phi_k the sign (-1)^k
    rz = du.r_hat_z
    rho = jnp.sqrt(t_hat[2] * t_hat[2] + rz * rz)
    sg = jnp.where(rz > 0, -1.0, 1.0) / jnp.where(rho > 0, rho, 1.0)
    nx = jnp.where(rz == 0, -basis[0, 0], sg * (t_hat[2] * basis[0, 0] - rz * t_hat[0]))
    ny = jnp.where(rz == 0, -basis[0, 1], sg * (t_hat[2] * basis[0, 1] - rz * t_hat[1]))
    return PixelGeometry(
        xn=xn,
        phi0=phi0,
        row=jnp.where(in_plane, N_STATUS, status),
        nx=nx,
        ny=ny,
        e=e / n_ndc,
        lz=lz / n_ndc,
        w=weight_of(sk, omega),
    )


def x_of(du: DiskUniforms, xn, phi0, kk: int, w):
    """x = u - u_obs at crossing kk of pixels at node coordinate xn and line of nodes phi0,
    of sqrt(1 - sigma^2) w (`weight_of`): the table's x sqrt(1 - sigma^2), cubic (4-point
    Lagrange) in phi on the four nodes around xn, then cubic between them (16 samples),
    divided by w. phi_k = phi_0 + k pi sits k per_pi samples after phi_0: one fraction for
    every k (phi_0 / h < per_pi rounds 3x less than phi_k / h at k = 2)."""
    n_nodes = du.ends.shape[1]
    i1 = jnp.clip(jnp.floor(xn), 1, n_nodes - 3)
    wn = _cubic(xn - i1)
    i1 = i1.astype(jnp.int32)
    t0 = phi0 * du.inv_h
    j00 = jnp.clip(jnp.floor(t0), 0, du.per_pi - 1)
    wp = _cubic(t0 - j00)
    j00 = j00.astype(jnp.int32)
    m = du.stride
    base = (i1 - 1) * m + j00 + kk * du.per_pi
    xk = 0.0
    for a in range(4):  # 4 x 4 samples: cubic in phi on each node, then cubic in sigma
        vals = [du.xw[base + a * m + q] for q in range(4)]
        xk = xk + wn[a] * (wp[0] * vals[0] + wp[1] * vals[1] + wp[2] * vals[2] + wp[3] * vals[3])
    return xk / w


def end_of(du: DiskUniforms, pg: PixelGeometry):
    """The swept angle where each pixel's ray ends: its status's row of the ends, linear
    between the nodes around xn (-inf for a ray in the plane). One flat gather each side (from
    the materialised row and xn: computed with the status in the gather's loop, XLA CPU took
    40 ms at 1920x1080)."""
    n_nodes = du.ends.shape[1]
    i0 = jnp.clip(jnp.floor(pg.xn), 0, n_nodes - 2)
    f = pg.xn - i0
    j = pg.row * n_nodes + i0.astype(jnp.int32)
    ends = du.ends.reshape(-1)
    return (1.0 - f) * ends[j] + f * ends[j + 1]


def radius_of(du: DiskUniforms, pg: PixelGeometry, xk, end, kk: int):
    """(r, hit) of crossing kk from its x: r = 1 / (u_obs + x), NaN where the ray has ended
    before phi_k (end: `end_of`; -inf for a ray in the plane) and where u = u_obs + x <= 0
    (past infinity: no radius; the stencil of a nearly radial ray, whose x runs like
    +-phi / b, can read there, docs/physics.md §21); hit where r_inner <= r <= r_outer."""
    u = du.u_obs + xk
    ok = (pg.phi0 + kk * math.pi <= end) & (u > 0)
    r = jnp.where(ok, 1.0 / jnp.where(u > 0, u, 1.0), jnp.nan)
    return r, ok & (r >= du.r_inner) & (r <= du.r_outer)


def _atan2(y, x):
    """arctan2 in the pipeline's dtype: float64's own; in float32 and float16 the shader's
    polynomial (`_texture.atan2_poly`, |error| <= 1e-7 rad, below float32's ulp of angles
    in [1, pi)), since XLA CPU's float32 arctan2 took 35 ms at 1920x1080, the polynomial 4."""
    return jnp.arctan2(y, x) if y.dtype == jnp.float64 else atan2_poly(y, x)


def azimuth_of(pg: PixelGeometry, r, kk: int):
    """The global azimuth of the ray's direction at crossing kk (NaN where r is)."""
    sg = 1.0 if kk % 2 == 0 else -1.0
    return jnp.where(jnp.isnan(r), jnp.nan, _atan2(sg * pg.ny, sg * pg.nx))


def ratio_of(du: DiskUniforms, pg: PixelGeometry, r, hit):
    """g = 1 / (u^t (E + Omega L_z)) of crossings at r on the disk (`scene.disk_ratio`), 0
    off it."""
    rr = jnp.where(hit, r, 2.0 * du.R)  # (a radius where u^t is finite)
    return jnp.where(hit, sc.disk_ratio(pg.e, pg.lz, rr, du.R), 0.0)


def disk_table(scene, cfg, table: SigmaTable) -> SigmaDiskTable:
    """The `SigmaDiskTable` of a disk scene for the sigma table `table` (crossings k = 0 ..
    max_order, `PER_PI` samples per pi by the configuration's dtype): `render`'s and the
    frame's."""
    return build_disk_table(table, scene.disk.max_order + 1, PER_PI[cfg.dtype])


# crossings k = 0, 1, 2: what `radius_rays` reads (phi < 3 pi)
RAY_ORDERS = 3


def radius_rays(observer, d, phi, cfg, table: SigmaTable):
    """(n,) numpy radii, in the configuration's dtype, of the rays of unit rest-space
    directions d (n, 3) from a radial observer after sweeping phi (n,) in [0, 3 pi): the disk
    table of `RAY_ORDERS` crossings beside `table` (float64 nodes), read as a pixel reads its
    crossing k = floor(phi / pi) at phi_0 = phi - k pi (`x_of`, `end_of`, `radius_of`); NaN
    where the ray has ended before phi (`fastpath.radius_at`)."""
    dtab = build_disk_table(table, RAY_ORDERS, PER_PI[cfg.dtype])
    return np.asarray(_radius_program(observer, d, jnp.asarray(phi), table, dtab, cfg))


@ft.partial(jax.jit, static_argnames=("cfg",))
def _radius_program(observer, d, phi, table, dtab, cfg):
    dt = jnp.dtype(cfg.dtype)
    k, e, _ = direction_momenta(observer, d)
    sigma, omega, _ = _sigma_of([c.astype(dt) for c in k])
    status = sigma_status(sigma, e > 0, table, omega)
    sk = sigma_constants(table, dt)
    xn = coordinate_of(sk, sigma, omega)
    # the radius at the given swept angle: no line of nodes (r_hat_z unread) and no disk (the
    # hit flag radius_of returns with r_inner, r_outer is dropped)
    du = table_uniforms(dtab, dt, observer.r, 0.0, 0.0, jnp.inf, table.R)
    p = phi.astype(dt)
    kk = jnp.clip(jnp.floor(p / math.pi), 0, RAY_ORDERS - 1).astype(jnp.int32)
    phi0 = jnp.maximum(p - kk.astype(dt) * math.pi, 0.0)
    w = weight_of(sk, omega)
    pg = PixelGeometry(xn=xn, phi0=phi0, row=status.astype(jnp.int32), nx=xn, ny=xn, e=xn, lz=xn,
                       w=w)  # fmt: skip
    xk = x_of(du, xn, phi0, kk, w)
    r, _ = radius_of(du, pg, xk, end_of(du, pg), kk)
    return r
