"""Observer trajectories (thesis §6): central free fall from rest at r_start, integrated as
the thesis does with Verlet on r'' = -R / (2 r^2) in proper time, one state per frame, and
the exact cycloid for the harness to measure the integrator's drift against (§6.2); the
controlled fall (§6.3); free fall with angular momentum by the thesis's RK4 scheme (§6.4),
whose exact worldline is `reference.orbit_exact`.
G = c = 1; lengths in units of R; tau in units of R."""

import math

import numpy as np

import scene as sc


def fall_verlet(r_start, dtau, n_frames, *, R=1.0):
    """Central free fall from rest at r_start by velocity Verlet (thesis §6.2), one state a frame.

    r'' = -R / (2 r^2) in proper time, at tau = k dtau, k = 0..n_frames-1. Frames after the
    singularity would be reached are cut: the simulation ends there.

    **Arguments:**

    - `r_start`: the radius of rest, finite and > R.
    - `dtau`: the proper-time step, finite and > 0.
    - `n_frames`: the number of frames, an integer >= 1.
    - `R` (keyword-only): the horizon radius (default 1.0).

    **Returns:**

    A tuple `(r, dr_dtau)` of (m,) float64 numpy arrays, m <= n_frames.

    **Raises:**

    - `ValueError` for arguments outside the ranges above.
    """
    r_start, dtau, R = float(r_start), float(dtau), float(R)
    if not (math.isfinite(r_start) and r_start > R):
        raise ValueError(f"r_start must be finite and > R = {R}, got {r_start!r}.")
    if not (math.isfinite(dtau) and dtau > 0):
        raise ValueError(f"dtau must be finite and > 0, got {dtau!r}.")
    if isinstance(n_frames, bool) or not isinstance(n_frames, int) or n_frames < 1:
        raise ValueError(f"n_frames must be an integer >= 1, got {n_frames!r}.")
    r, v = [r_start], [0.0]
    for _ in range(n_frames - 1):
        a0 = -R / (2 * r[-1] ** 2)
        r1 = r[-1] + dtau * v[-1] + 0.5 * dtau * dtau * a0
        if not r1 > 0:
            break
        v.append(v[-1] + 0.5 * dtau * (a0 - R / (2 * r1**2)))
        r.append(r1)
    return np.array(r), np.array(v)


def fall_exact(r_start, tau, *, R=1.0):
    """Exact radial fall from rest: the cycloid.

    r = (r_start/2)(1 + cos eta), tau = sqrt(r_start^3/(4R)) (eta + sin eta) (M = R/2), eta
    found by Newton (tau is increasing in eta on [0, pi], d tau/d eta = sqrt(r0^3/4R)(1 + cos
    eta) >= 0). Valid for tau up to the crunch tau_c = pi sqrt(r_start^3/(4R)).

    **Arguments:**

    - `r_start`: the radius of rest.
    - `tau`: proper times, any shape, in [0, tau_c].
    - `R` (keyword-only): the horizon radius (default 1.0).

    **Returns:**

    r at the times `tau`: a float64 numpy array of tau's shape.

    **Raises:**

    - `ValueError` unless every tau lies in [0, tau_c].
    """
    tau = np.asarray(tau, float)
    k = math.sqrt(r_start**3 / (4 * R))
    if np.any(tau < 0) or np.any(tau > math.pi * k):
        raise ValueError(f"tau must lie in [0, pi sqrt(r_start^3/(4R))] = [0, {math.pi * k}].")
    x = tau / k
    eta = np.clip(x / 2, 0, math.pi)  # eta + sin eta ~ 2 eta at small eta
    for _ in range(60):
        f = eta + np.sin(eta) - x
        eta = np.clip(eta - f / np.maximum(1 + np.cos(eta), 1e-300), 0, math.pi)
    return 0.5 * r_start * (1 + np.cos(eta))


def controlled_fall(radii, r_start, *, theta=0.0, phi=0.0, R=1.0):
    """The observers of the thesis's controlled fall (§6.3), one per frame.

    The user moves freely; at each radius the observer is the one falling from rest at r_start
    passing there (energy sqrt(h(r_start))), and the canonic observer at and above r_start (a
    continuous transition: both are at rest at r_start).

    **Arguments:**

    - `radii`: the frames' radii, a scalar or any shape (flattened in order).
    - `r_start`: the radius of rest.
    - `theta`, `phi` (keyword-only): the observers' latitude and longitude (default 0.0).
    - `R` (keyword-only): the horizon radius (default 1.0).

    **Returns:**

    A list of `scene.Observer`, one per radius.
    """
    out = []
    for r in np.atleast_1d(np.asarray(radii, float)):
        if r >= r_start:
            out.append(sc.canonic(float(r), theta, phi, R=R))
        else:
            out.append(sc.fall(float(r), r_start, theta, phi, R=R))
    return out


def _orbit_rhs(u, R, L):
    """Thesis (6.4.2): u'' = -u + R/(2 L^2) + (3/2) R u^2 (timelike orbit, u = 1/r)."""
    return -u + R / (2.0 * L * L) + 1.5 * R * u * u


def _rk4(u, v, h, R, L):
    k1u, k1v = v, _orbit_rhs(u, R, L)
    k2u, k2v = v + 0.5 * h * k1v, _orbit_rhs(u + 0.5 * h * k1u, R, L)
    k3u, k3v = v + 0.5 * h * k2v, _orbit_rhs(u + 0.5 * h * k2u, R, L)
    k4u, k4v = v + h * k3v, _orbit_rhs(u + h * k3u, R, L)
    return (
        u + h / 6 * (k1u + 2 * k2u + 2 * k3u + k4u),
        v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v),
    )


def orbit_rk4(r_turn, L, dtau, n_frames, *, R=1.0):
    """Free fall with angular momentum L by the thesis's scheme (§6.4), one state a frame.

    From rest in r at r_turn, one state per proper-time step dtau. Per frame: dphi0 = L u^2
    dtau (Euler, from r^2 phi' = L), one RK4 step of (6.4.2) of size dphi0 gives u_trial, dphi1
    = L dtau (u^2 + u_trial^2)/2 (trapezoid), and the RK4 step of size dphi1 is kept. Cut before
    r would reach 0 (the thesis's end). The exact worldline is `reference.orbit_exact`.

    **Arguments:**

    - `r_turn`: the starting radius, finite and > R.
    - `L`: the specific angular momentum, finite and > 0.
    - `dtau`: the proper-time step, finite and > 0.
    - `n_frames`: the number of frames, an integer >= 1.
    - `R` (keyword-only): the horizon radius (default 1.0).

    **Returns:**

    A tuple `(r, phi, dr_dtau)` of (m,) float64 numpy arrays, m <= n_frames, phi the orbital
    angle from the start.

    **Raises:**

    - `ValueError` for arguments outside the ranges above.
    """
    r_turn, L, dtau, R = float(r_turn), float(L), float(dtau), float(R)
    if not (math.isfinite(r_turn) and r_turn > R):
        raise ValueError(f"r_turn must be finite and > R = {R}, got {r_turn!r}.")
    if not (math.isfinite(L) and L > 0):
        raise ValueError(f"L must be finite and > 0, got {L!r}.")
    if not (math.isfinite(dtau) and dtau > 0):
        raise ValueError(f"dtau must be finite and > 0, got {dtau!r}.")
    if isinstance(n_frames, bool) or not isinstance(n_frames, int) or n_frames < 1:
        raise ValueError(f"n_frames must be an integer >= 1, got {n_frames!r}.")
    u, v, ph = 1.0 / r_turn, 0.0, 0.0
    radii, phis, vrs = [r_turn], [0.0], [0.0]
    for _ in range(n_frames - 1):
        d0 = L * u * u * dtau
        ut, _ = _rk4(u, v, d0, R, L)
        d1 = 0.5 * L * dtau * (u * u + ut * ut)
        u1, v1 = _rk4(u, v, d1, R, L)
        if not (u1 > 0 and math.isfinite(u1)) or u1 > 1e6 / R:
            break
        u, v, ph = u1, v1, ph + d1
        radii.append(1.0 / u)
        phis.append(ph)
        vrs.append(-L * v)  # dr/dtau = -(1/u^2) u' dphi/dtau = -L u'
    return np.array(radii), np.array(phis), np.array(vrs)


def orbit_observer(r, phi, dr_dtau, L, zeta, *, R=1.0):
    """The observer of one `orbit_rk4` (or exact) state.

    In the plane through the x axis inclined by zeta (`scene.orbit_state`: u^v from the state's
    own energy, so a drifted integrator state is still a valid observer). Accepted by both
    renderers.

    **Arguments:**

    - `r`, `phi`, `dr_dtau`: the state's radius, orbital angle and dr/dtau.
    - `L`: the specific angular momentum.
    - `zeta`: the inclination of the orbit's plane.
    - `R` (keyword-only): the horizon radius (default 1.0).

    **Returns:**

    A `scene.Observer`.
    """
    return sc.orbit_state(r, phi, zeta, dr_dtau, L, R=R)
