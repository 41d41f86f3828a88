"""The disk's Newton gate, measured (issue 31): per first crossing, the closed form's rounding
bound against its actual error (docs/performance.md, "fifth session";
`benchmarks.bench.disk_gate`). G = c = 1; lengths in units of R."""

import jax
import jax.numpy as jnp
import numpy as np

import scene as sc
from analytic import x_clamp, x_ends, x_newton

from ._disk import _sky_disk_plan
from ._orbit import batch_angles, batch_closed
from ._precision import require_x64

_EPS = float(np.finfo(np.float64).eps)


def first_crossing_errors(scene: sc.Scene):
    """(actual, bound) of each pixel's first crossing of the disk's plane, in eps |u|.

    bound is the closed form's rounding bound (`analytic.closed_error`), which a render's gate
    compares with 8 eps |u| to decide the Newton step (`reference._disk`). actual is the
    closed form's distance from x after two Newton steps.

    Only the crossings the closed form decides are kept: not the nearly radial rays, not those
    at or past the ray's end, and not where either value is not finite. The whole frame runs
    as one program: for frames up to ~1e5 pixels.

    **Arguments:**

    - `scene`: a `scene.Scene` with a disk (camera H x W pixels).

    **Returns:**

    `(actual, bound)`: two (m,) float64 numpy arrays, m <= H W.

    **Raises:**

    - `ValueError` for a scene without a disk.
    - `RuntimeError` unless JAX runs in float64 (`require_x64`).
    """
    require_x64()
    if scene.disk is None:
        raise ValueError("first_crossing_errors needs a scene with a disk ([disk] table).")
    dirs = sc.pixel_directions(scene.camera, jnp.float64).reshape(-1, 3)
    tetrad, energies = sc.tetrad(scene.observer), sc.tetrad_energies(scene.observer)
    x, R = scene.observer.position(), scene.R
    _, (plan, phis, *_), _ = _sky_disk_plan(tetrad, x, R, scene.r_sphere, energies, dirs, 1)
    # the closed form and its bound as the disk's own chain computes them (its programs)
    orb, xk, apsi, err = batch_closed(plan, batch_angles(plan, R), phis, True)
    actual, bound, ok = (np.asarray(v) for v in _errors(orb, xk, apsi, err, phis, x, R))
    return actual[ok], bound[ok]


@jax.jit
def _errors(orb, xk, apsi, err, phis, x, R):
    """(actual, bound, kept) (1, n) of `first_crossing_errors` from the closed form's x, |psi|
    and bound: the clamp (exact), the reference x by two Newton steps, in one program."""
    xc = x_clamp(orb, xk)
    xn = x_newton(orb, x_newton(orb, xc, apsi, R, True), apsi, R, True)
    closed, truth = x_ends(orb, phis, xc), x_ends(orb, phis, xn)
    u = 1.0 / jnp.sqrt(jnp.sum(x * x)) + truth
    ended = orb.small | (phis >= orb.phi_end)
    ok = jnp.isfinite(closed) & jnp.isfinite(u) & jnp.isfinite(err) & ~ended
    return jnp.abs(closed - truth) / (_EPS * jnp.abs(u)), err / (_EPS * jnp.abs(u)), ok
