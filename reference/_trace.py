"""trace_ray: one backward ray from its initial data to its fate (STYLE §5).

Events (docs/physics.md §6): SPHERE when r reaches the target radius on the observer's side
(root-found on the dense output); HOLE when r < r_trig while r decreases (inside 1.5 R an
inward ray cannot turn, so it reaches the past horizon; r_trig drops below the sphere when the
sphere lies between); ESCAPE when r > r_esc (observer outside the sphere: an outward ray
beyond max(2 r_obs, 3R) never returns). Rays whose fate is known at the start
(OTHER_UNIVERSE; HOLE for an inward ray already below r_trig) are not integrated: a cheap
radial ray runs in their lane and their status is set directly. G = c = 1."""

from collections.abc import Callable
from typing import NamedTuple

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import optimistix as optx

from analytic import SweptPlan, swept_legs, swept_plan
from scene import Status

from ._config import ReferenceConfig
from ._geodesic import binet_rhs, binet_velocity, hamiltonian, ks_rhs, ks_velocity
from ._initial import Photon, photon


class Ray(eqx.Module):
    """The result of one backward ray (`trace_ray`); a leading batch axis under vmap.

    **Fields:**

    - `status`: () int32 `scene.Status`.
    - `landing`: (3,) unit direction of the landing point (global Cartesian).
    - `dphi`: () swept orbital angle, windings included.
    - `impact`: () b = |L| / |E|.
    - `energy`: () E of the backward tangent (unit local energy at the observer).
    - `steps`: () int32 accepted solver steps (0 for the elliptic formulation).
    - `null_residual`: () |2H| / (E^2 + |p|^2) (Kerr-Schild), |C - C0| / C0 (Binet) at the end.
    - `ang_mom_residual`: () ||L| - |L0|| / max(|L0|, |E| R).
    """

    status: jnp.ndarray  # int32 Status
    landing: jnp.ndarray  # (3,) unit direction of the landing point (global Cartesian)
    dphi: jnp.ndarray  # swept orbital angle, windings included
    impact: jnp.ndarray  # b = |L| / |E|
    energy: jnp.ndarray  # E of the backward tangent (unit local energy at the observer)
    steps: jnp.ndarray  # accepted solver steps (0 for the elliptic formulation)
    null_residual: jnp.ndarray  # |2H| / (E^2 + |p|^2) (KS), |C - C0| / C0 (Binet) at the end
    ang_mom_residual: jnp.ndarray  # ||L| - |L0|| / max(|L0|, |E| R)


def _radii(r_obs, r_sphere, b, R, cfg):
    finite = jnp.isfinite(r_sphere)
    b_f = jnp.where(jnp.isfinite(b), b, 0.0)
    r_far = cfg.far_factor * jnp.maximum(jnp.maximum(r_obs, b_f), 10.0 * R)
    r_target = jnp.where(finite, r_sphere, r_far)
    r_trig = jnp.where(r_obs < r_sphere, 1.5 * R, jnp.minimum(1.5 * R, 0.5 * (R + r_sphere)))
    r_esc = jnp.where(r_obs > r_sphere, jnp.maximum(2.0 * r_obs, 3.0 * R), jnp.inf)
    return r_target, r_trig, r_esc


def _r(y):
    return jnp.sqrt(jnp.sum(y[0:3] * y[0:3]))


def _ev_sphere(t, y, args, **kw):
    return args["side"] * (args["r_target"] - _r(y))


def _ev_hole(t, y, args, **kw):
    return (_r(y) < args["r_trig"]) & (jnp.dot(y[0:3], args["vel"](y, args)) < 0)


def _ev_escape(t, y, args, **kw):
    return _r(y) > args["r_esc"]


def _tail(u_far, b, R):
    """Swept angle from r_far to infinity: int_0^u du / sqrt(w^2 - u^2 + R u^3), w = 1/b, to
    first order in R u (next term O(R^2 u^2 theta^3) < 1e-20 at b u <= 1e-4):
    theta - (R w / 2)(sec theta + cos theta - 2), theta = arcsin(b u)."""
    th = jnp.arcsin(jnp.minimum(b * u_far, 1.0))
    w = 1.0 / jnp.maximum(b, 1e-300)
    corr = jnp.where(b > 0, 0.5 * R * w * (1.0 / jnp.cos(th) + jnp.cos(th) - 2.0), 0.0)
    return th - corr


def _tree_where(cond, a, b):
    return jax.tree.map(lambda u, v: jnp.where(cond, u, v), a, b)


SOLVERS = {"dopri8": diffrax.Dopri8, "tsit5": diffrax.Tsit5}  # ReferenceConfig.solver


def _solve(rhs, velocity, y0, args, cfg: ReferenceConfig):
    solver = SOLVERS[cfg.solver]()
    args = dict(args, vel=velocity)
    event = diffrax.Event(
        (_ev_sphere, _ev_hole, _ev_escape),
        root_finder=optx.Newton(rtol=1e-14, atol=1e-14),
        direction=(False, None, None),
    )
    return diffrax.diffeqsolve(
        diffrax.ODETerm(rhs),
        solver,
        t0=0.0,
        t1=1e30,
        dt0=None,
        y0=y0,
        args=args,
        stepsize_controller=diffrax.PIDController(rtol=cfg.rtol, atol=cfg.atol),
        event=event,
        max_steps=cfg.max_steps,
        throw=False,
    )


def _binet_y0(ph: Photon, R):
    """Binet initial state (x, v, Phi = 0) with unit v along the photon's spatial direction:
    v = (k_r r_hat + k_perp t_hat)/|.|. Only the ratio dr/(r dphi) = k_r/k_perp enters the
    orbit, and it is taken from the momentum itself: the null condition's
    (dr/dl)^2 = E^2 - h L^2/r^2 cancels for rays near their turning point (at the photon sphere,
    nearly along the circular orbit, it loses everything; docs/physics.md §12)."""
    x = ph.x
    r = jnp.sqrt(jnp.sum(x * x))
    v = ph.k_r * (x / r) + ph.k_perp * ph.tangent
    v = v / jnp.sqrt(jnp.sum(v * v))
    return jnp.concatenate([x, v, jnp.zeros((1,))])


def _ks_start(ph: Photon, R):
    """Kerr-Schild state (x, p, Phi) and the flow's parameter E."""
    return jnp.concatenate([ph.x, ph.p[1:], jnp.zeros((1,))]), {"E": ph.energy}


def _binet_start(ph: Photon, R):
    """Binet state (x, v, Phi) and its constant L^2 = |x cross v|^2."""
    y0 = _binet_y0(ph, R)
    return y0, {"L2": jnp.sum(jnp.cross(y0[0:3], y0[3:6]) ** 2)}


def _ks_residuals(y0, yf, args, ph: Photon, r_obs, r_f, R):
    """|2H| / (E^2 + |p|^2) and the drift of |L| relative to max(|L0|, |E| R)."""
    xf, pf = yf[0:3], yf[3:6]
    Lf = jnp.sqrt(jnp.sum(jnp.cross(xf, pf) ** 2))
    null_res = jnp.abs(2.0 * hamiltonian(xf, pf, ph.energy, R)) / (ph.energy**2 + jnp.sum(pf * pf))
    l_res = jnp.abs(Lf - jnp.sqrt(jnp.sum(ph.ang_mom**2))) / jnp.maximum(
        jnp.sqrt(jnp.sum(ph.ang_mom**2)), jnp.abs(ph.energy) * R
    )
    return null_res, l_res


def _binet_residuals(y0, yf, args, ph: Photon, r_obs, r_f, R):
    """The drift of C = |v|^2 - R L^2/r^3 (the null condition) relative to |v0|^2, and of
    |L| relative to |L0|."""
    xf, v0, vf = yf[0:3], y0[3:6], yf[3:6]
    L2 = args["L2"]
    c0 = jnp.sum(v0 * v0) - R * L2 / r_obs**3
    cf = jnp.sum(vf * vf) - R * L2 / r_f**3
    null_res = jnp.abs(cf - c0) / jnp.sum(v0 * v0)
    Lf = jnp.sqrt(jnp.sum(jnp.cross(xf, vf) ** 2))
    l_res = jnp.abs(Lf - jnp.sqrt(L2)) / jnp.maximum(jnp.sqrt(L2), 1e-300)
    return null_res, l_res


class OdeFormulation(NamedTuple):
    """An ODE formulation of the backward ray: right-hand side, the state's velocity dx/dl,
    its start (photon, R) -> (y0, extra args) and its end-state residuals."""

    rhs: Callable
    velocity: Callable
    start: Callable
    residuals: Callable


ODE_FORMULATIONS = {  # ReferenceConfig.formulation -> its ODE
    "kerr_schild": OdeFormulation(ks_rhs, ks_velocity, _ks_start, _ks_residuals),
    "binet": OdeFormulation(binet_rhs, binet_velocity, _binet_start, _binet_residuals),
}


def elliptic_inputs(ph: Photon, r_obs, b, r_sphere, R):
    """(u0, u_s, b_e, v2) of the elliptic solution for a photon: 1/r of observer and sphere (0
    at infinity), b with inf as 1e300, and (du/dphi)^2 at the observer from the radial
    momentum, the stable form near the photon sphere (docs/physics.md §12); radial rays
    (b < 1e-6 R) swept_angle takes from b. Photons with E = 0 (b infinite: at r = R along the
    horizon's generator) keep the form from b. `reference._orbit.photon_orbit` reads the same."""
    u_s = jnp.where(jnp.isfinite(r_sphere), 1.0 / r_sphere, 0.0)
    b_e = jnp.where(jnp.isfinite(b), b, 1e300)
    u0 = 1.0 / r_obs
    v0 = u0 * ph.k_r / jnp.where(ph.k_perp > 0, ph.k_perp, 1.0)
    v2_b = jnp.maximum(1.0 / (b_e * b_e) - u0 * u0 * (1.0 - R * u0), 0.0)
    v2 = jnp.where(jnp.isfinite(b) & (ph.k_perp > 0), v0 * v0, v2_b)
    return u0, u_s, b_e, v2


def _elliptic_plan(ph: Photon, r_obs, b, r_sphere, R):
    """The elliptic solution's first program (`analytic.swept_plan`): fate and legs."""
    u0, u_s, b_e, v2 = elliptic_inputs(ph, r_obs, b, r_sphere, R)
    return swept_plan(u0, u_s, b_e, ph.outward, R, v2, r_obs)


def _elliptic_finish(ph: Photon, r_obs, status, dphi):
    """The elliptic solution's second program from the swept angle (`analytic.swept_legs`):
    status, landing, dphi, steps and residuals."""
    # A leg that is not finite (a double root on the path: b exactly at b_c, the ray
    # asymptotic to the circular orbit; docs/physics.md §13) never lands: counted with the
    # shadow, HOLE, never a NaN angle.
    lost = (status == Status.SPHERE) & ~jnp.isfinite(dphi)
    status = jnp.where(lost, Status.HOLE, status).astype(jnp.int32)
    dphi = jnp.where(lost, 0.0, dphi)
    r_hat = ph.x / r_obs
    landing = jnp.cos(dphi) * r_hat + jnp.sin(dphi) * ph.tangent
    return status, landing, dphi, jnp.zeros((), jnp.int32), jnp.zeros(()), jnp.zeros(())


def _integrated(form: OdeFormulation, ph: Photon, tetrad, r_obs, b, r_sphere, R, cfg, skip,
                ph_energies=None):  # fmt: skip
    """Status, landing, dphi, steps and residuals by integrating `form` with diffrax. Lanes
    whose fate is already known (skip) run a cheap outward radial ray instead."""
    x = ph.x
    _, r_trig, _ = _radii(r_obs, r_sphere, b, R, cfg)
    dummy = photon(tetrad, x, R, jnp.array([0.0, 0.0, -1.0]), energies=ph_energies)
    ph_run = _tree_where(skip, dummy, ph)
    r_target, _, r_esc = _radii(r_obs, r_sphere, jnp.where(skip, 0.0, b), R, cfg)
    side = jnp.where(r_obs < r_target, 1.0, -1.0)
    args = {"R": R, "r_target": r_target, "r_trig": r_trig, "r_esc": r_esc, "side": side}
    y0, extra = form.start(ph_run, R)
    args.update(extra)
    sol = _solve(form.rhs, form.velocity, y0, args, cfg)
    yf = sol.ys[-1]
    reached, hole, esc = sol.event_mask
    maxed = sol.result == diffrax.RESULTS.max_steps_reached
    status = jnp.select(
        [reached, hole, esc, maxed],
        [Status.SPHERE, Status.HOLE, Status.ESCAPE, Status.MAX_STEPS],
        Status.MAX_STEPS,
    ).astype(jnp.int32)
    xf = yf[0:3]
    rf_ = jnp.sqrt(jnp.sum(xf * xf))
    r_hat_f = xf / rf_
    vel = form.velocity(yf, args)
    t_f = vel - jnp.dot(vel, r_hat_f) * r_hat_f
    t_n = jnp.sqrt(jnp.sum(t_f * t_f))
    t_f = jnp.where(t_n > 0, t_f / jnp.where(t_n > 0, t_n, 1.0), ph.tangent)
    tail = jnp.where(jnp.isfinite(r_sphere), 0.0, _tail(1.0 / rf_, jnp.where(skip, 0.0, b), R))
    landing = jnp.cos(tail) * r_hat_f + jnp.sin(tail) * t_f
    dphi = yf[6] + tail
    steps = sol.stats["num_steps"].astype(jnp.int32)
    null_res, l_res = form.residuals(y0, yf, args, ph_run, r_obs, rf_, R)
    status = jnp.where(skip, Status.HOLE, status).astype(jnp.int32)
    null_res = jnp.where(skip, 0.0, null_res)
    l_res = jnp.where(skip, 0.0, l_res)
    return status, landing, dphi, steps, null_res, l_res


def trace_ray(tetrad, x, direction, R, r_sphere, cfg: ReferenceConfig, energies=None) -> Ray:
    """Trace the backward ray of one rest-space direction to its fate.

    The elliptic formulation is `trace_finish(trace_plan(...))`, which renders run as two
    programs (`analytic.swept_plan`: faster on XLA CPU than one); the ODE formulations integrate
    with diffrax (module doc: the events).

    **Arguments:**

    - `tetrad`: (4, 4) rows (u, e_right, e_up, e_forward) in Kerr-Schild components
      (`scene.tetrad`).
    - `x`: (3,) the observer's position.
    - `direction`: (3,) unit (right, up, forward) components.
    - `R`, `r_sphere`: scalars (r_sphere may be inf).
    - `cfg`: the `ReferenceConfig` (static).
    - `energies`: (4,) the rows' Killing energies (`scene.tetrad_energies`; `photon`), which
      every render passes; None (default): E from g K.

    **Returns:**

    A `Ray` of one ray: `status` () int32, `landing` (3,), the other fields ().
    """
    form = ODE_FORMULATIONS.get(cfg.formulation)
    if form is None:  # "elliptic"
        return trace_finish(trace_plan(tetrad, x, direction, R, r_sphere, energies), R)
    ph, r_obs, other, skip = _start(tetrad, x, direction, R, r_sphere, cfg, energies)
    out = _integrated(form, ph, tetrad, r_obs, ph.impact, r_sphere, R, cfg, skip, energies)
    return _ray(ph, other, *out)


def _start(tetrad, x, direction, R, r_sphere, cfg, energies):
    ph = photon(tetrad, x, R, direction, energies=energies)
    r_obs = jnp.sqrt(jnp.sum(x * x))
    inside = r_obs < R
    other = inside & (ph.energy <= 0)
    _, r_trig, _ = _radii(r_obs, r_sphere, ph.impact, R, cfg)
    skip = other | (~inside & (r_obs < r_trig) & ~ph.outward)  # fates known at the start
    return ph, r_obs, other, skip


class EllipticPlan(NamedTuple):
    """The elliptic formulation's state between its two programs (`trace_plan`)."""

    photon: Photon
    r_obs: jnp.ndarray
    other: jnp.ndarray  # OTHER_UNIVERSE: E <= 0 inside the horizon
    swept: SweptPlan


def trace_plan(tetrad, x, direction, R, r_sphere, energies=None) -> EllipticPlan:
    """The elliptic formulation's first program for one ray: the photon, its fate and the
    legs of its swept angle (arguments as `trace_ray`)."""
    ph, r_obs, other, _ = _start(tetrad, x, direction, R, r_sphere, ReferenceConfig(), energies)
    return EllipticPlan(ph, r_obs, other, _elliptic_plan(ph, r_obs, ph.impact, r_sphere, R))


def trace_finish(plan: EllipticPlan, R) -> Ray:
    """The elliptic formulation's second program: the legs integrated, the landing point."""
    dphi = swept_legs(plan.swept, R)
    out = _elliptic_finish(plan.photon, plan.r_obs, plan.swept.status, dphi)
    return _ray(plan.photon, plan.other, *out)


def trace_finish_legs(plan: EllipticPlan, R):
    """(`trace_finish`'s Ray, the two legs of its swept angle (2,), `analytic.swept_legs`): a
    disk scene's crossings take the anchor angles of their orbit from them where they are the
    same integrals (`reference._disk`)."""
    dphi, legs = swept_legs(plan.swept, R, parts=True)
    out = _elliptic_finish(plan.photon, plan.r_obs, plan.swept.status, dphi)
    return _ray(plan.photon, plan.other, *out), legs


def _ray(ph, other, status, landing, dphi, steps, null_res, l_res) -> Ray:
    status = jnp.where(other, Status.OTHER_UNIVERSE, status).astype(jnp.int32)
    ok = status == Status.SPHERE
    landing = jnp.where(ok, landing, jnp.zeros(3))
    dphi = jnp.where(ok, dphi, 0.0)
    return Ray(
        status=status,
        landing=landing,
        dphi=dphi,
        impact=ph.impact,
        energy=ph.energy,
        steps=steps,
        null_residual=null_res,
        ang_mom_residual=l_res,
    )
