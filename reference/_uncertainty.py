"""A per-ray bound on the elliptic formulation's own error (issue 17; docs/physics.md §13):
first-order propagation of the rounding of every float64 quantity the elliptic path computes,
by autodiff. Derived from counted operations, not fitted; tests/test_certify.py certifies it
against the mpmath formulation on >= 10^4 rays.

"Exact" means the result for the float inputs taken exactly (r_obs, r_sphere, alpha or the
camera's direction, the observer's stored 4-velocity). Each value v the path computes from
terms t_i is a *rounding site*: fl(v) = v + delta c eps m with |delta| <= 1, m = sum |t_i| (so
that cancellation is counted) and c the roundings it takes in units of eps (a correctly
rounded operation 1/2; a sum of n products gamma_n = n/2; XLA's sqrt, sin, cos, arcsin and
cbrt taken as <= 1 ulp). The functions along the path take a `rounding` hook
(`scene.exact_rounding`: the identity) and name their sites:

- `scene.h` (r - R)/r, the 4-velocity's components (`velocity_rounding`, per-ray API only:
  a render's stored u is its input), the tetrad's closed form (E, w, the boost's gamma and
  coefficients, the conversion to Kerr-Schild components) and its rows' Killing energies
  (`scene.tetrad_at`, `scene.tetrad_energies_at`);
- the viewing direction (per-ray API: sin, cos, 1 ulp each; a camera's: 6 eps absolute, the
  NDC normalised and rotated) and the photon (`reference.photon`: K, E, p, L, |L|, b, r_hat,
  k_r, t, k_perp);
- u0 = 1/r_obs, u_s, v0 = u0 k_r / k_perp, v2 = v0^2, r_obs - 1.5 R (exact by Sterbenz in
  [0.75, 3] R) here;
- the swept angle (`analytic.swept_angle` and what it calls): the roots' trigonometric and
  Cardano forms, the local coefficients, the Newton polish (Q's Horner noise over Q'), Vieta's
  pair, the legs' differences, square roots and U's, R_F (C_RF = 8 eps relative: Carlson's
  duplication is stable; the one constant not counted operation by operation) and the sums.

With delta the vector of all perturbations (a complex site takes two), |dphi - exact| <=
sum_i |d dphi / d delta_i| at delta = 0 to first order: one reverse-mode gradient per ray. The
landing direction cos(dphi) r_hat + sin(dphi) t_hat adds |sin(dphi)| times t_hat's first-order
change over the same sites (forward mode through the photon alone) and 4 eps for the
rotation. Rays that do not reach the sphere get 0; a bound that is not finite (a derivative
through a singular point) is inf, "unknown". Where the fate itself may be decided by
rounding, |b - b_c| within b's own first-order rounding bound (the same sites) plus
STATUS_ULPS ulps of b_c, the bound is inf whatever the status, HOLE and ESCAPE included:
the ray may belong to the other fate (e.g. a canonic observer at 1.2 R, alpha the double
nearest the critical angle: the elliptic path says HOLE, mpmath SPHERE). The harness counts
such rays as ill-conditioned. Not flagged: a periapsis within rounding of the sky sphere
(SPHERE against ESCAPE when the sphere is inside the observer) and a photon energy within
rounding of 0 inside the horizon. The bound is first order: it holds while the perturbations
stay in the linear regime, i.e. away from a status edge (flagged above) and from the
square-root singularity of a ray that starts within ~eps of its turning point."""

import functools as ft
import math

import jax
import jax.numpy as jnp
import numpy as np

import scene as sc
from analytic import B_MIN, ray_orbit, swept_angle
from scene import Status

from ._initial import photon

EPS = float(np.finfo(np.float64).eps)
# The fate is "not certain" where |b - b_c| <= b's rounding bound + STATUS_ULPS ulps of b_c
# (`ray_uncertainty`; docs/physics.md §13): the bound is then inf, for every status.
STATUS_ULPS = 4.0


def _perturbing(delta):
    """The rounding hook that adds delta[site] * c * eps * magnitude at each site (a complex
    value takes two perturbations, of its real and imaginary parts). The magnitude is a
    constant of the perturbation (stop_gradient: no 0 * inf where it is |0|)."""

    def rnd(name, value, c, magnitude):
        d = delta[name]
        m = jax.lax.stop_gradient(magnitude()) * (c * EPS)
        if jnp.iscomplexobj(value):
            return value + (d[..., 0] + 1j * d[..., 1]) * m
        return value + d * m

    return rnd


def _recording(shapes):
    """The rounding hook that records each site's perturbation shape (a site met twice, as E
    in the tetrad and its energies, is one rounding and takes one perturbation)."""

    def rnd(name, value, c, magnitude):
        shape = tuple(jnp.shape(value)) + ((2,) if jnp.iscomplexobj(value) else ())
        if shapes.setdefault(name, shape) != shape:
            raise ValueError(f"rounding site {name!r} met with shapes {shapes[name]} and {shape}")
        return value

    return rnd


def velocity_rounding(kind, r, r_start, R):
    """Relative rounding bound (..., 4) of each component of `scene.radial_velocity`'s (w,
    u_r, 0, 0) given h(r) (whose own rounding is a site of its own), per docs/physics.md §13:
    canonic w = 1/sqrt|h| (EPS), u_r = -sqrt(-h) (EPS/2); rain u_r = -sqrt(R/r) (EPS), w =
    1/(1 - u_r) (2 EPS); fall E = sqrt(h(r_start)) (EPS: h to EPS, halved by the root, and
    the root's EPS/2) and u_r = -sqrt(R/r - R/r_start), the difference's rounding relative to
    its value, w = 1/(E - u_r) the larger plus EPS."""
    r = np.asarray(r, np.float64)
    zero = np.zeros_like(r)
    kind = sc.radial_kind(kind)
    if kind is sc.CANONIC:
        w, ur = zero + EPS, zero + 0.5 * EPS
    elif kind is sc.RAIN:
        w, ur = zero + 2.0 * EPS, zero + EPS
    else:
        r_st0 = np.asarray(r_start, np.float64)
        e_E = EPS
        D = R / r - R / r_st0
        with np.errstate(divide="ignore", invalid="ignore"):
            e_ur = np.where(D > 0, 0.25 * EPS * (R / r + R / r_st0 + D) / D + 0.5 * EPS, 0.0)
        w, ur = np.maximum(e_E, e_ur) + EPS, e_ur
    return np.stack(np.broadcast_arrays(w, ur, zero, zero), axis=-1)


def _observed(rnd, r, theta, phi, u, du, x, direction, d_err, R, kind, r_start, radial):
    """The photon, as the elliptic path forms it (`reference._trace.trace_ray`), through the
    rounding hook rnd (`ray_uncertainty`'s arguments)."""
    a = jnp.abs
    hr0 = sc.h(r, R)
    hr = rnd("h", hr0, 1.0, lambda: a(hr0))
    uu = u if kind is None else sc.radial_velocity(kind, r, r_start, R=R, xp=jnp, hr=hr)
    uu = rnd("u", uu, 1.0, lambda: a(uu) * du / EPS)
    T = sc.tetrad_at(r, theta, phi, uu, R, radial, hr=hr, rounding=rnd)
    en = sc.tetrad_energies_at(r, theta, phi, uu, R, radial, hr=hr, rounding=rnd)
    d = rnd("dir", direction, 1.0, lambda: d_err / EPS)
    return photon(T, x, R, d, rnd, energies=en)


def _swept_inputs(rnd, ph, x, r_sphere, R):
    """(u0, u_s, b, v2, r_c) of the swept angle from the photon, as
    `reference._trace._elliptic_plan` forms them, through the rounding hook rnd."""
    a = jnp.abs
    finite = jnp.isfinite(r_sphere)
    r_obs = jnp.sqrt(jnp.sum(x * x))
    exact_r = jnp.sum(x != 0) <= 1
    r_obs = rnd("r", r_obs, jnp.where(exact_r, 0.0, 1.25), lambda: r_obs)
    u0 = rnd("u0", 1.0 / r_obs, 0.5, lambda: 1.0 / r_obs)
    u_s = jnp.where(finite, 1.0 / jnp.where(finite, r_sphere, 1.0), 0.0)
    u_s = rnd("us", u_s, 0.5, lambda: u_s)
    b = ph.impact
    b_e = jnp.where(jnp.isfinite(b), b, 1e300)
    # As reference._trace._elliptic_plan: v2 from the radial momentum where it is defined.
    kp = jnp.where(ph.k_perp > 0, ph.k_perp, 1.0)
    v0 = rnd("v0", u0 * ph.k_r / kp, 1.0, lambda: a(u0 * ph.k_r / kp))
    b_s = jnp.maximum(b_e, B_MIN * R)  # (b = 0: a finite v2_b, for finite derivatives)
    v2_b = 1.0 / (b_s * b_s) - u0 * u0 * (1.0 - R * u0)
    v2_b = jnp.maximum(rnd("v2_b_ray", v2_b, 2.5, lambda: 1.0 / (b_s * b_s)
                           + a(u0 * u0 * (1.0 - R * u0))), 0.0)  # fmt: skip
    v2 = jnp.where(jnp.isfinite(b) & (ph.k_perp > 0), v0 * v0, v2_b)
    v2 = rnd("v2", v2, 0.5, lambda: a(v2))
    # c1 = -2 u0^2 (r_obs - 1.5 R): the difference exact for r_obs in [0.75, 3] R
    # (Sterbenz), else EPS/2 relative to itself (the product is c1's own site).
    sterbenz = (r_obs >= 0.75 * R) & (r_obs <= 3.0 * R)
    r_c = r_obs + rnd("r15", jnp.zeros_like(r_obs), jnp.where(sterbenz, 0.0, 0.5),
                      lambda: a(r_obs - 1.5 * R))  # fmt: skip
    return u0, u_s, b_e, v2, r_c


def _fate_uncertain(site, zero, sites, outward, r, R, first_orders=None):
    """Is the fate not certain? The test that decides capture (`analytic.local_roots`'s
    `real`) against its own first-order rounding over the same sites: the local pair's
    discriminant disc_loc > 0 where the observer is near the pair (at the photon sphere,
    say), else b > b_c, b's bound plus STATUS_ULPS ulps of b_c (the roots' test flips within
    one ulp of b_c: measured over +-200 ulps at seven radii, both directions). site(dl, name):
    the site's value under the perturbations dl; sites: the values at 0; outward: the exact
    photon's direction; first_orders: {"b": .., "disc_loc": ..} where the caller has the two
    sites' bounds already (then site and zero are not used)."""

    def first_order(name):  # sum |d value / d delta| of a site's value: its rounding bound
        if first_orders is not None:
            return first_orders[name]
        g = jax.grad(lambda dl: site(dl, name))(zero)
        return sum(jnp.sum(jnp.abs(x)) for x in jax.tree.leaves(g))

    b0 = sites["b"]
    b_c = 1.5 * math.sqrt(3.0) * R
    near_bc = ~(jnp.abs(b0 - b_c) > first_order("b") + STATUS_ULPS * jnp.spacing(b_c))
    by_disc = sites["fate_by_disc_loc"] > 0
    disc_unsure = ~(jnp.abs(sites["disc_loc"]) > first_order("disc_loc"))
    # the test matters unless the ray leaves outward from beyond the photon sphere: it then
    # meets no turning point and reaches the sky (or escapes) whichever way it goes
    matters = ~(outward & (r > 1.5 * R))
    return jnp.isfinite(b0) & matters & jnp.where(by_disc, disc_unsure, near_bc)


def ray_uncertainty(r, theta, phi, u, du, x, direction, d_err, R, r_sphere, *, kind, r_start,
                    radial):  # fmt: skip
    """(bound on |dphi - exact|, bound on the landing direction's angle to the exact one),
    rad, of one elliptic ray (module docstring); 0 off the sphere. The observer: r, theta,
    phi, u (its 4-velocity, (v, r, th, ph)) and du (the relative rounding of u's components);
    kind (static): a radial kind to recompute u from the perturbed h (the per-ray API), or
    None to take u as given (a render). direction: unit (right, up, forward); d_err: its
    components' absolute rounding bound. radial (static): the tetrad's form
    (`scene.tetrad_at`)."""

    def observed(rnd):
        return _observed(rnd, r, theta, phi, u, du, x, direction, d_err, R, kind, r_start,
                         radial)  # fmt: skip

    def ray(rnd, store=None):
        if store is not None:  # keep each site's (perturbed) value too
            inner = rnd

            def rnd(name, value, c, magnitude):
                store[name] = inner(name, value, c, magnitude)
                return store[name]

        ph = observed(rnd)
        u0, u_s, b_e, v2, r_c = _swept_inputs(rnd, ph, x, r_sphere, R)
        status, dphi = swept_angle(u0, u_s, b_e, ph.outward, R, v2, r_c, rounding=rnd)
        inside = r < R
        ok = (status == Status.SPHERE) & ~(inside & (ph.energy <= 0))
        return dphi, (ok, dphi)

    shapes = {}
    jax.eval_shape(lambda: ray(_recording(shapes)))  # the sites and their shapes, nothing run
    zero = {k: jnp.zeros(v) for k, v in shapes.items()}

    def perturbed(dl):
        store = {}
        d, (ok, dphi) = ray(_perturbing(dl), store)
        return d, (ok, dphi, store)

    grad, (ok, dphi, sites) = jax.grad(perturbed, has_aux=True)(zero)
    bound = sum(jnp.sum(jnp.abs(g)) for g in jax.tree.leaves(grad))

    # Is the fate itself certain? The test that decides capture (`analytic.local_roots`'s
    # `real`) against its own first-order rounding over the same sites: the local pair's
    # discriminant disc_loc > 0 where the observer is near the pair (at the photon sphere,
    # say), else b > b_c, b's bound plus STATUS_ULPS ulps of b_c (the roots' test flips within
    # one ulp of b_c: measured over +-200 ulps at seven radii, both directions).
    def site(dl, name):
        return perturbed(dl)[1][2][name]

    uncertain = _fate_uncertain(site, zero, sites, observed(sc.exact_rounding).outward, r, R)
    # t_hat's angular error: the norm of its first-order change over the same sites.
    dt = jax.jacfwd(lambda dl: observed(_perturbing(dl)).tangent)(zero)
    changes = [jnp.sum(jnp.abs(g), axis=tuple(range(1, g.ndim))) for g in jax.tree.leaves(dt)]
    plane = jnp.sqrt(jnp.sum(sum(changes) ** 2))
    landing = bound + jnp.abs(jnp.sin(dphi)) * (plane + 4.0 * EPS) + 4.0 * EPS
    # A bound that is not finite (a derivative through a singular point) says "unknown": inf.
    bound = jnp.where(jnp.isfinite(bound), bound, jnp.inf)
    landing = jnp.where(jnp.isfinite(landing), landing, jnp.inf)
    # A fate rounding may decide is not known: inf whatever the status (HOLE included).
    bound = jnp.where(uncertain, jnp.inf, jnp.where(ok, bound, 0.0))
    landing = jnp.where(uncertain, jnp.inf, jnp.where(ok, landing, 0.0))
    return bound, landing


@ft.partial(jax.jit, static_argnames=("radial",))
def trace_uncertainty(r, theta, phi, u, x, dirs, R, r_sphere, radial):
    """`ray_uncertainty` over (n, 3) camera directions from one observer (a render's)."""
    d_err = jnp.full(3, 6.0 * EPS)
    du = jnp.zeros(4)

    def one(d):
        return ray_uncertainty(r, theta, phi, u, du, x, d, d_err, R, r_sphere, kind=None,
                               r_start=None, radial=radial)  # fmt: skip

    return jax.vmap(one)(dirs)


# The bound programs (`trace_uncertainty`, `trace_uncertainty_observers`,
# `radius_bound_observers`) compile in 20-34 s each and run 4096 rays in 0.16 s (a 2-core AMD
# EPYC): calls of fewer rays run at that one shape (`reference.uncertainty`,
# `reference.radius_uncertainty`, a render's bound), so one compile serves them all.
BOUND_CHUNK = 4096


class _KindOf(sc.RadialKind):
    """The radial kind whose index in `KINDS` is traced: one program serves the three kinds
    (`lax.switch` on a per-call index, so each call runs its own kind's arithmetic alone and
    the numbers are that kind's). The bound programs compile in ~20 s each; a static kind
    compiled them once per kind."""

    name = "traced"

    def __init__(self, index):
        self.index = index

    def energy_and_velocity(self, r, r_start, R, xp, hr):
        def branch(k):
            def f():
                E, u_r = k.energy_and_velocity(r, r_start, R, xp, hr)
                return tuple(jnp.asarray(v, jnp.float64) for v in jnp.broadcast_arrays(E, u_r))

            return f

        return jax.lax.switch(self.index, [branch(k) for k in KINDS])


KINDS = tuple(sc.RADIAL_KINDS.values())


def kind_index(kind) -> jnp.ndarray:
    """The index in `KINDS` of a radial kind (a name or a `scene.RadialKind`), as the bound
    programs take it (traced)."""
    return jnp.asarray(KINDS.index(sc.radial_kind(kind)), jnp.int32)


@jax.jit
def trace_uncertainty_observers(r, r_start, du, dirs, R, r_spheres, kind):
    """`ray_uncertainty` per ray, each from its own radial observer at (r, 0, 0) (the
    per-ray API), looking along dirs (sin alpha, 0, cos alpha); kind: its index in `KINDS`
    (`kind_index`), traced."""
    kind = _KindOf(kind)

    def one(r, rst, du, d, r_sph):
        x = jnp.stack([r, 0.0 * r, 0.0 * r])
        u = sc.radial_velocity(kind, r, rst, R=R, xp=jnp)
        d_err = EPS * jnp.abs(d)
        return ray_uncertainty(r, 0.0, 0.0, u, du, x, d, d_err, R, r_sph, kind=kind, r_start=rst,
                               radial=True)  # fmt: skip

    return jax.vmap(one)(r, r_start, du, dirs, r_spheres)


def radius_bound(r, theta, phi, u, du, x, direction, d_err, R, r_sphere, sweep, r_hat, *, kind,
                 r_start, radial):  # fmt: skip
    """A bound on |r_hat - r_exact| of `reference.radius_at`'s radius r_hat at swept angle
    `sweep` (one ray; arguments as `ray_uncertainty`), a posteriori (docs/physics.md §18):
    with u_hat = 1/r_hat and Psi the swept angle from the orbit's anchor (`analytic.ray_orbit`),
    F = |psi_obs + sigma sweep| - Psi(u_hat - u_obs) vanishes at the exact point, so |u_hat -
    u_exact| <= sqrt(Q) e_F + |Q'|/4 e_F^2 (dx/dpsi = sqrt Q, d^2x/dpsi^2 = Q'/2), e_F = |F| +
    sum |dF/d delta| over every rounding site from the observer's input to Psi (first order,
    as `ray_uncertainty`), and |r_hat - r_exact| <= r_hat^2 du / (1 - r_hat du) + eps/2 r_hat
    (the quotient). inf where the fate is not certain (as `ray_uncertainty`), where sweep lies
    within the rounding bound of the ray's end angle (the exact ray may end before it, or
    not; there even where r_hat is NaN), at r_hat = inf, and where the bound is not finite;
    NaN where r_hat is otherwise (the ray has ended) and 0 at sweep = 0 (r_obs, exact)."""
    finite_r = jnp.isfinite(r_hat) & (r_hat > 0)
    u_hat = jnp.where(finite_r, 1.0 / jnp.where(finite_r, r_hat, 1.0), 0.0)

    def values(rnd, store=None):
        if store is not None:
            inner_ = rnd

            def rnd(name, value, c, magnitude):
                store[name] = inner_(name, value, c, magnitude)
                return store[name]

        ph = _observed(rnd, r, theta, phi, u, du, x, direction, d_err, R, kind, r_start, radial)
        u0, u_s, b_e, v2, r_c = _swept_inputs(rnd, ph, x, r_sphere, R)
        other = (r < R) & (ph.energy <= 0)
        orb = ray_orbit(u0, u_s, b_e, ph.outward, R, v2, r_c, other, rnd, u_hat)
        F = jnp.abs(orb.psi_obs + orb.sigma * sweep) - orb.psi_hat
        return F, (ph, orb)

    shapes = {}
    jax.eval_shape(lambda: values(_recording(shapes)))
    zero = {k: jnp.zeros(v) for k, v in shapes.items()}

    def perturbed(dl):
        store = {}
        F, (ph, orb) = values(_perturbing(dl), store)
        return F, (ph, orb, store)

    # One reverse pass for the four values whose rounding bounds are needed (F, the end
    # angle, b and the local discriminant): jacrev of the stacked values, whose program
    # compiles ~2x faster than four separate gradients.
    def stacked(dl):
        F, (ph, orb, store) = perturbed(dl)
        vals = jnp.stack([F, orb.phi_end, store["b"], store["disc_loc"]])
        return vals, (vals, ph, orb, store)

    jac, (vals, ph, orb, sites) = jax.jacrev(stacked, has_aux=True)(zero)
    fo = sum(jnp.sum(jnp.abs(g).reshape(4, -1), axis=1) for g in jax.tree.leaves(jac))
    e_F = jnp.abs(vals[0]) + fo[0]
    e_end = fo[1]
    near_end = ~(jnp.abs(sweep - orb.phi_end) > e_end)
    xh0 = sites["xh_r"]
    x1c, x2c, x3c = orb.roots
    Q = jnp.real(R * (xh0 - x1c) * (xh0 - x2c) * (xh0 - x3c))
    dQ = jnp.real(R * ((xh0 - x2c) * (xh0 - x3c) + (xh0 - x1c) * (xh0 - x3c)
                       + (xh0 - x1c) * (xh0 - x2c)))  # fmt: skip
    du_ = jnp.sqrt(jnp.maximum(Q, 0.0)) * e_F + 0.25 * jnp.abs(dQ) * e_F * e_F
    denom = 1.0 - r_hat * du_
    bound = jnp.where(denom > 0, r_hat * r_hat * du_ / jnp.where(denom > 0, denom, 1.0), jnp.inf)
    bound = bound + 0.5 * EPS * r_hat

    uncertain = _fate_uncertain(None, zero, sites, ph.outward, r, R,
                                {"b": fo[2], "disc_loc": fo[3]})  # fmt: skip
    bound = jnp.where(jnp.isfinite(bound), bound, jnp.inf)
    bound = jnp.where(~finite_r, jnp.where(jnp.isnan(r_hat), jnp.nan, jnp.inf), bound)
    # (a ray asked for within rounding of its end is unknown, inf, even where r_hat is NaN)
    bound = jnp.where(uncertain | near_end, jnp.inf, bound)
    return jnp.where(sweep == 0, 0.0, bound)


@jax.jit
def radius_bound_observers(r, r_start, du, dirs, R, r_spheres, sweeps, r_hats, kind):
    """`radius_bound` per ray, each from its own radial observer at (r, 0, 0) (the per-ray
    API), looking along dirs (sin alpha, 0, cos alpha); kind: its index in `KINDS`
    (`kind_index`), traced."""
    kind = _KindOf(kind)

    def one(r, rst, du, d, r_sph, sw, rh):
        x = jnp.stack([r, 0.0 * r, 0.0 * r])
        u = sc.radial_velocity(kind, r, rst, R=R, xp=jnp)
        d_err = EPS * jnp.abs(d)
        return radius_bound(r, 0.0, 0.0, u, du, x, d, d_err, R, r_sph, sw, rh, kind=kind,
                            r_start=rst, radial=True)  # fmt: skip

    return jax.vmap(one)(r, r_start, du, dirs, r_spheres, sweeps, r_hats)
