"""The bands of a face-on far observer's image in the impact parameter b (Gralla, Holz & Wald
2019, PRD 100, 024018): n(b) = phi_total(b) / 2 pi, the backward ray's total swept angle from
infinity to the horizon (b < b_c) or back to infinity (b > b_c), counts the crossings of an
equatorial disk that reaches the horizon (a crossing at every phi = pi/2 + k pi seen from the
pole). docs/physics.md §18. G = c = 1; lengths in units of R = 2M."""

import functools as ft
import math

import jax
import jax.numpy as jnp
import numpy as np
from scipy.optimize import brentq

from analytic import orbit_leg, roots
from scene import critical_impact

from ._precision import require_x64


def total_swept(b, R=1.0):
    """The total swept angle phi_total(b) of the backward ray from infinity.

    2 int_0^{u2} du / sqrt(P) for b > b_c (periapsis u2, back to infinity), int_0^{1/R} du /
    sqrt(P) for b < b_c (to the horizon), P = R u^3 - u^2 + 1/b^2, Carlson's R_F on the
    roots of `analytic.roots` (the observer at u = 0 itself: the roots are the x_i of the
    legs). n(b) = phi_total(b) / 2 pi counts the crossings of an equatorial disk (module doc).

    **Arguments:**

    - `b`: impact parameters (units of R), any shape (a scalar gives shape `()`).
    - `R`: the horizon radius (default 1.0).

    **Returns:**

    phi_total (rad) as a numpy float64 array of the shape of `b`.

    **Raises:**

    - `RuntimeError` unless JAX runs in float64 (`require_x64`).
    """
    require_x64()
    return np.asarray(_total_swept(jnp.asarray(b, jnp.float64), float(R)))


@ft.partial(jax.jit, static_argnames=("R",))
def _total_swept(b, R):
    rts, real = roots(b, R)
    x2 = jnp.real(rts[1])
    zero = jnp.zeros_like(b)
    hi = jnp.where(real, x2, 1.0 / R)
    s23 = jnp.where(real, -1.0, 1.0)
    leg = orbit_leg(zero, hi, rts, (1.0, s23, s23), R)
    return jnp.where(real, 2.0 * leg, leg)


def _edge(n, lo, hi, R):
    return brentq(lambda b: float(total_swept(b, R)) / (2 * math.pi) - n, lo, hi,
                  xtol=1e-15 * R, rtol=4 * np.finfo(float).eps, maxiter=200)  # fmt: skip


def ghw_bands(R=1.0):
    """The edges in b of Gralla, Holz & Wald 2019's bands for a face-on far observer.

    The edges (units of R; b/M = 2 b/R) for a disk reaching the horizon, where n(b) =
    phi_total/2 pi crosses 1/4 (the lensed horizon's edge), 3/4 and 5/4 on each side of b_c,
    each by Brent's method on `total_swept` to float64's resolution (n is monotone on each
    side of b_c: increasing below, decreasing above). Direct image: n < 3/4; lensing ring:
    3/4 < n < 5/4; photon ring: n > 5/4.

    **Arguments:**

    - `R`: the horizon radius (default 1.0).

    **Returns:**

    A dict of Python floats (units of R) with the keys "b_c", "n=1/4", "n=3/4 below b_c",
    "n=5/4 below b_c", "n=5/4 above b_c" and "n=3/4 above b_c".
    """
    bc = critical_impact(R)
    d = 1e-9 * R
    return {
        "b_c": bc,
        "n=1/4": _edge(0.25, 0.5 * R, bc - d, R),
        "n=3/4 below b_c": _edge(0.75, 0.5 * R, bc - d, R),
        "n=5/4 below b_c": _edge(1.25, 2.5 * R, bc - d, R),
        "n=5/4 above b_c": _edge(1.25, bc + d, 2.75 * R, R),
        "n=3/4 above b_c": _edge(0.75, bc + d, 5.0 * R, R),
    }
