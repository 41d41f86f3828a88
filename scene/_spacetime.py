"""Schwarzschild spacetime. G = c = 1; lengths in units of R (the Schwarzschild radius) unless
stated. Angular coordinates follow the thesis (Def. 1): theta is the *latitude*, phi the
longitude, so a unit vector is (cos th cos ph, cos th sin ph, sin th)."""

import math

import equinox as eqx
import jax.numpy as jnp


def h(r, R):
    """h(r) = 1 - R/r (thesis Def. 1). Positive outside, negative inside the horizon."""
    return 1.0 - R / r


def critical_impact(R):
    """b_c = (3 sqrt 3 / 2) R: rays with smaller impact parameter fall in (photon sphere)."""
    return 1.5 * math.sqrt(3.0) * R


def photon_sphere(R):
    """Radius of the unstable circular photon orbit, 1.5 R."""
    return 1.5 * R


class Schwarzschild(eqx.Module):
    """The spacetime; R is an array (traced), so a sweep over R does not recompile."""

    R: jnp.ndarray = eqx.field(converter=jnp.asarray)

    def __check_init__(self):
        R = float(self.R)
        if not (math.isfinite(R) and R > 0):
            raise ValueError(
                f"spacetime.R must be a finite number > 0, got R={R!r} "
                "(R is the Schwarzschild radius 2M in units G = c = 1)."
            )
