"""Jacobi's elliptic functions sn, cn, dn of a real argument, vectorised in JAX, from the
complementary parameter m1 = k'^2 = 1 - m (DLMF 22.20.ii: the arithmetic-geometric mean and
the descending recursion of the amplitude).

The orbits of `analytic._radius` need them with k -> 1 (rays near the critical one, whose
turning points nearly coincide): k'^2 is then a small number known to full relative accuracy
from a difference of roots, and the mean starts from b0 = k' itself, so that nothing is lost
by forming 1 - m. A fixed number of steps keeps the function branch-free under jit/vmap: the
mean converges quadratically once b_n/a_n is O(1), which from k' = 1e-300 takes ~10 halvings
of log(a/b) and then ~5 quadratic steps; `_STEPS` = 16 covers k' down to the smallest normal
double. Extra steps are exact (c_n/a_n underflows, the amplitude halves exactly).

Accuracy: the amplitude am(z) is found to a few eps relative; sn, cn and dn then carry an
absolute error of a few eps, so where cn or dn is small (z near an odd multiple of K) their
relative error grows as eps/|cn|, eps/|dn|. `analytic._radius` follows the closed forms with
one Newton step on the exact swept angle, which removes that loss."""

import jax
import jax.numpy as jnp

_STEPS = 16


def ellipj(z, m1):
    """(sn, cn, dn)(z | m) for real z and m = 1 - m1, 0 <= m1 <= 1 (m1 = k'^2, the complementary
    parameter, given accurately). Arrays broadcast. DLMF 22.20.ii: a0 = 1, b0 = k', c0 = k;
    a_{n+1} = (a_n + b_n)/2, b_{n+1} = sqrt(a_n b_n), c_{n+1} = c_n^2 / (4 a_{n+1}) (the
    cancellation-free form of (a_n - b_n)/2); phi_N = 2^N a_N z, phi_{n-1} = (phi_n +
    arcsin((c_n/a_n) sin phi_n))/2; sn = sin phi_0, cn = cos phi_0, dn = cos phi_0 /
    cos(phi_1 - phi_0)."""
    z, m1 = jnp.broadcast_arrays(jnp.asarray(z, jnp.float64), jnp.asarray(m1, jnp.float64))
    m1 = jnp.clip(m1, 0.0, 1.0)
    b0 = jnp.sqrt(jnp.maximum(m1, 1e-300))  # k' = 0 exactly (sn = tanh) as the smallest k'
    c0 = jnp.sqrt(1.0 - m1)

    def mean(carry, _):
        a, b, c = carry
        a1 = 0.5 * (a + b)
        b1 = jnp.sqrt(a * b)
        c1 = c * c / (4.0 * a1)
        return (a1, b1, c1), c1 / a1

    (aN, _, _), ratios = jax.lax.scan(mean, (jnp.ones_like(z), b0, c0), None, length=_STEPS)
    phi = (2.0**_STEPS) * aN * z

    def descend(phi_n, ratio):
        phi_prev = 0.5 * (phi_n + jnp.arcsin(jnp.clip(ratio * jnp.sin(phi_n), -1.0, 1.0)))
        return phi_prev, phi_n

    phi0, phis = jax.lax.scan(descend, phi, ratios, reverse=True)
    phi1 = phis[0]  # the amplitude one step above phi_0
    sn, cn = jnp.sin(phi0), jnp.cos(phi0)
    dn = cn / jnp.cos(phi1 - phi0)
    # cn = cos(phi1 - phi0) = 0 together only at k = 1 exactly (dn = sech: never 0 for finite z)
    dn = jnp.where(jnp.cos(phi1 - phi0) == 0, 1.0, dn)
    return sn, cn, dn
