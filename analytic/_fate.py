"""The fate of a backward ray from the turning-point analysis alone: the one status tree that
the elliptic swept angle (`swept_angle`), the thesis's table (`capture_status`, thesis §4, "the
analysis after (44)") and the observer-frame sigma table (per pixel, from thresholds on
omega: `fastpath`'s `status_of`) all decide statuses with.

Orbit equation (thesis 4.1): (du/dphi)^2 = P(u) = R u^3 - u^2 + 1/b^2, u = 1/r. For b > b_c
("real": three real roots u1 < 0 < u2 < 2/(3R) < u3) a photon cannot cross the potential
barrier between u2 (the periapsis of rays from outside) and u3 (the apoapsis of rays
trapped inside the photon sphere). The observer is in the outer region (u_obs <= 2/(3R),
only u <= u2 reachable) or the inner one (u >= u3). The backward ray starts outward (dr >= 0)
or inward; the sphere is outside the observer (u_sphere < u_obs, "sphere_out") or inside it
(u_obs < u_sphere, "sphere_in"); the two are exclusive, and never both false for a valid
scene (the observer cannot sit on the sphere). docs/physics.md §5.

- b < b_c (no turning point at u > 0): outward reaches a sphere outside (else ESCAPE: it
  leaves past a sphere inside it); inward reaches a sphere inside (else HOLE: it falls
  through r = R, i.e. came out of the white hole).
- outer region: outward as above; inward reaches the sphere when the sphere lies beyond
  the periapsis (u_sphere <= u2), else it turns at u2 and escapes (ESCAPE).
- inner region: a sphere inside is always reached (inward directly, outward after turning
  at u3); outward also reaches a sphere outside within the apoapsis (u_sphere >= u3); every
  other ray ends in the hole (HOLE).

Rays with E <= 0 inside the horizon (OTHER_UNIVERSE) are the caller's to flag.
G = c = 1; lengths in units of R."""

import jax.numpy as jnp

from scene import Status, exact_rounding

from ._roots import local_roots


def fate(outward, real, inner, sphere_out, sphere_in, below_periapsis, beyond_apoapsis):
    """Status codes of the turning-point analysis (module docstring) from its predicates.

    Each caller computes the predicates in its own variables (roots, or thresholds on omega);
    the tree is the same.

    **Arguments:**

    - `outward`: the backward ray starts with dr >= 0.
    - `real`: b > b_c (three real roots).
    - `inner`: real and the observer beyond the photon sphere (the inner region).
    - `sphere_out`: u_sphere < u_obs.
    - `sphere_in`: u_obs < u_sphere.
    - `below_periapsis`: u_sphere <= u2.
    - `beyond_apoapsis`: u_sphere >= u3.

    Boolean arrays that broadcast.

    **Returns:**

    An int32 array of the broadcast shape, `scene.Status` codes (SPHERE, HOLE or ESCAPE).
    """
    S, H, X = int(Status.SPHERE), int(Status.HOLE), int(Status.ESCAPE)
    away = jnp.where(sphere_out, S, X)  # outward, no turning point on the way
    complex_ = jnp.where(outward, away, jnp.where(sphere_in, S, H))
    outer = jnp.where(outward, away, jnp.where(below_periapsis, S, X))
    inner_ = jnp.where(sphere_in | (outward & beyond_apoapsis & sphere_out), S, H)
    st = jnp.where(real, jnp.where(inner, inner_, outer), complex_)
    return st.astype(jnp.int32)


B_MIN = 1e-60  # impact parameters below B_MIN R are radial rays (turning_points, swept_angle)


def turning_points(u_obs, b, R, v2=None, r_obs=None, rounding=None):
    """The orbit's turning points relative to the observer, whether they are real, and the region.

    Radial rays (b < B_MIN R) take the roots of b = B_MIN R (whose 1/b^4 still does not
    overflow in the cubic's Cardano form): they have no turning point at u > 0 either way.

    **Arguments:**

    - `u_obs`: 1/r of the observer; float64 array.
    - `b`: the impact parameter (>= 0); float64 array.
    - `R`: the Schwarzschild radius.
    - `v2`: (du/dphi)^2 at the observer, from the photon's radial momentum where the caller
      has it (the stable form); by default (None) 1/b^2 - u_obs^2 (1 - R u_obs), floored at 0
      (an impact parameter no ray at u_obs can have puts the observer at its turning point).
    - `r_obs`: 1/u_obs when the caller has it exactly: see `local_coefficients` (default None).
    - `rounding`: as `roots` (default None).

    The arrays broadcast.

    **Returns:**

    `(roots, real, inner)`: `roots` the tuple (x1, x2, x3) of complex arrays of the broadcast
    shape, x_i = u_i - u_obs (`local_roots`); `real` bool, b > b_c; `inner` bool, the
    observer is in the inner region (beyond the apoapsis: x3 <= 0).
    """
    rnd = exact_rounding if rounding is None else rounding
    b_safe = jnp.maximum(b, B_MIN * R)
    v2_b = 1.0 / (b_safe * b_safe) - u_obs * u_obs * (1.0 - R * u_obs)
    v2_b = rnd("v2_b", v2_b, 2.5, lambda: 1.0 / (b_safe * b_safe) +
               jnp.abs(u_obs * u_obs * (1.0 - R * u_obs)))  # fmt: skip
    v2_b = jnp.maximum(v2_b, 0.0)
    v2 = v2_b if v2 is None else jnp.where(b < B_MIN * R, v2_b, v2)
    rts, real = local_roots(u_obs, v2, b_safe, R, r_obs, rounding)
    inner = real & (jnp.real(rts[2]) <= 0)
    return rts, real, inner


def capture_status(u_obs, u_sphere, b, outward, R, v2=None, r_obs=None):
    """Status of the backward ray by the turning-point analysis alone, no integration (thesis §4).

    The statuses of `swept_angle`, exactly.

    **Arguments:**

    - `u_obs`: 1/r_obs of the observer; float64 array.
    - `u_sphere`: 1/r of the sky sphere (0 for r_sphere = inf); float64 array.
    - `b`: the impact parameter, >= 0; float64 array.
    - `outward`: bool array, the backward ray starts with dr >= 0.
    - `R`: the Schwarzschild radius.
    - `v2`, `r_obs`: as in `turning_points` (default None).

    The arrays broadcast.

    **Returns:**

    An int32 array of the broadcast shape, `scene.Status` codes.
    """
    rts, real, inner = turning_points(u_obs, b, R, v2, r_obs)
    x_s = u_sphere - u_obs
    x2, x3 = jnp.real(rts[1]), jnp.real(rts[2])
    return fate(outward, real, inner, x_s < 0, x_s > 0, x_s <= x2, x_s >= x3)
