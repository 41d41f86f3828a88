"""Schwarzschild spacetime. G = c = 1; lengths in units of R (the Schwarzschild radius) unless
stated. Angular coordinates follow the thesis (Def. 1): theta is the *latitude*, phi the
longitude, so a unit vector is (cos th cos ph, cos th sin ph, sin th)."""

import math

import equinox as eqx
import jax.numpy as jnp


def h(r, R):
    """h(r) = 1 - R/r (thesis Def. 1). Positive outside, negative inside the horizon.

    Formed as (r - R)/r, good to EPS relative (r - R is exact for r in [R/2, 2R], Sterbenz),
    where 1 - R/r is good to EPS/2 absolute only: 1e-4 relative at r = R (1 + 1e-12), which a
    static observer's tetrad there amplifies into the ray (docs/physics.md §13).

    **Arguments:**

    - `r`: the radius, finite; float or array of any shape.
    - `R`: the Schwarzschild radius; float or array broadcasting with `r`.

    **Returns:**

    h, of the broadcast shape.
    """
    return (r - R) / r


def critical_impact(R):
    """b_c = (3 sqrt 3 / 2) R: rays with smaller impact parameter fall in (photon sphere).

    **Arguments:**

    - `R`: the Schwarzschild radius; float or array.

    **Returns:**

    b_c, of R's type and shape.
    """
    return 1.5 * math.sqrt(3.0) * R


def photon_sphere(R):
    """Radius of the unstable circular photon orbit, 1.5 R.

    **Arguments:**

    - `R`: the Schwarzschild radius; float or array.

    **Returns:**

    1.5 R, of R's type and shape.
    """
    return 1.5 * R


class Schwarzschild(eqx.Module):
    """The spacetime; R is an array (traced), so a sweep over R does not recompile.

    **Fields:**

    - `R`: the Schwarzschild radius 2M (G = c = 1), finite and > 0; scalar array.

    **Raises:**

    ValueError when R is not a finite number > 0.
    """

    R: jnp.ndarray = eqx.field(converter=jnp.asarray)

    def __check_init__(self):
        R = float(self.R)
        if not (math.isfinite(R) and R > 0):
            raise ValueError(
                f"spacetime.R must be a finite number > 0, got R={R!r} "
                "(R is the Schwarzschild radius 2M in units G = c = 1)."
            )


def exact_rounding(site, value, c, magnitude):
    """The default rounding hook of the functions that take `rounding=`: the value as computed.

    (`tetrad_at`, `analytic.swept_angle`, `reference.photon`.) A hook is called at each
    rounding site with the site's name, its value, the roundings c (in units of float64's eps)
    the value took and a thunk of the magnitude they scale with (the sum of the absolute values
    of the terms that formed it); `reference.uncertainty` adds a perturbation there to
    propagate each rounding by autodiff (docs/physics.md §13). Nothing else calls the thunk, so
    without a hook the computation is the plain one.

    **Arguments:**

    - `site`: the rounding site's name (str).
    - `value`: the value computed there; array.
    - `c`: the roundings it took, in eps (a float, or an array broadcasting with `value`).
    - `magnitude`: a thunk returning the magnitude the roundings scale with (not called here).

    **Returns:**

    `value`, unchanged.
    """
    return value
