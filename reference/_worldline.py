"""Exact observer worldlines for the harness to measure the thesis's trajectory integrators
against (thesis §6.4): timelike geodesics in the equatorial form, integrated in proper time
with diffrax at tight tolerance. (Radial fall has the closed-form cycloid: fastpath.fall_exact.)
G = c = 1; lengths and tau in units of R."""

import diffrax
import jax.numpy as jnp
import numpy as np

from ._precision import require_x64


def orbit_exact(r_turn, L, tau, *, R=1.0, rtol=1e-12):
    """The exact timelike geodesic from rest in r at r_turn with angular momentum L.

    r'' = -R/(2r^2) + L^2/r^3 - 3RL^2/(2r^4), phi' = L/r^2 (the second-order form is regular at
    turning points), integrated in proper time with diffrax Dopri8 at rtol = atol = `rtol`.

    **Arguments:**

    - `r_turn`: the starting radius (at rest in r there).
    - `L`: the specific angular momentum.
    - `tau`: (n,) proper times, increasing, from >= 0.
    - `R` (keyword-only): the horizon radius (default 1.0).
    - `rtol` (keyword-only): the solver's tolerance (default 1e-12).

    **Returns:**

    A tuple `(r, phi, dr_dtau)` of (n,) float64 numpy arrays at the times `tau`.

    **Raises:**

    - `ValueError` unless `tau` is a 1-D increasing array starting at >= 0.
    - `RuntimeError` unless JAX runs in float64 (`require_x64`).
    """
    require_x64()
    tau = np.asarray(tau, float)
    if tau.ndim != 1 or tau.size < 1 or tau[0] < 0 or np.any(np.diff(tau) <= 0):
        raise ValueError("tau must be a 1-D increasing array starting at >= 0.")

    def rhs(t, y, args):
        r, v, _ = y
        return jnp.stack([v, -R / (2 * r**2) + L * L / r**3 - 1.5 * R * L * L / r**4, L / r**2])

    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(rhs),
        diffrax.Dopri8(),
        t0=0.0,
        t1=float(tau[-1]),
        dt0=None,
        y0=jnp.array([float(r_turn), 0.0, 0.0]),
        saveat=diffrax.SaveAt(ts=jnp.asarray(tau)),
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=rtol),
        max_steps=1_000_000,
    )
    ys = np.asarray(sol.ys)
    return ys[:, 0], ys[:, 2], ys[:, 1]


def orbit_u(phi, u0, du0, *, R=1.0, rtol=1e-13, u_min=0.0, u_max=None):
    """The exact photon orbit u(phi) = 1/r of the thesis's orbit equation (4.1).

    u'' + u = (3/2) R u^2 from u(0) = u0, u'(0) = du0, by diffrax Dopri8 at rtol = atol = `rtol`
    (1e-13 by default): the truth the thesis's fixed-step schemes are measured against
    (Fig. 4.2). The solve stops where u leaves [u_min, u_max].

    **Arguments:**

    - `phi`: (n,) angles, increasing, from >= 0.
    - `u0`, `du0`: u and du/dphi at phi = 0 (finite).
    - `R` (keyword-only): the horizon radius (finite; default 1.0).
    - `rtol` (keyword-only): the solver's tolerance (default 1e-13).
    - `u_min` (keyword-only): the lower end of the solve's range of u (default 0.0).
    - `u_max` (keyword-only): its upper end; None (default): 2/R (past the horizon u diverges
      in finite phi).

    **Returns:**

    u at the angles `phi`, a (n,) float64 numpy array; NaN at angles beyond the stop.

    **Raises:**

    - `ValueError` unless `phi` is a 1-D increasing array starting at >= 0 and u0, du0, R are
      finite.
    - `RuntimeError` unless JAX runs in float64 (`require_x64`).
    """
    require_x64()
    phi = np.asarray(phi, float)
    if phi.ndim != 1 or phi.size < 1 or phi[0] < 0 or np.any(np.diff(phi) <= 0):
        raise ValueError("phi must be a 1-D increasing array starting at >= 0.")
    for name, v in (("u0", u0), ("du0", du0), ("R", R)):
        if not np.isfinite(v):
            raise ValueError(f"{name} must be finite, got {v!r}.")

    u_max = 2.0 / R if u_max is None else float(u_max)

    def rhs(t, y, args):
        return jnp.stack([y[1], -y[0] + 1.5 * R * y[0] ** 2])

    def leave(t, y, args, **kwargs):
        return (y[0] > u_max) | (y[0] < u_min)

    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(rhs),
        diffrax.Dopri8(),
        t0=0.0,
        t1=float(phi[-1]),
        dt0=None,
        y0=jnp.array([float(u0), float(du0)]),
        saveat=diffrax.SaveAt(ts=jnp.asarray(phi)),
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=rtol),
        event=diffrax.Event(leave),
        max_steps=1_000_000,
    )
    u = np.asarray(sol.ys[:, 0])
    return np.where(np.isfinite(u), u, np.nan)  # diffrax fills angles after the stop with inf
