"""Carlson's symmetric elliptic integral R_F, vectorised in JAX, for complex arguments off the
negative real axis (DLMF 19.16.1, duplication algorithm of Carlson 1995, DLMF 19.36.1).

A fixed number of duplication steps keeps it branch-free under jit/vmap. Each step divides
the spread of the arguments by 4; with the fifth-order series (DLMF 19.36.1) the truncation
error is about (spread/|A|)^6 / 10. `_STEPS` = 30 covers spreads of 4^30 = 1e18 relative to
|A| down to float64 rounding; the test suite checks against scipy.special.elliprf."""

import jax
import jax.numpy as jnp

_STEPS = 30


def rf(x, y, z):
    """R_F(x, y, z) = 1/2 int_0^inf dt / sqrt((t+x)(t+y)(t+z)); complex or real arrays."""
    x, y, z = jnp.broadcast_arrays(x, y, z)

    def step(_, xyz):
        x, y, z = xyz
        sx, sy, sz = jnp.sqrt(x), jnp.sqrt(y), jnp.sqrt(z)
        lam = sx * sy + sx * sz + sy * sz
        return (x + lam) * 0.25, (y + lam) * 0.25, (z + lam) * 0.25

    # A rolled loop: unrolled, XLA's CPU fusion duplicates the shared subexpressions and the
    # compile takes minutes.
    x, y, z = jax.lax.fori_loop(0, _STEPS, step, (x, y, z))
    a = (x + y + z) / 3.0
    dx, dy = 1.0 - x / a, 1.0 - y / a
    dz = -(dx + dy)
    e2 = dx * dy - dz * dz
    e3 = dx * dy * dz
    series = 1.0 - e2 / 10.0 + e3 / 14.0 + e2 * e2 / 24.0 - 3.0 * e2 * e3 / 44.0
    return series / jnp.sqrt(a)
