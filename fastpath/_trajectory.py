"""Observer trajectories (thesis §6.2): central free fall from rest at r_start, integrated as
the thesis does with Verlet on r'' = -R / (2 r^2) in proper time, one state per frame; and
the exact cycloid for the harness to measure the integrator's drift against.
G = c = 1; lengths in units of R; tau in units of R."""

import math

import numpy as np


def fall_verlet(r_start, dtau, n_frames, *, R=1.0):
    """Radii and dr/dtau at tau = k dtau, k = 0..n_frames-1 (velocity Verlet, thesis §6.2).
    Frames after the singularity would be reached are cut: the simulation ends there."""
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
    """Exact radial fall from rest: r = (r_start/2)(1 + cos eta), tau = sqrt(r_start^3/(4R))
    (eta + sin eta) (the cycloid, M = R/2), eta found by Newton (tau is increasing in eta on
    [0, pi], d tau/d eta = sqrt(r0^3/4R)(1 + cos eta) >= 0). Valid for tau up to the crunch
    tau_c = pi sqrt(r_start^3/(4R))."""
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
