"""Roots of the orbit equation's cubic, P(u) = R u^3 - u^2 + 1/b^2 = R (u - u1)(u - u2)(u - u3)
(thesis 4.1 with u' = 0: the turning points). For b > b_c = (3 sqrt 3 / 2) R the roots are
real, u1 < 0 < u2 < 2/(3R) < u3 < 1/R; for b < b_c, u1 < 0 and u2, u3 are complex conjugates.
G = c = 1; lengths in units of R."""

import jax.numpy as jnp

from scene import critical_impact, exact_rounding

_EPS = 2.220446049250313e-16  # float64's machine epsilon
_POLISH_LIMIT = 8.0 * _EPS  # `_polished`'s step limit, relative to |u_root| + u0


def _sqrt0(z, safe=True):
    """sqrt(z) (z >= 0, or complex); safe: with a zero derivative at z == 0 (not inf, which
    times the zero derivative of a branch not taken, or of a leg's end that moves with its
    root, is NaN in `reference.uncertainty`'s autodiff), the same value. Only the
    differentiated path (a rounding hook given) asks for it: its selects cost XLA's CPU fusion
    more than their arithmetic."""
    if not safe:
        return jnp.sqrt(z)
    zero = z == 0
    return jnp.where(zero, jnp.zeros_like(z), jnp.sqrt(jnp.where(zero, jnp.ones_like(z), z)))


def roots(b, R, rounding=None):
    """Roots (u1, u2, u3) of R u^3 - u^2 + 1/b^2 as complex arrays, and a real-roots mask.

    Real case: trigonometric form with cos(th) = 1 - 2 (b_c/b)^2, i.e. th = 2 arcsin(b_c/b),
    which keeps full precision as b -> inf; the two small roots come from Vieta's relations
    (sum 1/R, product -1/(R b^2)) rather than by differencing O(1) numbers. Complex case: the
    real root by the cancellation-free Cardano form, the pair by Vieta.

    **Arguments:**

    - `b`: the impact parameter, > 0; float64 array of any shape.
    - `R`: the Schwarzschild radius.
    - `rounding`: the hook at each rounding site (default None: `scene.exact_rounding`; c in
      eps: a correctly rounded operation 1/2, XLA's arcsin, cos, sin and cbrt 1 ulp, i.e. up
      to 1).

    **Returns:**

    `((u1, u2, u3), real)`: three complex128 arrays of b's shape (real case u1 < 0 < u2 < u3;
    complex case u1 real and u2, u3 conjugates), and `real`, bool of b's shape, b > b_c.
    """
    rnd = exact_rounding if rounding is None else rounding
    a = jnp.abs
    bc = critical_impact(R)
    w2 = rnd("w2", 1.0 / (b * b), 1.0, lambda: 1.0 / (b * b))
    real = b > bc
    # Real roots.
    # (the complex case's th is unused: 1/2 keeps arcsin's derivative finite there)
    ratio = rnd("bc_b", jnp.where(real, bc / b, 0.5), 2.0, lambda: jnp.where(real, bc / b, 0.0))
    th = rnd("th", 2.0 * jnp.arcsin(ratio), 1.0, lambda: 2.0 * jnp.arcsin(ratio))
    u3_real = (1.0 + 2.0 * jnp.cos(th / 3.0)) / (3.0 * R)
    u3_real = rnd("u3", u3_real, 3.0, lambda: a(u3_real))  # th/3, cos, 1 + 2 cos, / 3R
    s_real = (4.0 / (3.0 * R)) * jnp.sin(th / 6.0) ** 2  # = 1/R - u3 = u1 + u2
    s_real = rnd("s12", s_real, 3.5, lambda: a(s_real))  # th/6, sin, square, constant, product
    # Complex pair: depressed cubic s^3 + p s + q = 0 with u = s + 1/(3R).
    p = -1.0 / (3.0 * R * R)
    q = rnd("q", (w2 - 2.0 / (27.0 * R * R)) / R, 1.5, lambda: (w2 + 2.0 / (27.0 * R * R)) / a(R))
    disc = q * q / 4.0 + p * p * p / 27.0
    disc = jnp.maximum(rnd("disc", disc, 2.0, lambda: q * q / 4.0 + a(p * p * p) / 27.0), 0.0)
    sgn = jnp.where(q >= 0, 1.0, -1.0)
    A = -sgn * jnp.cbrt(jnp.abs(q) / 2.0 + _sqrt0(disc, rounding is not None))
    A = rnd("A", A, 2.0, lambda: a(A))  # the root, the sum of non-negative terms, cbrt
    A = jnp.where(A == 0, -1e-300, A)
    u1_cplx = A - p / (3.0 * A) + 1.0 / (3.0 * R)
    u1_cplx = rnd("u1c", u1_cplx, 2.0, lambda: a(A) + a(p / (3.0 * A)) + a(1.0 / (3.0 * R)))
    ur = jnp.where(real, u3_real, u1_cplx)  # the root found directly
    S_c = rnd("S", 1.0 / R - u1_cplx, 1.0, lambda: a(1.0 / R) + a(u1_cplx))
    S = jnp.where(real, s_real, S_c)  # sum of the other two
    Pr = rnd("Pr", -w2 / (R * ur), 1.0, lambda: a(w2 / (R * ur)))  # product of the other two
    d = rnd("d_pair", S * S - 4.0 * Pr, 1.5, lambda: S * S + 4.0 * a(Pr))
    sq = _sqrt0(jnp.abs(d), rounding is not None)
    sq = rnd("sq", sq, 0.5, lambda: sq)
    u2_real = rnd("u2", (S + sq) / 2.0, 0.5, lambda: (a(S) + sq) / 2.0)  # both terms >= 0
    # b so large that 1/b^2 underflows (b = 1e300 stands for E = 0): u1 = u2 = 0, not 0/0
    u1_real = Pr / jnp.where(u2_real != 0, u2_real, 1.0)
    u1_real = rnd("u1", u1_real, 0.5, lambda: a(u1_real))
    u1 = jnp.where(real, u1_real, u1_cplx).astype(jnp.complex128)
    u2 = jnp.where(real, u2_real + 0j, (S + 1j * sq) / 2.0)
    u3 = jnp.where(real, u3_real + 0j, (S - 1j * sq) / 2.0)
    return (u1, u2, u3), real


def local_coefficients(u0, v2, R, r_obs=None, rounding=None):
    """Q(x) = P(u0 + x) = v2 + c1 x + c2 x^2 + R x^3, the cubic around the observer: returns
    (c1, c2). v2 = P(u0) = (du/dphi)^2 at the observer, c1 = P'(u0) = u0 (3 R u0 - 2) (zero at
    the photon sphere), c2 = P''(u0)/2 = 3 R u0 - 1; every coefficient is an O(1) expression of
    u0 and v2, with no 1/b^2 - u0^2 (1 - R u0) to cancel. Given r_obs (u0 = 1/r_obs), c1 is
    formed as -2 u0^2 (r_obs - 1.5 R), exact in its difference (Sterbenz), so that it vanishes
    at r_obs = 1.5 R itself rather than at fl(1/1.5) (where u0 (3 R u0 - 2) = -7e-17 when XLA
    fuses the multiply-add, enough to decide the fate of a ray within 1e-16 of the circular
    orbit). rounding: as `roots`."""
    rnd = exact_rounding if rounding is None else rounding
    a = jnp.abs
    if r_obs is None:
        c1 = rnd("c1", u0 * (3.0 * R * u0 - 2.0), 2.0, lambda: a(u0) * (a(3.0 * R * u0) + 2.0))
    else:
        c1 = rnd("c1", -2.0 * u0 * u0 * (r_obs - 1.5 * R), 2.0,
                 lambda: a(2.0 * u0 * u0 * (r_obs - 1.5 * R)))  # fmt: skip
    c2 = rnd("c2", 3.0 * R * u0 - 1.0, 1.5, lambda: a(3.0 * R * u0) + 1.0)
    return c1, c2


def _polished(name, u_root, u0, v2, c1, c2, R, rnd):
    """x = u_root - u0 for a real root u_root of `roots`, refined by two Newton steps on the
    local cubic Q, each step limited to 8 eps (|u_root| + u0), the difference's own error
    (with `roots`' few eps on u_root): near the observer, where u_root - u0 cancels, that is
    the correction it needs; far from it (u0 = 1000, x = -1003: Q's terms ~1e9, Q' ~ 40) an
    unlimited step would be noise, eps sum|terms| / |Q'| = 5e-9, which broke the root's
    consistency with the pair (dphi off by 2.5e-10, 470x its conditioning). (A select between
    the polished and the plain root costs +13% on the whole swept angle in XLA's CPU fusion;
    the clamp, nothing.) Rounding site: the result, to the smaller of the Horner noise
    (3 multiply-adds, gamma_6 = 3 eps on the terms, over Q') and the limit plus the
    difference's eps/2."""
    a = jnp.abs
    x = u_root - u0
    lim = _POLISH_LIMIT * (a(u_root) + a(u0))
    for _ in range(2):
        q = v2 + x * (c1 + x * (c2 + R * x))
        dq = c1 + x * (2.0 * c2 + 3.0 * R * x)
        x = x - jnp.clip(q / jnp.where(dq != 0, dq, 1.0), -lim, lim)

    def noise():
        terms = a(v2) + a(x * c1) + a(x * x * c2) + a(R * x * x * x)
        dq = c1 + x * (2.0 * c2 + 3.0 * R * x)
        horner = 3.0 * terms / a(jnp.where(dq != 0, dq, 1.0))
        return jnp.minimum(horner, (2.0 * _POLISH_LIMIT / _EPS + 0.5) * (a(u_root) + a(u0)))

    return rnd(f"{name}_polished", x, 1.0, noise)


def local_roots(u0, v2, b, R, r_obs=None, rounding=None):
    """Roots x_i = u_i - u0 of Q(x) = v2 + c1 x + c2 x^2 + R x^3 (`local_coefficients`), the
    orbit's turning points relative to the observer, as complex arrays (x1, x2, x3), and a
    real-roots mask; the observer always lies where Q >= 0 (Q(0) = v2).

    Two of the roots can nearly coincide: u2 and u3 near 2/(3R) as b -> b_c, u1 and u2 near 0
    as b -> inf. The third, isolated root x_f comes from `roots(b)` (its absolute error ~eps/R
    is small against its distance from the pair), polished by Newton's method on Q where
    that pays (`_polished`: near the observer). The pair
    is taken where it is well conditioned (docs/physics.md §12): when the observer is near it,
    |mid - u0| < |mid|/2 (mid its midpoint: at the photon sphere, say, looking nearly along the
    circular orbit), from
    Vieta's relations with the local coefficients, product x_a x_b = -v2/(R x_f) and sum
    x_a + x_b = (c1 x_f + v2)/(R x_f^2), the larger by the sign-matched formula and the smaller
    by the product, so that their separation (~v0 there) has full relative accuracy, being
    set by v2, which the caller takes from the photon's radial momentum; otherwise from
    `roots(b)` itself, whose pair is accurate about u = 0 (the pair near 0 as b -> inf, seen
    from an observer inside the horizon, would cancel in the local form instead); the local
    form also where the observer is near one real member (at its turning point, v2 -> 0,
    which needs x to full relative accuracy: the leg to it goes as sqrt(x)).
    b: the impact parameter (for `roots`; floored by the caller); r_obs: as in
    `local_coefficients`; rounding: as `roots`."""
    rnd = exact_rounding if rounding is None else rounding
    a = jnp.abs
    c1, c2 = local_coefficients(u0, v2, R, r_obs, rounding)
    (u1, u2, u3), real_g = roots(b, R, rounding)
    u1r, u2r, u3r = jnp.real(u1), jnp.real(u2), jnp.real(u3)
    iso3 = real_g & ((u2r - u1r) < (u3r - u2r))  # the near pair is (u1, u2), else (u2, u3)
    xf = _polished("xf", jnp.where(iso3, u3r, u1r), u0, v2, c1, c2, R, rnd)
    mid = jnp.where(iso3, 0.5 * (u1r + u2r), u2r)  # the pair's midpoint (complex: its real part)
    # The observer near the pair, or near one real member of it (at its turning point, v2 ->
    # 0: the local form's product -v2/(R x_f) then gives that root to full relative accuracy,
    # where u - u0 from `roots` would be eps u0 off and the leg to it, ~sqrt(x), 3e-8 rad).
    pa, pb = jnp.where(iso3, u1r, u2r), jnp.where(iso3, u2r, u3r)
    at_member = real_g & (jnp.minimum(jnp.abs(pa - u0), jnp.abs(pb - u0)) < 0.25 * (pb - pa))
    local = (jnp.abs(mid - u0) < 0.5 * jnp.abs(mid)) | at_member
    # The pair from the local coefficients.
    xf_s = jnp.where(xf == 0, -1e-300, xf)
    p = rnd("p_loc", -v2 / (R * xf_s), 1.0, lambda: a(v2 / (R * xf_s)))
    s = (c1 * xf_s + v2) / (R * xf_s * xf_s)
    s = rnd("s_loc", s, 2.5, lambda: (a(c1 * xf_s) + a(v2)) / a(R * xf_s * xf_s))
    disc = rnd("disc_loc", s * s - 4.0 * p, 1.5, lambda: s * s + 4.0 * a(p))
    disc = jnp.where(iso3, jnp.maximum(disc, 0.0), disc)  # u1, u2 are real with u3
    sq = _sqrt0(jnp.abs(disc), rounding is not None)
    sq = rnd("sq_loc", sq, 0.5, lambda: sq)
    big = 0.5 * (s + jnp.where(s >= 0, sq, -sq))  # no cancellation
    big = rnd("big", big, 0.5, lambda: a(big))
    small = jnp.where(big != 0, p / jnp.where(big != 0, big, 1.0), 0.0)
    small = rnd("small", small, 0.5, lambda: a(small))
    lo_l, hi_l = jnp.minimum(big, small), jnp.maximum(big, small)
    real_l = iso3 | (disc > 0)
    # Which test decides `real` below, as a site that rounds nothing (c = 0): 1 where disc_loc
    # does, 0 where b > b_c (`roots`) or the isolated-root case does; read by
    # `reference.uncertainty` to tell whether the fate itself is certain.
    rnd("fate_by_disc_loc", jnp.where(local & ~iso3, 1.0, 0.0), 0.0, lambda: 0.0)
    # The pair from roots(b), shifted.
    ua, ub = jnp.where(iso3, u1, u2), jnp.where(iso3, u2, u3)
    if rounding is not None:  # the complex pair's shift (below) rounds the real parts
        ua = ua + rnd("shift_a", jnp.zeros_like(u0), 0.5, lambda: a(jnp.real(ua)) + a(u0))
        ub = ub + rnd("shift_b", jnp.zeros_like(u0), 0.5, lambda: a(jnp.real(ub)) + a(u0))
    real = jnp.where(local, real_l, real_g)
    xa = jnp.where(local, jnp.where(real_l, lo_l + 0j, 0.5 * s + 0.5j * sq), ua - u0)
    xb = jnp.where(local, jnp.where(real_l, hi_l + 0j, 0.5 * s - 0.5j * sq), ub - u0)
    xf_c = xf + 0j
    x1 = jnp.where(iso3, xa, xf_c)
    x2 = jnp.where(iso3, xb, xa)
    x3 = jnp.where(iso3, xf_c, xb)
    return (x1, x2, x3), real
