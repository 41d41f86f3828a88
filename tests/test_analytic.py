"""The exact solution both renderers share (`analytic`): the one status tree, and that every
caller of it decides the same statuses."""

import itertools
import math

import jax
import jax.numpy as jnp
import numpy as np

import analytic
from scene import Status

S, H, X = Status.SPHERE, Status.HOLE, Status.ESCAPE


def _documented(outward, real, inner, out, in_, below_peri, beyond_apo):
    """The table of docs/physics.md §5, written out case by case."""
    if not real:
        return (S if out else X) if outward else (S if in_ else H)
    if not inner:
        return (S if out else X) if outward else (S if below_peri else X)
    if outward:
        return S if in_ or (out and beyond_apo) else H
    return S if in_ else H


def test_fate_is_the_documented_table():
    """Every combination of the seven predicates (with the sphere on exactly one side of the
    observer, the only case a valid scene has)."""
    combos = [
        c for c in itertools.product((False, True), repeat=7) if c[3] != c[4]
    ]  # sphere_out xor sphere_in
    got = np.asarray(analytic.fate(*(jnp.asarray([c[i] for c in combos]) for i in range(7))))
    want = [_documented(*c) for c in combos]
    np.testing.assert_array_equal(got, want)
    assert got.dtype == np.int32


def test_capture_status_is_the_swept_angles_status():
    """capture_status (the thesis's table) and swept_angle (the elliptic reference, the sigma
    table's nodes, the "exact" variant) decide identically, for every observer region, both
    directions, spheres inside and outside, and impact parameters on both sides of b_c. Only
    impact parameters a ray at u_obs can have: (du/dphi)^2 = 1/b^2 - u^2 (1 - R u) > 0 there
    (for the others the observer is put at a turning point, and at the photon sphere that is
    a double root, whose reality each compiled program's rounding decides; this test compares
    an eager and a jitted one). b = b_c itself is left out for the same reason; 1e-12 from it
    the sign of the pair's discriminant is certain (~ (b - b_c)/b_c against rounding
    ~ 1e-16)."""
    bc = 1.5 * math.sqrt(3.0)
    b_all = np.concatenate(
        [np.geomspace(1e-8, 1e8, 400), bc * (1 + np.array([-1e-12, -1e-6, 1e-6, 1e-12]))]
    )
    # every case in one array: one compiled swept_angle and one eager capture_status, not a
    # compile per observer's count of admissible b (the statuses are elementwise)
    cols = []
    for u_obs in (1e-4, 0.02, 0.3, 0.66, 2 / 3, 0.67, 0.9, 1.0, 1.5, 10.0):
        b = b_all[1 / b_all**2 - u_obs**2 * (1 - u_obs) > 0]
        for u_s in (0.0, 0.01, 0.5, 0.8, 2.0):
            if u_s == u_obs:
                continue
            for outward in (False, True):
                cols.append(np.stack(np.broadcast_arrays(u_obs, u_s, b, float(outward))))
    u_obs, u_s, b, outward = np.concatenate(cols, axis=1)
    args = (jnp.asarray(u_obs), jnp.asarray(u_s), jnp.asarray(b), jnp.asarray(outward > 0.5))
    st, _ = jax.jit(analytic.swept_angle, static_argnums=4)(*args, 1.0)
    cs = analytic.capture_status(*args, 1.0)
    np.testing.assert_array_equal(np.asarray(cs), np.asarray(st))
    cases = b.size
    assert cases > 10_000
