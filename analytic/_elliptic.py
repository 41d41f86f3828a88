"""The swept orbital angle of a Schwarzschild null geodesic from incomplete elliptic integrals.

Orbit equation (thesis 4.1): (du/dphi)^2 = P(u) = R u^3 - u^2 + 1/b^2, u = 1/r, b = L/E.
P = R (u - u1)(u - u2)(u - u3). For b > b_c the roots are real, u1 < 0 < u2 < 2/(3R) < u3 <
1/R (u2: periapsis of rays from outside; u3: apoapsis of rays trapped inside the photon
sphere); for b < b_c, u1 < 0 and u2, u3 are complex conjugates. Each leg of the swept angle is
int_y^x du / sqrt(P) = (2/sqrt R) R_F(U12^2, U13^2, U23^2) (Carlson; DLMF 19.29.4 with a unit
fourth factor), with factors signed positive on the leg; for the complex pair the formula
holds by continuation (U12 and U13 are conjugates, R_F is real). docs/physics.md §5.
G = c = 1; lengths in units of R.
"""

from typing import NamedTuple

import jax.numpy as jnp

from scene import critical_impact, exact_rounding

from ._carlson import rf_pair
from ._fate import B_MIN, fate, turning_points
from ._roots import _EPS, _sqrt0

C_RF = 8.0  # R_F's own relative rounding, in eps (`_leg`)


def _leg(y, x, rts, signs, R, rnd, safe, adaptive=False):
    """int_y^x du / sqrt(P(u)) for y <= x, factors s_i (u - u_i) taken positive on [y, x].
    Rounding sites (c in eps): the differences x - u_i (1/2 on the real parts), their complex
    square roots (1.5), the U's (two complex triple products, a sum and a quotient: 5), their
    squares (1.5), R_F (C_RF: Carlson's duplication is stable, each step's rounding damped by
    the next's averaging; 30 steps and the series, taken as 8) and the quotient by sqrt R (1).
    safe (the differentiated path): square roots with a zero derivative at 0 and empty legs
    fed R_F(1, 1, 1), so that the derivatives of what is not used stay finite. adaptive:
    R_F's duplication stops at Carlson's criterion (`rf_pair`; never with safe)."""
    a = jnp.abs
    same = x <= y
    dx = rnd("dx", jnp.where(same, 1.0, x - y), 0.5, lambda: a(x) + a(y))
    X, Y = [], []
    for i, (s, ri) in enumerate(zip(signs, rts, strict=True)):
        for end, out, tag in ((x, X, "x"), (y, Y, "y")):
            diff = rnd(f"diff{i}{tag}", s * (end - ri) + 0j, 0.5,
                       lambda end=end, ri=ri: a(end) + a(jnp.real(ri)))  # fmt: skip
            f = _sqrt0(diff, safe)  # 0 where a leg ends at a turning point
            out.append(rnd(f"fac{i}{tag}", f, 1.5, lambda f=f: a(f)))
    U = []
    for k, (i, j, m) in enumerate(((0, 1, 2), (0, 2, 1), (1, 2, 0))):
        num = X[i] * X[j] * Y[m] + Y[i] * Y[j] * X[m]

        def mag(i=i, j=j, m=m):
            return (a(X[i] * X[j] * Y[m]) + a(Y[i] * Y[j] * X[m])) / a(dx)

        Uk = rnd(f"U{k}", num / dx, 5.0, mag)
        Uk = rnd(f"U{k}sq", Uk * Uk, 1.5, lambda Uk=Uk: a(Uk * Uk))
        U.append(jnp.where(same, 1.0, Uk) if safe else Uk)
    # U12, U13 are conjugates (complex pair) or real, U23 is real: rf_pair's real form.
    val = rf_pair(U[0], U[1], U[2], adaptive and not safe)
    val = rnd("rf", val, C_RF, lambda: a(val))
    val = 2.0 * val / jnp.sqrt(R)
    val = rnd("leg", val, 1.0, lambda: a(val))
    return jnp.where(same, 0.0, val)


def orbit_leg(y, x, roots, signs, R):
    """The leg int_y^x du / sqrt|P(u)| for y <= x: `_leg` without rounding hooks.

    For callers that integrate their own legs (`reference.total_swept`).

    **Arguments:**

    - `y`, `x`: the leg's ends (y <= x), float64 arrays in the variable of the roots (u, or
      x = u - u_obs with roots relative to the observer).
    - `roots`: the roots of P, a tuple of three complex arrays.
    - `signs`: the factors' signs s_i, a tuple of three (+-1, floats or arrays), such that
      s_i (u - u_i) is positive on [y, x].
    - `R`: the Schwarzschild radius.

    All arrays broadcast.

    **Returns:**

    The leg's swept angle (rad), a float64 array of the broadcast shape; 0 where x <= y.
    """
    return _leg(y, x, roots, signs, R, exact_rounding, False)


class SweptPlan(NamedTuple):
    """What `swept_plan` decides for a batch of rays and `swept_legs` integrates.

    **Fields:**

    - `status`: int32 array of the rays' shape, `scene.Status` codes.
    - `ys`, `xs`: the two legs' ends (y, x), each (2, ...) float64, relative to the observer
      (x = u - u_obs); a leg with y == x adds nothing.
    - `roots`: the turning points relative to the observer, a tuple of three complex arrays of
      the rays' shape (`turning_points`).
    - `s23`: the sign of the (x - x2), (x - x3) factors (-1 in the outer region, else +1),
      float64 of the rays' shape.
    - `small`: the nearly radial rays' mask, bool (their swept angle is b |dx|).
    - `b`: the impact parameter, as given.
    """

    status: jnp.ndarray
    ys: jnp.ndarray
    xs: jnp.ndarray
    roots: tuple
    s23: jnp.ndarray
    small: jnp.ndarray
    b: jnp.ndarray


def nearly_radial(u_obs, u_sphere, b, R):
    """The rays whose swept angle is b |du| to within eps/2 (`swept_plan`'s comment): b below
    B_MIN R, or below b_c/2 with b^2 u_m^2 (1 + R u_m) < eps, u_m the leg's largest u."""
    u_m = jnp.maximum(u_obs, u_sphere)
    return (b < B_MIN * R) | (
        (b < 0.5 * critical_impact(R)) & (b * b * u_m * u_m * (1.0 + R * u_m) < _EPS)
    )


def swept_angle(u_obs, u_sphere, b, outward, R, v2=None, r_obs=None, rounding=None):
    """Status and total swept orbital angle (windings included) of the backward ray.

    `swept_legs(swept_plan(...))` in one program.

    **Arguments:**

    As `swept_plan`:

    - `u_obs`, `u_sphere`: 1/r of the observer and of the sky sphere (0 for r_sphere = inf).
    - `b`: the impact parameter |L|/|E| >= 0.
    - `outward`: bool, the backward ray starts with dr >= 0.
    - `R`: the Schwarzschild radius.
    - `v2`: (du/dphi)^2 at the observer, from the photon's radial momentum (default None:
      from b).
    - `r_obs`: 1/u_obs as the caller has it exactly (default None).
    - `rounding`: the rounding hook (default None: `scene.exact_rounding`).

    The arrays broadcast (float64, except `outward`).

    **Returns:**

    `(status, dphi)`: `status` int32 array of the broadcast shape, `scene.Status` codes;
    `dphi` float64 array of the same shape, the total swept angle (rad).
    """
    plan = swept_plan(u_obs, u_sphere, b, outward, R, v2, r_obs, rounding)
    return plan.status, swept_legs(plan, R, rounding)


def swept_plan(u_obs, u_sphere, b, outward, R, v2=None, r_obs=None, rounding=None) -> SweptPlan:
    """The status of the backward ray and the legs of its swept orbital angle (`SweptPlan`).

    `swept_legs` integrates the legs. Two programs, plan then legs, run the swept angle ~25 %
    faster on XLA CPU than one that fuses them (docs/performance.md): renders call them so.

    Everything is computed relative to the observer, x = u - u_obs: the roots, the sphere
    x_s = u_sphere - u_obs and the legs' ends. Rays with E <= 0 inside the horizon
    (OTHER_UNIVERSE) are the caller's to flag.

    **Arguments:**

    - `u_obs`: 1/r of the observer; float64 array.
    - `u_sphere`: 1/r of the sky sphere (u_sphere = 0 for r_sphere = inf); float64 array.
    - `b`: the impact parameter |L|/|E| >= 0; float64 array.
    - `outward`: bool array, the backward ray starts with dr >= 0.
    - `R`: the Schwarzschild radius.
    - `v2`: (du/dphi)^2 at the observer, from the photon's radial momentum
      (u_obs^2 k_r^2 / k_perp^2), which keeps the rays that start near the photon sphere
      accurate (`turning_points`); by default (None) it follows from b,
      1/b^2 - u_obs^2 (1 - R u_obs), which cancels there.
    - `r_obs`: 1/u_obs as the caller has it exactly, for the cubic's linear coefficient
      (`local_coefficients`); default None.
    - `rounding`: the hook at each rounding site (default None: `scene.exact_rounding`; the
      sites of `analytic.roots`, `_leg` and the sums here).

    The arrays broadcast.

    **Returns:**

    A `SweptPlan` for the broadcast shape.
    """
    rnd = exact_rounding if rounding is None else rounding
    # b -> 0 (nearly radial rays, b < b_c/2: no turning point at u > 0, so the leg runs
    # monotonically between u_obs and u_sphere): dphi = int b du / sqrt(1 - b^2 u^2 + R b^2 u^3)
    # = b |du| (1 + e), |e| <= b^2 u_m^2 (1 + R u_m) / 2 over the leg (u_m: its largest u),
    # below eps/2 where this form is taken; elsewhere the legs, whatever b (an observer at
    # 1e-3 R looking 0.03 rad off radially has b u_m ~ 0.03: the b |du| form was 1e-4 wrong).
    # Differentiated (a rounding hook given), such rays take their roots from b_c/2 instead:
    # the same fate (complex roots, decided by the direction and the sphere alone), and
    # finite derivatives in the legs not taken.
    small = nearly_radial(u_obs, u_sphere, b, R)
    b_t = b
    if rounding is not None:  # (the substitution matters only to the derivatives)
        b_t = jnp.where(small, 0.5 * critical_impact(R), b)
        if v2 is not None:
            v2 = jnp.where(small, 1.0 / (b_t * b_t) - u_obs * u_obs * (1.0 - R * u_obs), v2)
    rts, real, inner = turning_points(u_obs, b_t, R, v2, r_obs, rounding)
    x2, x3 = jnp.real(rts[1]), jnp.real(rts[2])
    outer = real & ~inner
    xs = rnd("xs", u_sphere - u_obs, 0.5, lambda: jnp.abs(u_sphere) + jnp.abs(u_obs))
    zero = jnp.zeros_like(xs * x2)
    sphere_out, sphere_in = xs < 0, xs > 0
    status = fate(outward, real, inner, sphere_out, sphere_in, xs <= x2, xs >= x3)

    # The legs of the integral (y, x) per case, relative to the observer (which sits at 0);
    # a leg with y == x adds nothing.
    # Complex roots (b < b_c): no turning point at u > 0.
    c_l1 = (jnp.minimum(xs, zero), jnp.maximum(xs, zero))
    # Outer region (u <= u2): inward rays to a sphere outside turn at the periapsis.
    o_in_direct = ~outward & sphere_in & (xs <= x2)
    o_l1 = (
        jnp.where(outward | o_in_direct, jnp.minimum(xs, zero), zero),
        jnp.where(outward | o_in_direct, jnp.maximum(xs, zero), x2),
    )
    o_l2 = (jnp.where(~outward & sphere_out, xs, zero), jnp.where(~outward & sphere_out, x2, zero))
    # Inner region (u >= u3): outward rays to a sphere outside within the apoapsis directly,
    # outward rays to a sphere inside after turning at u3, inward rays directly.
    i_hit_direct = outward & (xs >= x3) & sphere_out
    i_hit_turn = outward & sphere_in
    i_in_hit = ~outward & sphere_in
    i_l1 = (
        jnp.where(i_hit_direct, xs, jnp.where(i_hit_turn, x3, zero)),
        jnp.where(i_hit_direct, zero, jnp.where(i_hit_turn, zero, jnp.where(i_in_hit, xs, zero))),
    )
    i_l2 = (jnp.where(i_hit_turn, x3, zero), jnp.where(i_hit_turn, xs, zero))

    y1 = jnp.where(outer, o_l1[0], jnp.where(inner, i_l1[0], c_l1[0]))
    x1 = jnp.where(outer, o_l1[1], jnp.where(inner, i_l1[1], c_l1[1]))
    y2 = jnp.where(outer, o_l2[0], jnp.where(inner, i_l2[0], zero))
    x2_ = jnp.where(outer, o_l2[1], jnp.where(inner, i_l2[1], zero))

    # Factor signs: outer legs lie in [x1, x2] where (x - x2), (x - x3) < 0; inner legs and
    # the complex case have every factor positive. Both legs in one call (one loop).
    s23 = jnp.where(outer, -1.0, 1.0)
    ys, xs_ = jnp.stack([y1, y2]), jnp.stack([x1, x2_])
    return SweptPlan(status, ys, xs_, rts, s23, small, b)


def swept_legs(plan: SweptPlan, R, rounding=None, parts=False):
    """The total swept angle of a `swept_plan`.

    Its two legs (one R_F loop), or b |dx| for the nearly radial rays.

    **Arguments:**

    - `plan`: the `SweptPlan`.
    - `R`: the Schwarzschild radius.
    - `rounding`: as `swept_angle` (default None).
    - `parts`: if True, also return the legs themselves (a disk scene's crossings read them:
      `reference._disk`). Default False.

    **Returns:**

    `dphi`, float64 of the rays' shape (rad); with `parts`, `(dphi, legs)`, `legs` of shape
    (2, ...) as `SweptPlan.ys`.
    """
    rnd = exact_rounding if rounding is None else rounding
    ys, xs, s23, b = plan.ys, plan.xs, plan.s23, plan.b
    legs = _leg(ys, xs, plan.roots, (1.0, s23, s23), R, rnd, rounding is not None)
    dphi = rnd("legs", legs[0] + legs[1], 0.5, lambda: jnp.abs(legs[0]) + jnp.abs(legs[1]))
    radial = rnd("radial", b * jnp.abs(xs[0] - ys[0]), 1.5, lambda: jnp.abs(b * (xs[0] - ys[0])))
    dphi = jnp.where(plan.small, radial, dphi)
    return (dphi, legs) if parts else dphi
