"""The radius along a backward ray as a function of the swept orbital angle: the inverse of
`swept_angle`, in closed form (Jacobi's functions, `analytic._jacobi`) followed by one Newton
step on the exact swept angle (Carlson's R_F, `analytic._elliptic._leg`). docs/physics.md §18.

Orbit equation: (du/dphi)^2 = P(u) = R (u - u1)(u - u2)(u - u3), written around the observer,
x = u - u_obs (the roots x_i of `turning_points`). Each orbit is even about an *anchor* where
the integral int dx / sqrt|Q| starts, and x(psi) is a Jacobi form of psi, the angle from it:

- outer region (b > b_c, the observer outside the photon sphere's barrier, x in [x1, x2]):
  the anchor is the periapsis x2, x = x2 - (x3 - x2) k^2 sn^2/dn^2 (z), k^2 = (x2 - x1)/(x3 - x1);
- inner region (b > b_c, beyond the apoapsis, x >= x3): the anchor is the apoapsis x3,
  x = x3 + (x3 - x2) sn^2/cn^2 (z), the same k;
- complex roots (b < b_c; x1 real, x2 = conj x3): the anchor is the real root x1 < -u_obs
  (off the ray: u1 < 0), x = x1 + A sn^2/(1 + cn)^2 (z), A = |x2 - x1|, k^2 = (A + Re x2 - x1)/(2A)
  (Byrd & Friedman 239.00: cn z = (A - (x - x1))/(A + (x - x1))),

with z = omega psi, omega = sqrt(R (x3 - x1))/2 (real roots) or sqrt(R A) (complex). The
observer sits at psi_obs = Psi(0) (Psi(x): the swept angle from the anchor to x, Carlson) and
the ray moves as psi = psi_obs + sigma phi, sigma = +1 where it moves away from the anchor
(outer: outward; inner and complex: inward). The ray ends where its status is decided (the
sky sphere for SPHERE, the horizon for HOLE and OTHER_UNIVERSE, u = 0 for ESCAPE) at the
signed anchor angle psi_end = +-Psi(x_end): phi_end = sigma (psi_end - psi_obs).

k -> 1 near the critical ray (x2, x3 nearly equal): m1 = k'^2 is formed from the roots'
differences, not as 1 - k^2, and the Jacobi functions take it directly. Where the form is
ill-conditioned (D = 1 + cn near 0, or its terms large against x: `closed_error`) the closed
form loses accuracy; the Newton step x += (|psi| -
Psi(x)) dx/d|psi|, dx/d|psi| = -+sqrt(Q(x)), on the exact swept angle removes it (quadratic:
the closed form's 1e-8 becomes ~eps). G = c = 1; lengths in units of R."""

import math
from typing import NamedTuple

import jax.numpy as jnp

from scene import Status, exact_rounding

from ._elliptic import _leg, nearly_radial
from ._fate import fate, turning_points
from ._jacobi import agm, sncndn
from ._roots import _EPS

OUTER, INNER, COMPLEX = 0, 1, 2  # RayOrbit.form


class RayOrbit(NamedTuple):
    """What `ray_orbit` decides once per ray and `x_at` reads per swept angle.

    **Fields:**

    All arrays of the rays' shape.

    - `status`: int32, `scene.Status` codes.
    - `form`: the Jacobi form, integer: OUTER (0), INNER (1) or COMPLEX (2).
    - `x_a`: its anchor (relative to the observer), float64.
    - `roots`: the roots relative to the observer, a tuple of three complex arrays.
    - `omega`: the Jacobi argument's scale, z = omega psi.
    - `m1`: k'^2.
    - `coef`: the form's coefficient (OUTER (x3 - x2) k^2, INNER x3 - x2, COMPLEX A).
    - `psi_obs`: the observer's anchor angle Psi(0).
    - `sigma`: +-1, psi = psi_obs + sigma phi.
    - `phi_end`: the swept angle where the ray ends.
    - `x_end`: x there.
    - `small`: bool, the nearly radial rays (x = +-phi/b).
    - `b`: the impact parameter.
    - `end_slack`: phi in (phi_end, phi_end + end_slack] counts as the end (`orbit_finish`
      sets it); default None.
    - `psi_hat`: Psi(u_hat - u_obs) where `ray_orbit` is given u_hat; default None.
    """

    status: jnp.ndarray
    form: jnp.ndarray
    x_a: jnp.ndarray
    roots: tuple
    omega: jnp.ndarray
    m1: jnp.ndarray
    coef: jnp.ndarray
    psi_obs: jnp.ndarray
    sigma: jnp.ndarray
    phi_end: jnp.ndarray
    x_end: jnp.ndarray
    small: jnp.ndarray
    b: jnp.ndarray
    end_slack: jnp.ndarray | None = None  # phi in (phi_end, phi_end + end_slack]: the end
    psi_hat: jnp.ndarray | None = None  # Psi(u_hat - u_obs) where `ray_orbit` is given u_hat


def _psi(x, orb_form, x_a, rts, R, rnd, safe, adaptive=False):
    """Psi(x): the swept angle from the anchor to x (>= 0), Carlson's leg with the factors
    taken positive on it (outer: [x, x2], signs (1, -1, -1); else [x_a, x], all positive)."""
    outer = orb_form == OUTER
    lo = jnp.where(outer, jnp.minimum(x, x_a), x_a)
    hi = jnp.where(outer, x_a, jnp.maximum(x, x_a))
    s23 = jnp.where(outer, -1.0, 1.0)
    return _leg(lo, hi, rts, (1.0, s23, s23), R, rnd, safe, adaptive)


class OrbitPlan(NamedTuple):
    """What `orbit_plan` decides per ray without an elliptic integral.

    **Fields:**

    The `RayOrbit` fields up to x_end (`status`, `form`, `x_a`, `roots`, `omega`, `m1`, `coef`,
    `sigma`, `x_end`, `small`, `b`: arrays of the rays' shape), and:

    - `before_turn`: bool, which anchor angles are taken after a turning point.
    - `points`: the points x whose anchor angles `orbit_angles` integrates, stacked on the first
      axis, (P, ...): the observer's 0, the end's x_end and, if asked, u_hat's (P = 2 or 3).
    """

    status: jnp.ndarray
    form: jnp.ndarray
    x_a: jnp.ndarray
    roots: tuple
    omega: jnp.ndarray
    m1: jnp.ndarray
    coef: jnp.ndarray
    sigma: jnp.ndarray
    x_end: jnp.ndarray
    small: jnp.ndarray
    b: jnp.ndarray
    before_turn: jnp.ndarray
    points: jnp.ndarray


def ray_orbit(u_obs, u_sphere, b, outward, R, v2=None, r_obs=None, other=None, rounding=None,
              u_hat=None):  # fmt: skip
    """The `RayOrbit` of each backward ray.

    `orbit_finish(plan, orbit_angles(plan))` of `orbit_plan`: callers that run many rays run
    the three as separate programs (on XLA CPU the elliptic integrals fused with the roots cost
    ~2.5x: docs/performance.md).

    **Arguments:**

    - `u_obs`, `u_sphere`, `b`, `outward`, `R`, `v2`, `r_obs`, `rounding`: as `swept_plan`.
    - `other`: the OTHER_UNIVERSE mask, bool (E <= 0 inside the horizon, the caller's; such a
      ray ends at its first horizon crossing); default None.
    - `u_hat`: a point 1/r of the ray whose anchor angle Psi the caller wants
      (`reference.radius_uncertainty`), in the same R_F loop as the observer's and the end's;
      default None.

    The arrays broadcast.

    **Returns:**

    The `RayOrbit`, fields of the broadcast shape.
    """
    plan = orbit_plan(u_obs, u_sphere, b, outward, R, v2, r_obs, other, rounding, u_hat)
    return orbit_finish(plan, orbit_angles(plan, R, rounding))


def orbit_plan(u_obs, u_sphere, b, outward, R, v2=None, r_obs=None, other=None, rounding=None,
               u_hat=None) -> OrbitPlan:  # fmt: skip
    """The `OrbitPlan` of each backward ray: the roots, the status, the Jacobi form and its
    parameters, the end.

    **Arguments:**

    As `ray_orbit`.

    **Returns:**

    The `OrbitPlan`, fields of the broadcast shape (`points`: (P, ...)).
    """
    rnd = exact_rounding if rounding is None else rounding
    a = jnp.abs
    small = nearly_radial(u_obs, u_sphere, b, R)
    # (the roots of `swept_plan`'s call, argument for argument: in one program with a sky
    # trace, XLA can compute them once; radial rays take b = B_MIN R's inside)
    rts, real, inner = turning_points(u_obs, b, R, v2, r_obs, rounding)
    x1c, x2c, x3c = rts
    x1, x2, x3 = jnp.real(x1c), jnp.real(x2c), jnp.real(x3c)
    xs = rnd("xs", u_sphere - u_obs, 0.5, lambda: a(u_sphere) + a(u_obs))
    sphere_out, sphere_in = xs < 0, xs > 0
    status = fate(outward, real, inner, sphere_out, sphere_in, xs <= x2, xs >= x3)
    if other is not None:
        status = jnp.where(other, Status.OTHER_UNIVERSE, status).astype(jnp.int32)
    form = jnp.where(real, jnp.where(inner, INNER, OUTER), COMPLEX)
    x_a = jnp.where(real, jnp.where(inner, x3, x2), x1)
    # Jacobi parameters. Real roots: k'^2 = (x3 - x2)/(x3 - x1), omega = sqrt(R (x3 - x1))/2.
    d31 = jnp.where(real, x3 - x1, 1.0)
    m1_r = (x3 - x2) / d31
    om_r = 0.5 * jnp.sqrt(R * d31)
    # Complex pair: A = |x2 - x1|; k'^2 = (A - (Re x2 - x1))/(2A) = Im(x2)^2 / (2A (A + Re x2 - x1))
    # (no cancellation as b -> b_c from below, where Im x2 -> 0).
    dre, dim = x2 - x1, jnp.imag(x2c)
    A = jnp.sqrt(dre * dre + dim * dim)
    A_s = jnp.where(A > 0, A, 1.0)
    m1_c = dim * dim / (2.0 * A_s * jnp.where(A + dre > 0, A + dre, 1.0))
    m1 = jnp.clip(jnp.where(real, m1_r, m1_c), 0.0, 1.0)
    omega = jnp.where(real, om_r, jnp.sqrt(R * A_s))
    coef = jnp.where(real, jnp.where(inner, x3 - x2, (x3 - x2) * (1.0 - m1)), A)
    sigma = jnp.where(form == OUTER, jnp.where(outward, 1.0, -1.0), jnp.where(outward, -1.0, 1.0))
    # The end of the ray and the sign of its anchor angle (module docstring).
    x_h = rnd("xh", 1.0 / R - u_obs, 0.5, lambda: 1.0 / R + a(u_obs))
    x_end = jnp.select([status == Status.SPHERE, status == Status.ESCAPE], [xs, -u_obs], x_h)
    before_turn = jnp.select(
        [form == OUTER, form == INNER],
        [
            outward | ((status == Status.SPHERE) & sphere_in),
            ~outward | ((status == Status.SPHERE) & sphere_out) | (status == Status.OTHER_UNIVERSE),
        ],
        True,
    )
    pts = [jnp.zeros_like(x_a), x_end]
    if u_hat is not None:
        pts.append(rnd("xh_r", u_hat - u_obs, 0.5, lambda: a(u_hat) + a(u_obs)))
    return OrbitPlan(status, form, x_a, rts, omega, m1, coef, sigma, x_end, small, b,
                     before_turn, jnp.stack(pts))  # fmt: skip


def orbit_angles(plan: OrbitPlan, R, rounding=None, adaptive=False):
    """The anchor angles Psi of the plan's points (stacked as `OrbitPlan.points`): one R_F loop.

    **Arguments:**

    - `plan`: the `OrbitPlan`.
    - `R`: the Schwarzschild radius.
    - `rounding`: the rounding hook (default None: `scene.exact_rounding`).
    - `adaptive`: if True, R_F stopped at Carlson's criterion (`rf_pair`; without rounding
      hooks). Default False.

    **Returns:**

    Psi, float64 of shape (P, ...) as `plan.points`.
    """
    rnd = exact_rounding if rounding is None else rounding
    safe = rounding is not None
    return _psi(plan.points, plan.form, plan.x_a, plan.roots, R, rnd, safe, adaptive)


def orbit_finish(plan: OrbitPlan, psis) -> RayOrbit:
    """The `RayOrbit` of a plan and its points' anchor angles (`orbit_angles`).

    **Arguments:**

    - `plan`: the `OrbitPlan`.
    - `psis`: the anchor angles of `plan.points`, (P, ...).

    **Returns:**

    The `RayOrbit` (with `end_slack`, and `psi_hat` when the plan has u_hat's point).
    """
    a = jnp.abs
    psi_obs, psi_e = psis[0], psis[1]
    psi_end = jnp.where(plan.before_turn, psi_e, -psi_e)
    phi_end = plan.sigma * (psi_end - psi_obs)
    # the nearly radial rays: dphi = b |du| (`swept_plan`), so x = +-phi/b to the end
    phi_end = jnp.where(plan.small, plan.b * a(plan.x_end), phi_end)
    psi_hat = psis[2] if plan.points.shape[0] > 2 else None
    # The end angle is a difference of two anchor angles, each to a few eps (C_RF's 8 and the
    # leg's sites); the same ray's `swept_angle` sums its legs from the observer instead. A
    # swept angle within 32 eps of the legs' magnitudes beyond phi_end is taken as the end
    # itself (so that `swept_angle`'s dphi gives the sphere, not NaN).
    slack = 32.0 * _EPS * (a(psi_obs) + a(psi_e) + a(phi_end))
    p = plan
    return RayOrbit(p.status, p.form, p.x_a, p.roots, p.omega, p.m1, p.coef, psi_obs, p.sigma,
                    phi_end, p.x_end, p.small, p.b, slack, psi_hat)  # fmt: skip


def x_closed(orb: RayOrbit, phi, error=False):
    """x = u - u_obs at swept angle phi by the Jacobi form alone (no Newton step).

    **Arguments:**

    - `orb`: the `RayOrbit`.
    - `phi`: the swept angle (rad); float64 array broadcasting against the rays' shape.
    - `error`: if True, also return a bound on the closed form's rounding in x
      (`closed_error`). Default False.

    **Returns:**

    `(x, apsi)`: x and the anchor angle |psi| it was evaluated at, float64 arrays of the
    broadcast shape; with `error`, `(x, apsi, err)`.
    """
    psi = orb.psi_obs + orb.sigma * phi
    jac = sncndn(orb.omega * psi, agm(orb.m1), error)
    sn, cn, dn = jac[:3]
    sn2 = sn * sn
    outer = orb.form == OUTER
    inner = orb.form == INNER
    den = jnp.where(outer, dn * dn, jnp.where(inner, cn * cn, (1.0 + cn) ** 2))
    q = sn2 / jnp.where(den > 0, den, jnp.finfo(jnp.float64).tiny)
    x = jnp.where(outer, orb.x_a - orb.coef * q, orb.x_a + orb.coef * q)
    if not error:
        return x, jnp.abs(psi)
    d = jnp.sqrt(den)  # |D|: dn (outer), |cn| (inner), 1 + cn (complex)
    e_sn, e_cn, e_dn = jac[3]
    e_d = jnp.where(outer, e_dn, e_cn)
    return x, jnp.abs(psi), closed_error(orb.coef, orb.x_a, sn, d, e_sn, x, e_d)


def closed_error(coef, x_a, sn, d, delta, x, delta_d=None):
    """A bound on the closed form's rounding in x.

    sn is within delta and D (dn, cn or 1 + cn) within delta_d (`analytic._jacobi.sncndn`'s
    bounds, error=True), so x = x_a -+ coef sn^2 / D^2 moves by at most 2 coef (delta |sn| /
    D^2 + delta_d sn^2 / |D|^3) to first order (inf where D - delta_d <= 0: the first order
    does not hold), plus the rounding of the form itself (3 eps of |x_a| + |x - x_a|). Where D
    is small and its error is not relative to it, this is the eps / |D| loss the Newton step
    removes.

    **Arguments:**

    - `coef`: the form's coefficient (`RayOrbit.coef`).
    - `x_a`: the anchor.
    - `sn`: sn at the point.
    - `d`: |D|: dn (outer), |cn| (inner) or 1 + cn (complex).
    - `delta`: the absolute error bound on sn (and on D, without delta_d).
    - `x`: the closed form's x.
    - `delta_d`: the absolute error bound on D; default None: delta.

    Float64 arrays that broadcast.

    **Returns:**

    The bound, a float64 array of the broadcast shape (inf where d <= delta_d).
    """
    delta_d = delta if delta_d is None else delta_d
    lin = 2.0 * jnp.abs(coef) * (delta * jnp.abs(sn) / (d * d) + delta_d * sn * sn / (d * d * d))
    lin = jnp.where(d > delta_d, lin, jnp.inf)
    return lin + 3.0 * _EPS * (jnp.abs(x_a) + jnp.abs(x - x_a))


def x_at(orb: RayOrbit, phi, R, newton=True):
    """x = u - u_obs of each ray at swept angle phi >= 0.

    The closed form (`x_closed`) and, with newton, one Newton step on the exact swept angle
    (module docstring; `x_refine`). At phi >= phi_end the end x_end; NaN beyond phi_end +
    end_slack (the ray has ended before phi).

    **Arguments:**

    - `orb`: the `RayOrbit`.
    - `phi`: the swept angle (rad), >= 0; float64 array broadcast against the rays' shape.
    - `R`: the Schwarzschild radius.
    - `newton`: whether to take the Newton step (default True).

    **Returns:**

    x, a float64 array of the broadcast shape.
    """
    x, apsi = x_closed(orb, phi)
    return x_refine(orb, phi, x, apsi, R, newton)


def x_clamp(orb: RayOrbit, x):
    """x clamped to the orbit's side of its anchor (rounding can step past a turning point).

    **Arguments:**

    - `orb`: the `RayOrbit`.
    - `x`: float64 array broadcasting against the rays' shape.

    **Returns:**

    The clamped x, of the broadcast shape.
    """
    return jnp.where(orb.form == OUTER, jnp.minimum(x, orb.x_a), jnp.maximum(x, orb.x_a))


def x_newton(orb: RayOrbit, x, apsi, R, adaptive=False):
    """One Newton step on the exact swept angle from the clamped closed form x at anchor angle
    apsi: x + (|psi| - Psi(x)) dx/d|psi|, clamped again (module docstring).

    **Arguments:**

    - `orb`: the `RayOrbit`.
    - `x`: the clamped closed form's x; float64 array whose shape the rays' fields broadcast to.
    - `apsi`: the anchor angle |psi| (`x_closed`), of x's shape.
    - `R`: the Schwarzschild radius.
    - `adaptive`: if True, Psi's R_F stopped at Carlson's criterion (`rf_pair`). Default False.

    **Returns:**

    The refined x, of x's shape.
    """
    form = jnp.broadcast_to(orb.form, jnp.shape(x))
    x_a = jnp.broadcast_to(orb.x_a, jnp.shape(x))
    rts = tuple(jnp.broadcast_to(r, jnp.shape(x)) for r in orb.roots)
    psi_x = _psi(x, form, x_a, rts, R, exact_rounding, False, adaptive)
    return x_clamp(orb, x + (apsi - psi_x) * slope(orb, x, R))


def x_ends(orb: RayOrbit, phi, x):
    """x with the nearly radial rays' form, the end x_end at phi >= phi_end and NaN beyond
    phi_end + end_slack.

    **Arguments:**

    - `orb`: the `RayOrbit` (with `end_slack`, as `orbit_finish` makes it).
    - `phi`: the swept angle (rad); float64 array.
    - `x`: x at phi; float64 array.

    Both broadcast against the rays' shape.

    **Returns:**

    x, of the broadcast shape.
    """
    x = jnp.where(orb.small, jnp.where(orb.sigma > 0, 1.0, -1.0) * phi / orb.b, x)
    x = jnp.where(phi >= orb.phi_end, orb.x_end, x)
    return jnp.where(phi > orb.phi_end + orb.end_slack, jnp.nan, x)


def x_refine(orb: RayOrbit, phi, x, apsi, R, newton=True):
    """`x_at` from the closed form's x and |psi| (`x_closed`).

    The clamp to the orbit's side of the anchor, the Newton step (with newton), the nearly
    radial rays, the end and NaN beyond it (`x_clamp`, `x_newton`, `x_ends`).

    **Arguments:**

    - `orb`: the `RayOrbit`.
    - `phi`: the swept angle (rad); float64 array broadcast against the rays' shape.
    - `x`, `apsi`: the closed form's x and |psi| at phi (`x_closed`), of the broadcast shape.
    - `R`: the Schwarzschild radius.
    - `newton`: whether to take the Newton step (default True).

    **Returns:**

    x, a float64 array of the broadcast shape.
    """
    x = x_clamp(orb, x)
    if newton:
        x = x_newton(orb, x, apsi, R)
    return x_ends(orb, phi, x)


def q_at(orb: RayOrbit, x, R):
    """Q(x) = (du/dphi)^2 = R prod (x - x_i) (real), >= 0 on the ray."""
    x1, x2, x3 = orb.roots
    return jnp.real(R * (x - x1) * (x - x2) * (x - x3))


def slope(orb: RayOrbit, x, R):
    """dx/d|psi| on the orbit at x: -sqrt(Q) (outer: u falls away from the periapsis), else
    +sqrt(Q)."""
    s = jnp.sqrt(jnp.maximum(q_at(orb, x, R), 0.0))
    return jnp.where(orb.form == OUTER, -s, s)


def line_of_nodes(r_hat_z, t_hat_z, tol=0.0, atan2=jnp.arctan2):
    """Where a backward ray's orbit plane meets z = 0: its direction after sweeping phi,
    cos(phi) r_hat + sin(phi) t_hat, is in the plane at phi_k = phi_0 + k pi (docs/physics.md
    §19; both renderers' one rule).

    **Arguments:**

    - `r_hat_z`: the z component of the observer's unit position; float array.
    - `t_hat_z`: the z component of the ray's unit tangent in its orbit plane; float array.
    - `tol`: |t_hat_z| <= tol counts as 0 (default 0: the reference's tangent is exactly 0
      there); the fast path passes the rounding of its momenta (docs/physics.md §20), so that
      its in-plane rays are the reference's and not crossings at pi by rounding.
    - `atan2`: the arctan2 to use (default `jnp.arctan2`; the fast path's float32 pipelines
      pass their polynomial).

    **Returns:**

    `(phi_0, in_plane)`: phi_0 = atan2(-r_hat_z, t_hat_z) mod pi in [0, pi) (pi for an
    observer in the plane, which is not a crossing of its own), and whether the orbit plane
    is the plane itself (r_hat_z = t_hat_z = 0: no crossing is counted), broadcast arrays.
    """
    phi0 = jnp.mod(atan2(-r_hat_z, t_hat_z), math.pi)
    return jnp.where(r_hat_z == 0, math.pi, phi0), (r_hat_z == 0) & (jnp.abs(t_hat_z) <= tol)
