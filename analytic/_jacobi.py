"""Jacobi's elliptic functions sn, cn, dn of a real argument, vectorised in JAX, from the
complementary parameter m1 = k'^2 = 1 - m: the arithmetic-geometric mean (DLMF 22.20.ii) and
Bulirsch's ascent through the descending Gauss transformation (R. Bulirsch, Numer. Math. 7,
78-90, 1965; Press et al., Numerical Recipes, `sncndn`), one sine and one cosine per argument
and otherwise only arithmetic.

The orbits of `analytic._radius` need them with k -> 1 (rays near the critical one, whose
turning points nearly coincide): k'^2 is then a small number known to full relative accuracy
from a difference of roots, and the mean starts from b0 = k' itself, so that nothing is lost
by forming 1 - m. The mean runs a fixed number of steps (branch-free under jit/vmap): it
converges quadratically once b_n/a_n is O(1), which from k' = 1e-300 takes ~10 halvings of
log(a/b) and then ~5 quadratic steps; `_STEPS` = 16 covers k' down to the smallest normal
double. The mean depends on m alone (`agm`: once per ray, shared by all of a ray's arguments).

The ascent (`sncndn`), per argument z: u = a_16 z, s = sin u, a = cos u / s, c = a_16 a,
dn = 1, then for the levels n = 15 .. 0 (a_n, b_n of the mean): t = a c, dn' = (b_n + t) /
(a_n + t), c' = c dn, a' = c' / a_n; finally sn = sign(s) / sqrt(1 + c^2), cn = c sn. Every
t is a square (a_16 a^2 at the first level, c'^2 / a_n after it), so each dn' is a ratio
of sums of positive terms and the recursion is multiplicative: its rounding stays a few eps
relative, and cn and dn keep their relative accuracy where they are tiny (k -> 1 after many
windings, where the amplitude's descent of DLMF 22.20.ii, the form used here before
2026-12-25, lost up to ~9e6 eps absolute: docs/physics.md, "The inverse of the swept
angle"). A level whose mean has
converged exactly (a_n = b_n, so that dn' = 1 and c' = c) is the identity and is skipped; for
about a quarter of parameters the mean never gets there (a_n and b_n keep differing by an ulp),
and its later levels are then steps of an ulp. Against mpmath at 80 digits on k'^2 from 1e-300
to 1 and |z| <= 60: at most 1 eps (1 + |z|) absolute, and tiny cn, dn to a few eps relative;
with error=True a running first-order bound (module function `sncndn`) that the tests hold it
to.

Accuracy of sin and cos: XLA's float64 sin and cos reduce their argument exactly (measured
within 0.88 ulp of mpmath for |u| up to 1e5 and down to 1e-300): the bound takes 1 ulp."""

from typing import NamedTuple

import jax
import jax.numpy as jnp

from ._roots import _EPS

_STEPS = 16
_TINY = 1e-150  # below it |sin u| means z ~ 0: sn = z, cn = dn = 1 (a = cos/sin would overflow)


class Mean(NamedTuple):
    """The arithmetic-geometric mean of a parameter (`agm`): a_16, the levels a_n and b_n
    (n = 0 .. 15, last axis), the number of levels N whose a_n and b_n differ (from N on the
    mean is exact: a_n = b_n = a_16; N = 16 where a_n and b_n keep differing by an ulp) and m1
    itself."""

    a: jnp.ndarray
    levels_a: jnp.ndarray
    levels_b: jnp.ndarray
    active: jnp.ndarray
    m1: jnp.ndarray


def agm(m1) -> Mean:
    """The `Mean` of m = 1 - m1, 0 <= m1 <= 1 (m1 = k'^2, given accurately): a0 = 1, b0 = k',
    a_{n+1} = (a_n + b_n)/2, b_{n+1} = sqrt(a_n b_n). Arrays of any shape."""
    m1 = jnp.clip(jnp.asarray(m1, jnp.float64), 0.0, 1.0)
    b0 = jnp.sqrt(jnp.maximum(m1, 1e-300))  # k' = 0 exactly (sn = tanh) as the smallest k'

    def mean(carry, _):
        a, b = carry
        return (0.5 * (a + b), jnp.sqrt(a * b)), (a, b)

    (aN, _), (A, B) = jax.lax.scan(mean, (jnp.ones_like(m1), b0), None, length=_STEPS)
    active = jnp.sum(A != B, axis=0).astype(jnp.float64)
    return Mean(aN, jnp.moveaxis(A, 0, -1), jnp.moveaxis(B, 0, -1), active, m1)


def _level_error(n, active):
    """The mean's relative rounding at level n (a_n and b_n): b_0 = sqrt(m1) half an eps, and
    each level that is not yet exact adds at most half an eps to a (a sum of positive terms)
    and 0.75 eps to b (half the product's half, and the square root's); levels from `active`
    on are exact copies. (Where the mean oscillates by an ulp, `active` is 16 and every level
    is counted, although the converged ones add no error in fact: the bound's tail.)"""
    return (0.5 + 0.75 * jnp.minimum(n, active)) * _EPS


def sncndn(z, mean: Mean, error=False):
    """(sn, cn, dn)(z | m) for real z and the `Mean` of m (broadcast against z): Bulirsch's
    ascent (module docstring). With error, also a first-order bound on each one's absolute
    error, `(e_sn, e_cn, e_dn)`, from:

    - the mean's rounding: a_n and b_n within (0.5 + 0.75 min(n, N)) eps relative
      (`_level_error`; N the levels not yet exact, `Mean.active`);
    - the argument: u = a_16 z within a_16's error and half an eps, and sin and cos within
      1 ulp each, which with the division a = cos u / sin u is the exact cotangent at an
      argument within 2.5 eps |sin u cos u| of u; together an error dz in z, which moves sn,
      cn, dn by at most dz times their derivatives |cn dn|, |sn dn|, m |sn cn|;
    - the ascent's rounding, relative: per level t = a c gets the errors of a and c, dn' =
      (b_n + t)/(a_n + t) their effect t |a_n - b_n| / ((b_n + t)(a_n + t)) <= 1 times that
      plus the levels' own and 1.5 eps, c' = c dn and a' = c' / a_n theirs and half an eps;
      at the end sn = 1/sqrt(1 + c^2) carries c^2/(1 + c^2) of c's and 1.25 eps, cn = c sn
      both.
    """
    z = jnp.asarray(z, jnp.float64)
    shape = jnp.broadcast_shapes(jnp.shape(z), jnp.shape(mean.a))
    z = jnp.broadcast_to(z, shape)
    aN = jnp.broadcast_to(mean.a, shape)
    A = jnp.broadcast_to(mean.levels_a, (*shape, _STEPS))
    B = jnp.broadcast_to(mean.levels_b, (*shape, _STEPS))
    u = z * aN
    s, co = jnp.sin(u), jnp.cos(u)
    tiny = jnp.abs(s) < _TINY
    a = co / jnp.where(tiny, 1.0, s)
    c = aN * a
    one = jnp.ones(shape)
    half = 0.5 * _EPS
    active = jnp.broadcast_to(mean.active, shape)
    rho_N = _level_error(_STEPS, active)  # a_16's

    def up(carry, level):
        a, c, dn, ea, ec, ed = carry
        em, en, n = level
        r = _level_error(n, active) if error else None
        t = a * c
        dn1 = (en + t) / (em + t)
        c1 = c * dn
        a1 = c1 / em
        keep = em == en
        if error:
            et = ea + ec + half
            sens = t * jnp.abs(em - en) / ((en + t) * (em + t))
            ed1 = sens * et + r * (en / (en + t) + em / (em + t)) + 3.0 * half
            ec1 = ec + ed + half
            ea1 = ec1 + r + half
            ea, ec, ed = (jnp.where(keep, v, w) for v, w in ((ea, ea1), (ec, ec1), (ed, ed1)))
        a, c, dn = (jnp.where(keep, v, w) for v, w in ((a, a1), (c, c1), (dn, dn1)))
        return (a, c, dn, ea, ec, ed), None

    levels = (jnp.moveaxis(A, -1, 0), jnp.moveaxis(B, -1, 0), jnp.arange(_STEPS, dtype=jnp.float64))
    zero = jnp.zeros(shape)
    init = (a, c, one, zero, rho_N + half, zero)  # c = a_16 cos/sin: a_16's and the product's
    (a, c, dn, _, ec, ed), _ = jax.lax.scan(up, init, levels, reverse=True)
    q = c * c + 1.0
    sn = jnp.where(s < 0, -1.0, 1.0) / jnp.sqrt(q)
    cn = c * sn
    sn, cn, dn = jnp.where(tiny, z, sn), jnp.where(tiny, 1.0, cn), jnp.where(tiny, 1.0, dn)
    if not error:
        return sn, cn, dn
    esn = (c * c / q) * ec + 2.5 * half
    ecn = ec + esn + half
    # the argument's error dz: a_16's (rho_N) and the product's in u, sin's, cos's and the
    # division's as 2.5 eps |s co| of u, both in z's units
    dz = jnp.abs(z) * (rho_N + half) + 2.5 * _EPS * jnp.abs(s * co) / aN
    m = 1.0 - jnp.broadcast_to(mean.m1, shape)
    e_sn = jnp.abs(sn) * esn + dz * jnp.abs(cn * dn)
    e_cn = jnp.abs(cn) * ecn + dz * jnp.abs(sn * dn)
    e_dn = jnp.abs(dn) * ed + dz * m * jnp.abs(sn * cn)
    small = 2.0 * _EPS * (1.0 + jnp.abs(z))  # z ~ 0: sn = z to z^3/6, cn and dn = 1 to z^2/2
    e = tuple(jnp.where(tiny, small, v) for v in (e_sn, e_cn, e_dn))
    return sn, cn, dn, e


def ellipj(z, m1):
    """Jacobi's elliptic functions (sn, cn, dn)(z | m) for real z and m = 1 - m1.

    The mean is taken on m1's own shape (`agm`), the ascent on the broadcast shape
    (`sncndn`).

    **Arguments:**

    - `z`: the real argument; array of any shape (converted to float64).
    - `m1`: the complementary parameter k'^2 = 1 - m, 0 <= m1 <= 1, given accurately
      (clipped to [0, 1]); array broadcasting with `z`.

    **Returns:**

    `(sn, cn, dn)`: three float64 arrays of the broadcast shape.
    """
    return sncndn(z, agm(m1))
