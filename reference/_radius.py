"""The radius along a backward ray (issue 31): `radius_at(alpha, phi, r_obs, r_sphere, ...)`,
the inverse of the swept angle, from the exact solution (`analytic.ray_orbit`, `analytic.x_at`:
Jacobi's closed form and one Newton step on Carlson's swept angle), with the mpmath
formulation beside it and a per-ray bound (`radius_uncertainty`). docs/physics.md §18.
G = c = 1; lengths in units of R."""

import jax
import jax.numpy as jnp
import numpy as np

from analytic import x_refine

from ._chunks import run_chunks
from ._deflection import _bucketed, _directions, _per_ray, _validated
from ._initial import photon
from ._multiprecision import DIGITS, end_angle_mp, radius_mp
from ._orbit import batch_angles, batch_closed, photon_plan, radius_of, rays_last
from ._precision import require_x64
from ._uncertainty import BOUND_CHUNK, kind_index, radius_bound_observers, velocity_rounding


@jax.jit
def _radius_plan(tetrads, xs, dirs, R, r_spheres, energies, phis):
    def one(T, x, d, r_sph, en):
        ph = photon(T, x, R, d, energies=en)
        r_obs = jnp.sqrt(jnp.sum(x * x))
        return photon_plan(ph, r_obs, r_sph, R), r_obs

    plan, r_obs = jax.vmap(one)(tetrads, xs, dirs, r_spheres, energies)
    return (*rays_last(plan, phis), r_obs)


@jax.jit
def _radius_refine(orb, phis, x, apsi, r_obs, R):
    return radius_of(x_refine(orb, phis, x, apsi, R), r_obs, phis)


def _radius_chunk(tetrads, xs, dirs, R, r_spheres, energies, phis):
    """The radius per ray (`radius_on`'s numbers, bit for bit) as four programs: the orbit's
    plan, its anchor angles, the closed form and the Newton step (`reference._orbit`)."""
    plan, phis, r_obs = _radius_plan(tetrads, xs, dirs, R, r_spheres, energies, phis)
    orb, x, apsi = batch_closed(plan, batch_angles(plan, R), phis)
    return _radius_refine(orb, phis, x, apsi, r_obs, R)


def _phi_validated(alpha, phi, r_obs, r_sphere):
    a, p, ro, r_sph = np.broadcast_arrays(
        np.asarray(alpha, np.float64),
        np.asarray(phi, np.float64),
        np.asarray(r_obs, np.float64),
        np.asarray(r_sphere, np.float64),
    )
    bad = ~(np.isfinite(p) & (p >= 0))
    if np.any(bad):
        raise ValueError(
            f"phi must be finite and >= 0 (the swept angle from the observer, rad), got "
            f"{p[bad][:3]}."
        )
    return a, p.ravel(), ro, r_sph


def radius_at(
    alpha,
    phi,
    r_obs,
    r_sphere,
    *,
    observer="canonic",
    r_start=None,
    R=1.0,
    formulation="elliptic",
    digits: int = DIGITS,
):
    """The radius along a backward ray after it has swept the orbital angle phi.

    The ray is `deflection`'s (alpha, r_obs, r_sphere, observer, r_start, R), and phi >= 0 is
    the in-plane orbital angle swept from the observer (rad, windings included): this is the
    inverse of the swept angle. The ray is followed to the point where its status is decided:
    the sky sphere for SPHERE, the horizon r = R for HOLE (the past horizon: after its turn at
    the apoapsis for a ray that starts inside 1.5 R outward) and for OTHER_UNIVERSE (its first
    crossing), u = 0 for ESCAPE (r = inf at its end). phi = 0 gives r_obs. A radial ray (alpha =
    0 or pi) sweeps no angle: r_obs at phi = 0, NaN beyond.

    **Arguments:**

    - `alpha`, `r_obs`, `r_sphere`: as `deflection` (broadcasting with `phi`).
    - `phi`: the swept angle (rad), finite and >= 0.
    - `observer`, `r_start`, `R` (keyword-only): as `deflection`.
    - `formulation` (keyword-only): "elliptic" (default; the exact solution in float64:
      Jacobi's closed form about the orbit's turning point, or its real root for b < b_c, and
      one Newton step on Carlson's swept angle; `analytic.x_at`, docs/physics.md §18) or
      "mpmath" (the same orbit in mpmath at `digits` digits: the point where Carlson's swept
      angle equals phi, found by bracketed root finding on each monotone leg; slow, for checks).
    - `digits` (keyword-only): mpmath's working precision, an integer in [16, 10000] (default
      40).

    **Returns:**

    The radius (units of R) as a numpy float64 array of the broadcast shape; NaN where phi
    exceeds the angle swept to the ray's end (the ray has ended before phi).

    **Raises:**

    - `ValueError` unless phi is finite and >= 0, for inputs `deflection` refuses, for `digits`
      out of range, and for a formulation other than "elliptic" or "mpmath".
    - `RuntimeError` unless JAX runs in float64 (`require_x64`).
    """
    require_x64()
    a, p, ro, r_sph = _phi_validated(alpha, phi, r_obs, r_sphere)
    shape, a, ro, r_sph, rst, R, kind = _validated(a, ro, r_sph, observer, r_start, R)
    if formulation == "mpmath":
        if isinstance(digits, bool) or not isinstance(digits, int) or not 16 <= digits <= 10_000:
            raise ValueError(f"digits must be an integer in [16, 10000], got {digits!r}.")
        out = np.empty(a.size)
        for i in range(a.size):
            r_st = None if rst is None else float(rst[i])
            out[i] = radius_mp(float(a[i]), float(p[i]), float(ro[i]), float(r_sph[i]), kind, r_st,
                               R, digits)  # fmt: skip
        return out.reshape(shape)
    if formulation != "elliptic":
        raise ValueError(
            f"formulation must be 'elliptic' or 'mpmath' for radius_at, got {formulation!r}."
        )
    if a.size == 0:
        return np.zeros(shape)
    r = _per_ray(_radius_chunk, a, ro, r_sph, rst, kind, R, 4096, extra=(p,))
    return np.asarray(r).reshape(shape)


def radius_uncertainty(alpha, phi, r_obs, r_sphere, *, observer="canonic", r_start=None, R=1.0):
    """Per-ray bound on |r - exact| of the elliptic formulation's `radius_at`.

    Exact means the radius for the float inputs taken exactly: a posteriori, from the swept
    angle's residual at the computed point and the first-order rounding of every float64
    quantity from the observer's input to that swept angle
    (`reference._uncertainty.radius_bound`, docs/physics.md §18).

    **Arguments:**

    As `radius_at` (`alpha`, `phi`, `r_obs`, `r_sphere`, broadcasting; keyword-only `observer`,
    `r_start`, `R`).

    **Returns:**

    The bound (units of R) as a numpy float64 array of the broadcast shape: 0 at phi = 0; inf
    where the ray's fate is not certain, where phi lies within rounding of the ray's end angle
    (whether or not radius_at says NaN there), and at ESCAPE's end; NaN where radius_at is NaN
    otherwise (the ray has certainly ended).

    **Raises:**

    - `ValueError` for inputs `radius_at` refuses.
    - `RuntimeError` unless JAX runs in float64 (`require_x64`).
    """
    require_x64()
    a, p, ro, r_sph = _phi_validated(alpha, phi, r_obs, r_sphere)
    shape, a, ro, r_sph, rst, R, kind = _validated(a, ro, r_sph, observer, r_start, R)
    if a.size == 0:
        return np.zeros(shape)
    r_hat = radius_at(a, p, ro, r_sph, observer=kind, r_start=rst, R=R).ravel()
    rst_ = np.ones_like(ro) if rst is None else rst
    n, chunk, (a, ro, r_sph, rst_, p, r_hat) = _bucketed(
        BOUND_CHUNK, a, ro, r_sph, rst_, p, r_hat, minimum=BOUND_CHUNK
    )
    du = velocity_rounding(kind, ro, rst_, R)

    def run(rr, k, r, r_st, d_u, d, r_s, sw, rh):
        return radius_bound_observers(r, r_st, d_u, d, rr, r_s, sw, rh, k)

    per_ray = [ro, rst_, du, _directions(a), r_sph, p, r_hat]
    bound = run_chunks(
        run, [jnp.asarray(R), kind_index(kind)], per_ray, a.size, chunk, desc="radius bound"
    )
    return np.asarray(bound)[:n].reshape(shape)


def end_angle(alpha, r_obs, r_sphere, *, observer="canonic", r_start=None, R=1.0,
              digits: int = DIGITS):  # fmt: skip
    """The orbital angle a backward ray sweeps to its end, in mpmath (exact to float64).

    The ray is `deflection`'s; its end is where `radius_at` stops (the sky sphere for SPHERE,
    the horizon for HOLE and OTHER_UNIVERSE, u = 0 for ESCAPE): `radius_at(alpha, phi, ...)`
    is finite for phi below this angle and NaN above. For SPHERE it is `deflection`'s dphi.
    Each ray's path in mpmath at `digits` digits (`reference._multiprecision.end_angle_mp`),
    the float inputs taken exactly; slow (ms a ray), for checks and shipped truths.

    **Arguments:**

    - `alpha`, `r_obs`, `r_sphere`: as `deflection` (broadcasting).
    - `observer`, `r_start`, `R` (keyword-only): as `deflection`.
    - `digits` (keyword-only): mpmath's working precision, an integer in [16, 10000].

    **Returns:**

    The angle (rad) as a numpy float64 array of the broadcast shape; 0 for a radial ray.

    **Raises:**

    - `ValueError` for inputs `deflection` refuses and for `digits` out of range.
    """
    shape, a, ro, r_sph, rst, R, kind = _validated(alpha, r_obs, r_sphere, observer, r_start, R)
    if isinstance(digits, bool) or not isinstance(digits, int) or not 16 <= digits <= 10_000:
        raise ValueError(f"digits must be an integer in [16, 10000], got {digits!r}.")
    out = np.empty(a.size)
    for i in range(a.size):
        r_st = None if rst is None else float(rst[i])
        out[i] = end_angle_mp(float(a[i]), float(ro[i]), float(r_sph[i]), kind, r_st, R, digits)
    return out.reshape(shape)
