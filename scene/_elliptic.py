"""Analytic swept angle of a Schwarzschild null geodesic from incomplete elliptic integrals.

Orbit equation (thesis 4.1): (du/dphi)^2 = P(u) = R u^3 - u^2 + 1/b^2, u = 1/r, b = L/E.
P = R (u - u1)(u - u2)(u - u3). For b > b_c the roots are real, u1 < 0 < u2 < 2/(3R) < u3 <
1/R (u2: periapsis of rays from outside; u3: apoapsis of rays trapped inside the photon
sphere); for b < b_c, u1 < 0 and u2, u3 are complex conjugates. Each leg of the swept angle is
int_y^x du / sqrt(P) = (2/sqrt R) R_F(U12^2, U13^2, U23^2) (Carlson; DLMF 19.29.4 with a unit
fourth factor), with factors signed positive on the leg; for the complex pair the formula
holds by continuation (U12 and U13 are conjugates, R_F is real). docs/physics.md §5.
G = c = 1; lengths in units of R.
"""

import jax.numpy as jnp

from ._carlson import rf_pair
from ._status import Status


def roots(b, R):
    """Roots (u1, u2, u3) of R u^3 - u^2 + 1/b^2 as complex arrays, and a real-roots mask.

    Real case: trigonometric form with cos(th) = 1 - 2 (b_c/b)^2, i.e. th = 2 arcsin(b_c/b),
    which keeps full precision as b -> inf; the two small roots come from Vieta's relations
    (sum 1/R, product -1/(R b^2)) rather than by differencing O(1) numbers. Complex case: the
    real root by the cancellation-free Cardano form, the pair by Vieta."""
    bc = 1.5 * jnp.sqrt(3.0) * R
    w2 = 1.0 / (b * b)
    real = b > bc
    # Real roots.
    th = 2.0 * jnp.arcsin(jnp.minimum(bc / b, 1.0))
    u3_real = (1.0 + 2.0 * jnp.cos(th / 3.0)) / (3.0 * R)
    s_real = (4.0 / (3.0 * R)) * jnp.sin(th / 6.0) ** 2  # = 1/R - u3 = u1 + u2
    # Complex pair: depressed cubic s^3 + p s + q = 0 with u = s + 1/(3R).
    p = -1.0 / (3.0 * R * R)
    q = (w2 - 2.0 / (27.0 * R * R)) / R
    disc = jnp.maximum(q * q / 4.0 + p * p * p / 27.0, 0.0)
    sgn = jnp.where(q >= 0, 1.0, -1.0)
    A = -sgn * jnp.cbrt(jnp.abs(q) / 2.0 + jnp.sqrt(disc))
    A = jnp.where(A == 0, -1e-300, A)
    u1_cplx = A - p / (3.0 * A) + 1.0 / (3.0 * R)
    ur = jnp.where(real, u3_real, u1_cplx)  # the root found directly
    S = jnp.where(real, s_real, 1.0 / R - u1_cplx)  # sum of the other two
    Pr = -w2 / (R * ur)  # product of the other two
    d = S * S - 4.0 * Pr
    sq = jnp.sqrt(jnp.abs(d))
    u2_real = (S + sq) / 2.0  # both terms positive: no cancellation
    u1_real = Pr / u2_real
    u1 = jnp.where(real, u1_real, u1_cplx).astype(jnp.complex128)
    u2 = jnp.where(real, u2_real + 0j, (S + 1j * sq) / 2.0)
    u3 = jnp.where(real, u3_real + 0j, (S - 1j * sq) / 2.0)
    return (u1, u2, u3), real


def _leg(y, x, rts, signs, R):
    """int_y^x du / sqrt(P(u)) for y <= x, factors s_i (u - u_i) taken positive on [y, x]."""
    same = x <= y
    dx = jnp.where(same, 1.0, x - y)
    X = [jnp.sqrt(s * (x - ri) + 0j) for s, ri in zip(signs, rts, strict=True)]
    Y = [jnp.sqrt(s * (y - ri) + 0j) for s, ri in zip(signs, rts, strict=True)]
    U12 = (X[0] * X[1] * Y[2] + Y[0] * Y[1] * X[2]) / dx
    U13 = (X[0] * X[2] * Y[1] + Y[0] * Y[2] * X[1]) / dx
    U23 = (X[1] * X[2] * Y[0] + Y[1] * Y[2] * X[0]) / dx
    # U12, U13 are conjugates (complex pair) or real, U23 is real: rf_pair's real form.
    val = 2.0 * rf_pair(U12 * U12, U13 * U13, U23 * U23) / jnp.sqrt(R)
    return jnp.where(same, 0.0, val)


def swept_angle(u_obs, u_sphere, b, outward, R):
    """Status and total swept orbital angle (windings included) of the backward ray.

    u_obs, u_sphere: 1/r of observer and sphere (u_sphere = 0 for r_sphere = inf); b >= 0:
    impact parameter |L|/|E|; outward: the backward ray starts with dr >= 0. Rays with E <= 0
    inside the horizon (OTHER_UNIVERSE) are the caller's to flag. Returns (status, dphi)."""
    b_safe = jnp.maximum(b, 1e-6 * R)
    (u1, u2, u3), real = roots(b_safe, R)
    u2r, u3r = jnp.real(u2), jnp.real(u3)
    inner = real & (u_obs > 2.0 / (3.0 * R))  # beyond the photon sphere: u >= u3
    outer = real & ~inner
    uo = jnp.where(outer, jnp.minimum(u_obs, u2r), jnp.where(inner, jnp.maximum(u_obs, u3r), u_obs))
    us = u_sphere
    zero = jnp.zeros_like(uo)
    S, H, X = int(Status.SPHERE), int(Status.HOLE), int(Status.ESCAPE)

    # Each case: (status, leg1 = (y, x), leg2 = (y, x)); a leg with y == x adds nothing.
    # Complex roots (b < b_c): no turning point at u > 0.
    c_st = jnp.where(outward, jnp.where(us < uo, S, X), jnp.where(uo < us, S, H))
    c_l1 = (jnp.minimum(us, uo), jnp.maximum(us, uo))
    # Outer region (u <= u2).
    o_st = jnp.where(outward, jnp.where(us < uo, S, X), jnp.where(us <= u2r, S, X))
    o_in_direct = ~outward & (uo < us) & (us <= u2r)
    o_l1 = (
        jnp.where(outward | o_in_direct, jnp.minimum(us, uo), uo),
        jnp.where(outward | o_in_direct, jnp.maximum(us, uo), u2r),
    )
    o_l2 = (jnp.where(~outward & (us < uo), us, zero), jnp.where(~outward & (us < uo), u2r, zero))
    # Inner region (u >= u3).
    i_hit_direct = outward & (us >= u3r) & (us < uo)
    i_hit_turn = outward & (us > uo)
    i_in_hit = ~outward & (uo < us)
    i_st = jnp.where(i_hit_direct | i_hit_turn | i_in_hit, S, H)
    i_l1 = (
        jnp.where(i_hit_direct, us, jnp.where(i_hit_turn, u3r, uo)),
        jnp.where(i_hit_direct, uo, jnp.where(i_hit_turn, uo, jnp.where(i_in_hit, us, uo))),
    )
    i_l2 = (jnp.where(i_hit_turn, u3r, zero), jnp.where(i_hit_turn, us, zero))

    status = jnp.where(outer, o_st, jnp.where(inner, i_st, c_st))
    y1 = jnp.where(outer, o_l1[0], jnp.where(inner, i_l1[0], c_l1[0]))
    x1 = jnp.where(outer, o_l1[1], jnp.where(inner, i_l1[1], c_l1[1]))
    y2 = jnp.where(outer, o_l2[0], jnp.where(inner, i_l2[0], zero))
    x2 = jnp.where(outer, o_l2[1], jnp.where(inner, i_l2[1], zero))

    rts = (u1, u2, u3)
    # Factor signs: outer legs lie in [u1, u2] where (u - u2), (u - u3) < 0; inner legs and
    # the complex case have every factor positive. Both legs in one call (one loop).
    s23 = jnp.where(outer, -1.0, 1.0)
    legs = _leg(jnp.stack([y1, y2]), jnp.stack([x1, x2]), rts, (1.0, s23, s23), R)
    dphi = legs[0] + legs[1]
    # b -> 0 (radial rays): dphi = int b du / sqrt(1 - b^2 u^2 + R b^2 u^3)
    #                           = b |du| (1 + O(b^2 u^2)).
    small = b < 1e-6 * R
    dphi = jnp.where(small, b * jnp.abs(x1 - y1), dphi)
    return status.astype(jnp.int32), dphi
