"""The thesis's deflection table (§4): N orbit ODEs u'' + u = (3/2) R u^2, one per angle psi
to the direction of centre of the canonic observer at r_obs, integrated in phi with a fixed
step until u crosses u_sphere; the crossing found by Newton's method on a redone step.

Initial data for the canonic observer (docs/physics.md §8): outside, b = r sin(psi)/sqrt(h)
and u'(0) = sqrt(h) cot(psi) / r (> 0: moving inward); inside, E = -sqrt(-h) cos(psi) (<= 0
for psi <= pi/2: OTHER_UNIVERSE) and u'(0) = -sqrt(-h) / (r sin(psi)). Which rays reach the
sphere is decided first by the turning-point analysis (thesis §4, the "analysis after (44)"),
`analytic.capture_status`.
G = c = 1; lengths in units of R."""

import functools as ft
import math

import equinox as eqx
import jax
import jax.numpy as jnp

import scene as sc
from analytic import capture_status
from scene import Status

from ._config import SCHEMES, FastConfig


class Table(eqx.Module):
    """The thesis's deflection table (`build_table`), float64 where x64 is on.

    **Fields:**

    - `psi`: (N,) sample angles, uniform in [0, pi].
    - `status`: (N,) int32 `scene.Status` codes.
    - `dphi`: (N,) swept angle (0 off SPHERE).
    - `r_obs`, `r_sphere`, `R`: () what it was built for.
    """

    psi: jnp.ndarray
    status: jnp.ndarray
    dphi: jnp.ndarray
    r_obs: jnp.ndarray
    r_sphere: jnp.ndarray
    R: jnp.ndarray


def _f(u, R):
    return -u + 1.5 * R * u * u


def _rk4(u, v, ds, R):
    k1u, k1v = v, _f(u, R)
    k2u, k2v = v + 0.5 * ds * k1v, _f(u + 0.5 * ds * k1u, R)
    k3u, k3v = v + 0.5 * ds * k2v, _f(u + 0.5 * ds * k2u, R)
    k4u, k4v = v + ds * k3v, _f(u + ds * k3u, R)
    return (
        u + ds / 6 * (k1u + 2 * k2u + 2 * k3u + k4u),
        v + ds / 6 * (k1v + 2 * k2v + 2 * k3v + k4v),
    )


def _rk2(u, v, ds, R):
    """The midpoint rule."""
    um, vm = u + 0.5 * ds * v, v + 0.5 * ds * _f(u, R)
    return u + ds * vm, v + ds * _f(um, R)


def _verlet(u, v, ds, R):
    """Velocity Verlet."""
    a0 = _f(u, R)
    u1 = u + ds * v + 0.5 * ds * ds * a0
    return u1, v + 0.5 * ds * (a0 + _f(u1, R))


STEPS = {"rk4": _rk4, "rk2": _rk2, "verlet": _verlet}  # PsiConfig.scheme -> one step


def scheme_step(u, v, ds, R, scheme):
    """One step of size ds (any sign or size) of u' = v, v' = -u + (3/2) R u^2 by the scheme
    (PsiConfig.scheme: rk4, the thesis's; rk2; verlet)."""
    return STEPS[scheme](u, v, ds, R)


def initial_data(psi, r_obs, R, inside: bool):
    """The thesis's initial data of the canonic observer's rays, per angle psi (module doc).

    **Arguments:**

    - `psi`: angles to the direction of centre (rad), any shape.
    - `r_obs`: the observer's radius, a scalar.
    - `R`: the horizon radius, a scalar.
    - `inside` (static): whether r_obs < R.

    **Returns:**

    A tuple `(b, du0, outward, energy_ok)` of the shape of `psi`: the impact parameter b and
    u'(0) in psi's dtype, and bool arrays: whether the backward ray starts outward, and whether
    its energy is positive (always outside; E <= 0 inside is OTHER_UNIVERSE).
    """
    hr = sc.h(r_obs, R)
    # sin(pi) rounds to 1.2e-16, not 0: the radial ray psi = pi would otherwise start with
    # u'(0) ~ 1e16 and be integrated (RK2 and Verlet then placed its crossing a whole step
    # late: Newton's derivative u'(s) is then far from dU/ds of the low-order step).
    s = jnp.where(psi == math.pi, 0.0, jnp.sin(psi))
    c = jnp.cos(psi)
    sq = jnp.sqrt(jnp.abs(hr))
    s_safe = jnp.where(s > 0, s, 1.0)
    if not inside:
        b = r_obs * s / sq
        v0 = sq * c / (r_obs * s_safe)
        energy_ok = jnp.ones_like(psi, bool)
    else:
        b = r_obs * s / (sq * jnp.maximum(jnp.abs(c), 1e-300))
        v0 = -sq / (r_obs * s_safe)
        energy_ok = c < 0  # E = -sqrt(-h) cos(psi) > 0
    outward = jnp.ones_like(psi, bool) if inside else jnp.where(s > 0, v0 < 0, c < 0)
    return b, v0, outward, energy_ok


def build_table(r_obs, r_sphere, R, cfg: FastConfig) -> Table:
    """The thesis's table for the canonic observer at r_obs.

    Compiled once per `TABLE_FIELDS` of cfg and inside/outside; r_obs, r_sphere and R are
    traced, so a moving observer reuses it.

    **Arguments:**

    - `r_obs`: the observer's radius (not exactly R).
    - `r_sphere`: the sky sphere's radius (may be inf).
    - `R`: the horizon radius.
    - `cfg`: the `PsiConfig` (`table_size`, `step`, `scheme`, `root`, `newton_iters`,
      `max_phi`).

    **Returns:**

    A `Table` of N = cfg.table_size samples, in JAX's default float dtype (float64 under x64).

    **Raises:**

    - `ValueError` at r_obs = R (the canonic observer is undefined there).
    """
    r_obs, R = float(r_obs), float(R)
    if r_obs == R:
        raise ValueError(
            f"the thesis table is built for the canonic observer, undefined at "
            f"r = R = {R}; use r = R(1 +- 1e-6)."
        )
    dt = jnp.zeros(()).dtype  # float64 under x64
    key = type(cfg)(**{f: getattr(cfg, f) for f in TABLE_FIELDS})
    return _build(
        jnp.asarray(r_obs, dt), jnp.asarray(r_sphere, dt), jnp.asarray(R, dt), key, r_obs < R
    )


# The fields of a `PsiConfig` the table reads: the build is compiled for these alone (the
# rest, the per-pixel pipeline's, left at their defaults), so that configurations that differ
# only per pixel (thesis, thesis-f16, thesis-f64, thesis-gpu, thesis-gpu-f16) share one table
# program instead of compiling it once each (~1 s a compile on a 2-core CPU).
TABLE_FIELDS = ("table_size", "step", "scheme", "root", "newton_iters", "max_phi")


@ft.partial(jax.jit, static_argnames=("cfg", "inside"))
def _build(r_obs, r_sphere, R, cfg: FastConfig, inside: bool) -> Table:
    psi = jnp.linspace(0.0, math.pi, cfg.table_size, dtype=r_obs.dtype)
    b, v0, outward, energy_ok = initial_data(psi, r_obs, R, inside)
    u0 = jnp.full_like(psi, 1.0) / r_obs
    us = jnp.where(jnp.isfinite(r_sphere), 1.0 / r_sphere, 0.0)
    status = capture_status(u0, us, b, outward, R, r_obs=r_obs)
    status = jnp.where(energy_ok, status, Status.OTHER_UNIVERSE).astype(jnp.int32)
    radial = (psi == 0) | (psi == math.pi)  # dphi = 0 exactly
    run = (status == Status.SPHERE) & ~radial
    dphi = _integrate(u0, jnp.where(run, v0, 0.0), us, run, R, cfg)
    maxed = run & ~jnp.isfinite(dphi)
    status = jnp.where(maxed, Status.MAX_STEPS, status).astype(jnp.int32)
    dphi = jnp.where(run & ~maxed, dphi, 0.0)
    return Table(psi=psi, status=status, dphi=dphi, r_obs=r_obs, r_sphere=r_sphere, R=R)


def _linear_crossing(u, v, u1, v1, us, ds, R, cfg: FastConfig):
    """The crossing of u_sphere by linear interpolation between the step's ends (thesis Fig.
    4.3's artefact)."""
    return ds * (us - u) / (u1 - u)


def _newton_crossing(u, v, u1, v1, us, ds, R, cfg: FastConfig):
    """Newton on g(s) = U(s) - u_s, U(s) from one step of size s from (u, v), started at the
    endpoint with the larger |u'| (thesis §4), cfg.newton_iters iterations."""
    s = jnp.where(jnp.abs(v) >= jnp.abs(v1), 0.0, ds)
    for _ in range(cfg.newton_iters):
        U, V = scheme_step(u, v, s, R, cfg.scheme)
        s = s - (U - us) / jnp.where(V != 0, V, 1.0)
        s = jnp.clip(s, 0.0, ds)
    return s


CROSSINGS = {"newton": _newton_crossing, "linear": _linear_crossing}  # PsiConfig.root


def _integrate(u0, v0, us, run, R, cfg: FastConfig):
    """Fixed-step integration of every ray at once until each has crossed u_sphere (or
    max_phi); returns the crossing angle, inf where none was found. Stops when all cross."""
    ds = cfg.step
    crossing = CROSSINGS[cfg.root]

    def cond(c):
        return (c[0] < cfg.n_steps) & ~jnp.all(c[3])

    def body(c):
        k, u, v, done, kc, ua, va, ub, vb = c
        u1, v1 = scheme_step(u, v, ds, R, cfg.scheme)
        crossed = ~done & ((u - us) * (u1 - us) <= 0) & (u1 != u)
        # Keep the bracketing step; the root is found once, after the loop.
        kc = jnp.where(crossed, k, kc)
        ua, va = jnp.where(crossed, u, ua), jnp.where(crossed, v, va)
        ub, vb = jnp.where(crossed, u1, ub), jnp.where(crossed, v1, vb)
        done = done | crossed
        return k + 1, jnp.where(done, u, u1), jnp.where(done, v, v1), done, kc, ua, va, ub, vb

    nan = jnp.full_like(u0, jnp.nan)
    init = (0, u0, v0, ~run, jnp.full_like(u0, -1), nan, nan, nan, nan)
    _, _, _, _, kc, ua, va, ub, vb = jax.lax.while_loop(cond, body, init)
    found = kc >= 0
    ua, va = jnp.where(found, ua, u0), jnp.where(found, va, v0)
    ub, vb = jnp.where(found, ub, u0 + 1.0), jnp.where(found, vb, v0)
    return jnp.where(found, kc * ds + crossing(ua, va, ub, vb, us, ds, R, cfg), jnp.inf)


def orbit_path(u0, du0, step, n_steps, scheme="rk4", R=1.0):
    """The orbit equation (4.1) integrated with a fixed step by one of the table's schemes.

    The table's integrator along a whole geodesic, for the thesis's Fig. 4.2.

    **Arguments:**

    - `u0`, `du0`: u and du/dphi at phi = 0.
    - `step`: the step in phi, finite and > 0.
    - `n_steps`: the number of steps, an integer >= 1.
    - `scheme`: "rk4" (default), "rk2" or "verlet".
    - `R`: the horizon radius (default 1.0).

    **Returns:**

    u at phi = 0, step, ..., n_steps * step: a (n_steps + 1,) array in JAX's default float
    dtype.

    **Raises:**

    - `ValueError` for an unknown scheme, an n_steps that is not an integer >= 1, or a step
      that is not finite and positive.
    """
    if scheme not in SCHEMES:
        raise ValueError(f"scheme must be one of {SCHEMES}, got {scheme!r}.")
    if isinstance(n_steps, bool) or not isinstance(n_steps, int) or n_steps < 1:
        raise ValueError(f"n_steps must be an integer >= 1, got {n_steps!r}.")
    if not (math.isfinite(step) and step > 0):
        raise ValueError(f"step must be a finite number > 0, got {step!r}.")
    return _orbit_path(jnp.asarray(u0, float), jnp.asarray(du0, float), step, n_steps, scheme, R)


@ft.partial(jax.jit, static_argnames=("step", "n_steps", "scheme", "R"))
def _orbit_path(u0, v0, step, n_steps, scheme, R):
    def body(c, _):
        u, v = STEPS[scheme](c[0], c[1], step, R)
        return (u, v), u

    _, us = jax.lax.scan(body, (u0, v0), None, length=n_steps)
    return jnp.concatenate([u0[None], us])
