"""The orbit of one backward ray from its photon, and its radius at a swept angle (issue 31):
the per-ray JAX pieces that `reference.radius_at` and the disk's crossings (`reference._disk`)
share. docs/physics.md §18. G = c = 1; lengths in units of R."""

import jax.numpy as jnp

from analytic import RayOrbit, ray_orbit, x_at

from ._initial import Photon
from ._trace import elliptic_inputs


def photon_orbit(ph: Photon, r_obs, r_sphere, R) -> RayOrbit:
    """The `RayOrbit` of one backward ray from its photon (the inputs of the elliptic swept
    angle, `reference._trace.elliptic_inputs`: v2 from the radial momentum), with the
    OTHER_UNIVERSE rays (E <= 0 inside the horizon) flagged."""
    u0, u_s, b_e, v2 = elliptic_inputs(ph, r_obs, ph.impact, r_sphere, R)
    other = (r_obs < R) & (ph.energy <= 0)
    return ray_orbit(u0, u_s, b_e, ph.outward, R, v2, r_obs, other)


def radius_on(orb: RayOrbit, r_obs, phi, R):
    """The radius of the ray of `orb` at swept angle phi (>= 0): r_obs at phi = 0, inf where
    the ray has reached u = 0 (ESCAPE's end), NaN beyond the ray's end (phi > phi_end). A
    radial ray (b = 0) sweeps no angle: r_obs at phi = 0, NaN beyond."""
    u0 = 1.0 / r_obs
    x = x_at(orb, phi, R)
    x = jnp.where(phi == 0, 0.0, x)
    u = u0 + x
    r = jnp.where(u > 0, 1.0 / jnp.where(u > 0, u, 1.0), jnp.inf)
    r = jnp.where(phi == 0, r_obs, r)
    return jnp.where(jnp.isnan(x), jnp.nan, r)
