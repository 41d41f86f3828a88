"""The orbit of one backward ray from its photon, and its radius at a swept angle (issue 31):
the per-ray JAX pieces that `reference.radius_at` and the disk's crossings (`reference._disk`)
share. docs/physics.md §18. G = c = 1; lengths in units of R."""

import functools as ft

import jax
import jax.numpy as jnp

from analytic import OrbitPlan, RayOrbit, orbit_angles, orbit_finish, orbit_plan, x_at, x_closed

from ._initial import Photon
from ._trace import elliptic_inputs


def photon_plan(ph: Photon, r_obs, r_sphere, R) -> OrbitPlan:
    """The `OrbitPlan` of one backward ray from its photon (the inputs of the elliptic swept
    angle, `reference._trace.elliptic_inputs`: v2 from the radial momentum), with the
    OTHER_UNIVERSE rays (E <= 0 inside the horizon) flagged."""
    u0, u_s, b_e, v2 = elliptic_inputs(ph, r_obs, ph.impact, r_sphere, R)
    other = (r_obs < R) & (ph.energy <= 0)
    return orbit_plan(u0, u_s, b_e, ph.outward, R, v2, r_obs, other)


def photon_orbit(ph: Photon, r_obs, r_sphere, R) -> RayOrbit:
    """The `RayOrbit` of one backward ray from its photon (`photon_plan`, its anchor angles and
    `analytic.orbit_finish` in one program)."""
    plan = photon_plan(ph, r_obs, r_sphere, R)
    return orbit_finish(plan, orbit_angles(plan, R))


def radius_of(x, r_obs, phi):
    """The radius at swept angle phi of a ray whose x = u - u_obs there is x (`analytic.x_at`):
    r_obs at phi = 0, inf where the ray has reached u = 0 (ESCAPE's end), NaN where x is."""
    u0 = 1.0 / r_obs
    x = jnp.where(phi == 0, 0.0, x)
    u = u0 + x
    r = jnp.where(u > 0, 1.0 / jnp.where(u > 0, u, 1.0), jnp.inf)
    r = jnp.where(phi == 0, r_obs, r)
    return jnp.where(jnp.isnan(x), jnp.nan, r)


def radius_on(orb: RayOrbit, r_obs, phi, R):
    """The radius of the ray of `orb` at swept angle phi (>= 0): r_obs at phi = 0, inf where
    the ray has reached u = 0 (ESCAPE's end), NaN beyond the ray's end (phi > phi_end). A
    radial ray (b = 0) sweeps no angle: r_obs at phi = 0, NaN beyond."""
    return radius_of(x_at(orb, phi, R), r_obs, phi)


# Batches of rays run the orbit as separate programs: the plan (the caller's, vmapped over its
# photons, ending with `rays_last`), `batch_angles` (the anchor angles: one R_F loop),
# `batch_closed` (the orbit and the closed form at each swept angle) and the caller's Newton
# step (`analytic.x_refine`). The last three act on arrays with the rays on the last axis
# (the points and swept angles of a ray along the first): on XLA CPU this runs the R_F
# loops ~2x faster than vmap's rays-first layout, and the elliptic integrals fused into one
# program with the roots cost ~2.5x as much as apart (docs/performance.md). Every step is
# elementwise over the rays: `reference.radius_at` gives the same numbers either way, bit
# for bit (tests/test_radius.py).


def rays_last(plan: OrbitPlan, phis):
    """A vmapped plan (points (n, P)) and its swept angles (n, ...) with the rays moved to the
    last axis: points (P, n), phis (..., n)."""
    return plan._replace(points=plan.points.T), jnp.moveaxis(phis, 0, -1)


@ft.partial(jax.jit, static_argnames=("adaptive",))
def batch_angles(plan: OrbitPlan, R, adaptive=False):
    """The anchor angles (P, n) of a batch of plans, rays last (`analytic.orbit_angles`;
    adaptive: R_F stopped at Carlson's criterion)."""
    return orbit_angles(plan, R, adaptive=adaptive)


@ft.partial(jax.jit, static_argnames=("error",))
def batch_closed(plan: OrbitPlan, psis, phis, error=False):
    """(RayOrbit, x, |psi|) of a batch of plans with their anchor angles, at swept angles phis
    (..., n), rays last: `analytic.orbit_finish` and `analytic.x_closed` (with error, also
    its rounding estimate)."""
    orb = orbit_finish(plan, psis)
    return (orb, *x_closed(orb, phis, error))
