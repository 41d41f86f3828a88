"""Jacobi's elliptic functions sn, cn, dn of a real argument, vectorised in JAX, from the
complementary parameter m1 = k'^2 = 1 - m (DLMF 22.20.ii: the arithmetic-geometric mean and
the descending recursion of the amplitude).

The orbits of `analytic._radius` need them with k -> 1 (rays near the critical one, whose
turning points nearly coincide): k'^2 is then a small number known to full relative accuracy
from a difference of roots, and the mean starts from b0 = k' itself, so that nothing is lost
by forming 1 - m. The mean runs a fixed number of steps (branch-free under jit/vmap): it
converges quadratically once b_n/a_n is O(1), which from k' = 1e-300 takes ~10 halvings of
log(a/b) and then ~5 quadratic steps; `_STEPS` = 16 covers k' down to the smallest normal
double.

The mean depends on m alone (`agm`: once per ray, shared by all of a ray's arguments z) and
the descent on z (`descend`). A descent step whose ratio c_n/a_n is below `_NEGLIGIBLE` =
2^-55 is an exact halving: |arcsin((c_n/a_n) sin phi)| <= 2^-55 |phi| (1 + 2^-52) is under
half an ulp of phi, so phi + arcsin(...) rounds to phi. The descent therefore starts at the
last step N whose ratio is not negligible, from phi_N = 2^N a_16 z (the exact image of
2^16 a_16 z after 16 - N exact halvings), and takes N steps instead of 16: the same numbers,
bit for bit (tests/test_radius.py checks it), in ~6 steps for most rays (c_n/a_n falls as
its square: 0.5, 0.06, 1e-3, 3e-7, 2e-14, 1e-28 from k' = 0.3), all 16 only near the critical
ray. Under vmap the descent loops as long as the slowest ray of a batch needs.

Accuracy: the amplitude am(z) is found to a few eps relative; sn, cn and dn then carry an
absolute error of a few eps, so where cn or dn is small (z near an odd multiple of K) their
relative error grows as eps/|cn|, eps/|dn|. `analytic._radius` follows the closed forms with
one Newton step on the exact swept angle, which removes that loss."""

from typing import NamedTuple

import jax
import jax.numpy as jnp

from ._roots import _EPS

_STEPS = 16
_NEGLIGIBLE = 2.0**-55


class Mean(NamedTuple):
    """The arithmetic-geometric mean of a parameter (`agm`): a_16, the ratios c_n/a_n
    (n = 1 .. 16, last axis), the number of descent steps N (the ratios from N + 1 on are
    below `_NEGLIGIBLE`) and m1 itself."""

    a: jnp.ndarray
    ratios: jnp.ndarray
    steps: jnp.ndarray
    m1: jnp.ndarray


def agm(m1) -> Mean:
    """The `Mean` of m = 1 - m1, 0 <= m1 <= 1 (m1 = k'^2, given accurately): a0 = 1, b0 = k',
    c0 = k; a_{n+1} = (a_n + b_n)/2, b_{n+1} = sqrt(a_n b_n), c_{n+1} = c_n^2 / (4 a_{n+1})
    (the cancellation-free form of (a_n - b_n)/2). Arrays of any shape."""
    m1 = jnp.clip(jnp.asarray(m1, jnp.float64), 0.0, 1.0)
    b0 = jnp.sqrt(jnp.maximum(m1, 1e-300))  # k' = 0 exactly (sn = tanh) as the smallest k'
    c0 = jnp.sqrt(1.0 - m1)

    def mean(carry, _):
        a, b, c = carry
        a1 = 0.5 * (a + b)
        b1 = jnp.sqrt(a * b)
        c1 = c * c / (4.0 * a1)
        return (a1, b1, c1), c1 / a1

    (aN, _, _), ratios = jax.lax.scan(mean, (jnp.ones_like(m1), b0, c0), None, length=_STEPS)
    ratios = jnp.moveaxis(ratios, 0, -1)
    steps = jnp.sum(ratios >= _NEGLIGIBLE, axis=-1).astype(jnp.int32)  # the ratios decrease
    return Mean(aN, ratios, steps, m1)


def descend(z, mean: Mean, error=False):
    """(sn, cn, dn)(z | m) for real z and the `Mean` of m (broadcast against z): phi_N =
    2^N a_16 z, phi_{n-1} = (phi_n + arcsin((c_n/a_n) sin phi_n))/2 for n = N .. 1; sn =
    sin phi_0, cn = cos phi_0, dn = sqrt(k'^2 + k^2 cn^2) (module docstring). With error, also
    a running bound on the absolute error of sn, cn and dn (module docstring: the descent's
    rounding, with arcsin's 1 / sqrt(1 - s^2) near s = +-1)."""
    z = jnp.asarray(z, jnp.float64)
    shape = jnp.broadcast_shapes(jnp.shape(z), jnp.shape(mean.a))
    z = jnp.broadcast_to(z, shape)
    n_steps = jnp.broadcast_to(mean.steps, shape)
    ratios = jnp.broadcast_to(mean.ratios, (*shape, _STEPS))
    phi = jnp.ldexp(jnp.broadcast_to(mean.a, shape) * z, n_steps)

    def cond(c):
        return jnp.any(c[0] < n_steps)

    def step(c):
        i, phi, e = c
        n = jnp.clip(n_steps - 1 - i, 0, _STEPS - 1)
        r = jnp.take_along_axis(ratios, n[..., None], axis=-1)[..., 0]
        s = jnp.clip(r * jnp.sin(phi), -1.0, 1.0)
        t = jnp.arcsin(s)
        new = 0.5 * (phi + t)
        if error:  # s to e |r cos phi| + 3 eps |s| (sin, r, the product); arcsin's slope
            ds = e * jnp.abs(r * jnp.cos(phi)) + 3.0 * _EPS * jnp.abs(s)
            c2 = 1.0 - s * s
            dt = jnp.where(c2 > 0, ds / jnp.sqrt(jnp.where(c2 > 0, c2, 1.0)), jnp.inf)
            e_new = 0.5 * (e + dt + _EPS * jnp.abs(t)) + _EPS * jnp.abs(new)
            e = jnp.where(i < n_steps, e_new, e)
        return i + 1, jnp.where(i < n_steps, new, phi), e

    e0 = 4.0 * _EPS * jnp.abs(phi)  # a_16 to a few eps, times z, times 2^N (exact)
    _, phi0, e = jax.lax.while_loop(cond, step, (jnp.zeros(shape, jnp.int32), phi, e0))
    sn, cn = jnp.sin(phi0), jnp.cos(phi0)
    # dn = sqrt(k'^2 + k^2 cn^2): a sum of positive terms, so dn carries cn's absolute error
    # at most (m |cn| dcn / dn <= dcn); DLMF's cos(phi_0) / cos(phi_1 - phi_0) loses ~10x that
    # where cos(phi_1 - phi_0) is small
    m1 = jnp.broadcast_to(mean.m1, shape)
    dn = jnp.sqrt(m1 + (1.0 - m1) * cn * cn)
    if not error:
        return sn, cn, dn
    return sn, cn, dn, e + 2.0 * _EPS  # (sin, cos: half an ulp each of at most 1, and dn's)


def ellipj(z, m1):
    """Jacobi's elliptic functions (sn, cn, dn)(z | m) for real z and m = 1 - m1.

    The mean is taken on m1's own shape (`agm`), the descent on the broadcast shape
    (`descend`).

    **Arguments:**

    - `z`: the real argument; array of any shape (converted to float64).
    - `m1`: the complementary parameter k'^2 = 1 - m, 0 <= m1 <= 1, given accurately
      (clipped to [0, 1]); array broadcasting with `z`.

    **Returns:**

    `(sn, cn, dn)`: three float64 arrays of the broadcast shape.
    """
    return descend(z, agm(m1))
