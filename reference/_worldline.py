"""Exact observer worldlines for the harness to measure the thesis's trajectory integrators
against (thesis §6.4): timelike geodesics in the equatorial form, integrated in proper time
with diffrax at tight tolerance. (Radial fall has the closed-form cycloid: fastpath.fall_exact.)
G = c = 1; lengths and tau in units of R."""

import diffrax
import jax.numpy as jnp
import numpy as np

from ._precision import require_x64


def orbit_exact(r_turn, L, tau, *, R=1.0, rtol=1e-12):
    """(r, phi, dr/dtau) at proper times tau (increasing, from 0) of the geodesic with angular
    momentum L starting at rest in r at r_turn: r'' = -R/(2r^2) + L^2/r^3 - 3RL^2/(2r^4),
    phi' = L/r^2 (the second-order form is regular at turning points)."""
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
