"""The closed forms of the frequency ratio g and the fast path's rounding bound on it, shared
by tests/test_shift.py and tests/test_stress.py (docs/physics.md §16)."""

import math

import jax.numpy as jnp
import numpy as np

import scene as sc
from fastpath import _shift as fshift
from fastpath._psi import relative_velocity

EPS64 = float(np.finfo(np.float64).eps)
EPS32 = float(np.finfo(np.float32).eps)


def closed_form(s):
    """g per pixel in closed form (docs/physics.md §16) and, per pixel, the magnitude its own
    evaluation rounds on relative to g (for the bound): radial observers sqrt(h_s) /
    (E_o (1 - d_f) + d_f (E_o - |u_r|)) with E_o - |u_r| = h / (E_o + |u_r|) (no
    cancellation, across r = R too); others outside the horizon sqrt(h_s / h) /
    (gamma (1 - beta . d)) with beta relative to the static observer."""
    o = s.observer
    r, R = float(o.r), float(o.R)
    rs = float(s.r_sphere)
    hs = 1.0 if math.isinf(rs) else 1.0 - R / rs
    d = np.asarray(sc.pixel_directions(s.camera, jnp.float64))
    if o.radial:
        u = np.asarray(o.u)
        h = (r - R) / r
        E = h * u[0] - u[1]
        ur = abs(u[1])
        df = d[..., 2]
        den = E * (1.0 - df) + df * h / (E + ur)
        return np.sqrt(hs) / den
    assert r > R
    beta = np.asarray(relative_velocity(o.r, o.u, o.R))
    gamma = 1.0 / math.sqrt(1.0 - beta @ beta)
    return np.sqrt(hs / (1.0 - R / r)) / (gamma * (1.0 - d @ beta))


def sigma_bound(s, dt):
    """Per pixel, the relative rounding bound of the sigma/exact g in dt: n E = x a + y b + c -
    (n - 1) d from coefficients cast to dt (eps/2 each) and the pixel's NDC in dt (eps/2
    relative, moving each term by as much), four roundings of the sum, then sqrt(h_s) (1 +
    m) / (n E): three more roundings; eps (3 S / |n E| + 3), S the sum of the terms'
    magnitudes."""
    o = s.observer
    ec = fshift.energy_coefficients(o, s.camera, s.r_sphere, jnp.float64, o.radial)
    x1, y1 = sc.ndc_axes(s.camera, jnp.float64)
    X, Y = np.asarray(x1)[None, :], np.asarray(y1)[:, None]
    q = X * X + Y * Y
    m = q / (np.sqrt(q + 1) + 1)
    a, b, c, d = (float(v) for v in (ec.a, ec.b, ec.c, ec.d))
    S = np.abs(X * a) + np.abs(Y * b) + abs(c) + np.abs(m * d)
    ne = X * a + Y * b + c - m * d
    return float(np.finfo(dt).eps) * (3.0 * S / np.abs(ne) + 3.0)
