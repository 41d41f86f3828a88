"""Carlson's symmetric elliptic integral R_F, vectorised in JAX, for complex arguments off the
negative real axis (DLMF 19.16.1, duplication algorithm of Carlson 1995, DLMF 19.36.1).

A fixed number of duplication steps keeps it branch-free under jit/vmap. Each step divides
the spread of the arguments by 4; with the fifth-order series (DLMF 19.36.1) the truncation
error is about (spread/|A|)^6 / 10. `_STEPS` = 30 covers spreads of 4^30 = 1e18 relative to
|A| down to float64 rounding; the test suite checks against scipy.special.elliprf.

`rf_pair` is the same algorithm for the arguments the orbit integrals produce (x, y complex
conjugates or both real, z real; docs/physics.md §5): after one complex step it carries
S = x + y, P = x y, D = (x - y)^2 and z, all real, so each later step costs three real square
roots instead of three complex ones (about 5x faster on XLA CPU)."""

import jax
import jax.numpy as jnp

_STEPS = 30


def _series(dxdy, dz):
    """DLMF 19.36.1 through fifth order: e2 = dx dy - dz^2, e3 = dx dy dz."""
    e2 = dxdy - dz * dz
    e3 = dxdy * dz
    return 1.0 - e2 / 10.0 + e3 / 14.0 + e2 * e2 / 24.0 - 3.0 * e2 * e3 / 44.0


def _step(xyz):
    x, y, z = xyz
    sx, sy, sz = jnp.sqrt(x), jnp.sqrt(y), jnp.sqrt(z)
    lam = sx * sy + sx * sz + sy * sz
    return (x + lam) * 0.25, (y + lam) * 0.25, (z + lam) * 0.25


def rf(x, y, z):
    """Carlson's R_F(x, y, z) = 1/2 int_0^inf dt / sqrt((t+x)(t+y)(t+z)), complex or real.

    For complex or real arguments off the negative real axis: a fixed number `_STEPS` = 30 of
    duplication steps (a rolled loop, branch-free under jit/vmap) and the fifth-order series
    (DLMF 19.36.1; module docstring).

    **Arguments:**

    - `x`, `y`, `z`: the three arguments, complex or real arrays of any shapes that broadcast.

    **Returns:**

    R_F, an array of the broadcast shape in the arguments' (promoted) dtype.
    """
    x, y, z = jnp.broadcast_arrays(x, y, z)
    # A rolled loop: unrolled, XLA's CPU fusion duplicates the shared subexpressions and the
    # compile takes minutes.
    x, y, z = jax.lax.fori_loop(0, _STEPS, lambda _, xyz: _step(xyz), (x, y, z))
    a = (x + y + z) / 3.0
    dx, dy = 1.0 - x / a, 1.0 - y / a
    return _series(dx * dy, -(dx + dy)) / jnp.sqrt(a)


# Carlson's stopping rule (DLMF 19.36.1 with Carlson 1995): after n steps the series' relative
# error is below r once 4^-n Q < |A_n|, Q = (3 r)^(-1/6) max |A_0 - x_i|. r = eps / 4.
_Q_FACTOR = (3.0 * 2.0**-54) ** (-1.0 / 6.0)


def _steps_until_converged(step, c):
    """rf_pair's real duplication steps from c = (S, P, D, z), each element frozen once it
    meets Carlson's criterion (at most `_STEPS` - 1 steps, the fixed count's): on the orbit
    integrals' arguments ~6-12 steps instead of 29, the same value to rounding
    (tests/test_reference.py). Under vmap or on arrays the loop runs as long as its slowest
    element."""
    S, P, D, z = c
    a0 = (S + z) / 3.0
    # max |A - x_i| over x, y = S/2 +- sqrt(D)/2 and z
    spread = jnp.maximum(jnp.abs(a0 - z), jnp.abs(a0 - 0.5 * S) + 0.5 * jnp.sqrt(jnp.abs(D)))
    q = _Q_FACTOR * spread

    def done(n, c):
        S, _, _, z = c
        return jnp.ldexp(q, -2 * n) < jnp.abs((S + z) / 3.0)

    def cond(carry):
        n, c = carry
        return (n < _STEPS - 1) & jnp.any(~done(n, c))

    def body(carry):
        n, c = carry
        new = step(n, c)
        keep = done(n, c)
        return n + 1, tuple(jnp.where(keep, a, b) for a, b in zip(c, new, strict=True))

    _, c = jax.lax.while_loop(cond, body, (jnp.zeros((), jnp.int32), c))
    return c


def rf_pair(x, y, z, adaptive=False):
    """R_F(x, y, z), real, for x, y complex conjugates (or both real >= 0) and z real >= 0.

    None of the arguments on the negative real axis; complex arrays in, real out.

    The first duplication step is complex. Afterwards Re x >= 0 (lambda >= |x| >= -Re x), and
    the step acts on the real symmetric functions S = x + y, P = x y, D = (x - y)^2 and z:
    sqrt(x) sqrt(y) = sqrt(P), sqrt(x) + sqrt(y) = sqrt(S + 2 sqrt(P)), so

        lambda = sqrt(P) + sqrt(S + 2 sqrt(P)) sqrt(z),   S' = (S + 2 lambda)/4,
        P' = (P + lambda S + lambda^2)/16,   D' = D/16,   z' = (z + lambda)/4,

    every term non-negative (no cancellation). At the end A = (S + z)/3, dz = (S - 2z)/(3A)
    and dx dy = (A - x)(A - y)/A^2 = ((2z - S)^2/36 - D/4)/A^2 (x, y = S/2 +- sqrt(D)/2).

    **Arguments:**

    - `x`, `y`: complex conjugates (or both real >= 0), complex arrays.
    - `z`: real >= 0 (a real array, or a complex one with zero imaginary part).
    - `adaptive`: if True, each element stops its duplication at Carlson's criterion
      (`_steps_until_converged`) instead of after the fixed `_STEPS`; not
      reverse-differentiable (a while loop). Default False.

    All three broadcast.

    **Returns:**

    R_F, a real (float64) array of the broadcast shape.
    """
    x, y, z = jnp.broadcast_arrays(x, y, z)
    x, y, z = _step((x, y, z))
    S, P, D = jnp.real(x + y), jnp.real(x * y), jnp.real((x - y) * (x - y))
    z = jnp.real(z)

    def step(_, c):
        S, P, D, z = c
        sp = jnp.sqrt(P)
        lam = sp + jnp.sqrt(S + 2.0 * sp) * jnp.sqrt(z)
        return (S + 2.0 * lam) * 0.25, (P + lam * (S + lam)) * 0.0625, D * 0.0625, (z + lam) * 0.25

    if adaptive:
        S, P, D, z = _steps_until_converged(step, (S, P, D, z))
    else:
        S, P, D, z = jax.lax.fori_loop(1, _STEPS, step, (S, P, D, z))
    a = (S + z) / 3.0
    dz = (S - 2.0 * z) / (3.0 * a)
    h = 2.0 * z - S
    dxdy = (h * h / 36.0 - D / 4.0) / (a * a)
    return _series(dxdy, dz) / jnp.sqrt(a)
