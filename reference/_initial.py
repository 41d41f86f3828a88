"""Pixel direction -> photon initial data, from the observer's orthonormal tetrad alone.

The backward tangent is K = d - u (d: unit rest-space viewing direction, u: 4-velocity), a
past-pointing null vector with unit energy in the observer's frame. Its Kerr-Schild covariant
components p_mu = g_mu_nu K^nu give the conserved E = p_t (t is cyclic; for the forward photon
k = -K this is the usual Killing energy) and L = x cross p. Nothing here uses the spherical
symmetry; the Binet and elliptic formulations use it afterwards (b = |L|/|E|).
G = c = 1; lengths in units of R."""

import equinox as eqx
import jax
import jax.numpy as jnp

import scene as sc


def ks_metric(x, R):
    """The Kerr-Schild (ingoing) metric and its inverse at a Cartesian position.

    g = eta + (R/r) l l with l_mu = (1, x/r), g^-1 = eta - (R/r) l^ l^ with l^mu = (-1, x/r).
    Regular at r = R.

    **Arguments:**

    - `x`: the position, (3,) Cartesian (x, y, z).
    - `R`: the horizon radius, a scalar.

    **Returns:**

    A tuple `(g, g_inv)`, each (4, 4) in `x`'s dtype, in (t, x, y, z) components.
    """
    r = jnp.sqrt(jnp.sum(x * x))
    f = R / r
    eta = jnp.diag(jnp.array([-1.0, 1.0, 1.0, 1.0], dtype=x.dtype))
    l_lo = jnp.concatenate([jnp.ones((1,), x.dtype), x / r])
    l_up = jnp.concatenate([-jnp.ones((1,), x.dtype), x / r])
    return eta + f * jnp.outer(l_lo, l_lo), eta - f * jnp.outer(l_up, l_up)


class Photon(eqx.Module):
    """Initial data of one backward ray (float64 arrays; a leading batch axis under vmap).

    **Fields:**

    - `x`: (3,) Cartesian position of the observer.
    - `k`: (4,) backward tangent K^mu, Kerr-Schild (t, x, y, z).
    - `p`: (4,) covariant p_mu = g K.
    - `energy`: () E = p_t.
    - `ang_mom`: (3,) L = x cross p.
    - `impact`: () b = |L| / |E| (inf when E = 0).
    - `outward`: () bool, the backward ray starts with dr/dlambda >= 0.
    - `tangent`: (3,) unit in-plane direction perpendicular to x toward the motion.
    - `k_r`: () dr/dlambda = k . r_hat (spatial Kerr-Schild components of K).
    - `k_perp`: () |k - k_r r_hat| = r dphi/dlambda, >= 0.
    """

    x: jnp.ndarray  # (3,) Cartesian position of the observer
    k: jnp.ndarray  # (4,) backward tangent K^mu, Kerr-Schild (t, x, y, z)
    p: jnp.ndarray  # (4,) covariant p_mu = g K
    energy: jnp.ndarray  # E = p_t
    ang_mom: jnp.ndarray  # (3,) L = x cross p
    impact: jnp.ndarray  # b = |L| / |E| (inf when E = 0)
    outward: jnp.ndarray  # the backward ray starts with dr/dlambda >= 0
    tangent: jnp.ndarray  # (3,) unit in-plane direction perpendicular to x toward the motion
    k_r: jnp.ndarray  # dr/dlambda = k . r_hat (spatial Kerr-Schild components of K)
    k_perp: jnp.ndarray  # |k - k_r r_hat| = r dphi/dlambda, >= 0


@jax.custom_jvp
def _norm(v):
    """|v|, whose derivative at v = 0 (a radial ray's L) is taken as sum(dv), linear and with
    |d|v|/dv_i| = 1 there, the largest the norm's change can be per component: what
    `reference.uncertainty`'s first-order bound needs (the true derivative does not exist;
    sqrt's is inf, and inf * 0 is NaN)."""
    return jnp.sqrt(jnp.sum(v * v))


@_norm.defjvp
def _norm_jvp(primals, tangents):
    (v,), (dv,) = primals, tangents
    n = _norm(v)
    pos = n > 0
    return n, jnp.where(pos, jnp.sum(v * dv) / jnp.where(pos, n, 1.0), jnp.sum(dv))


def photon(tetrad, x, R, direction, rounding=None, energies=None):
    """The `Photon` (initial data) of one pixel direction, from the observer's tetrad alone.

    The backward tangent is K = d - u; E = p_t and L = x cross p from its covariant components
    (module doc).

    **Arguments:**

    - `tetrad`: (4, 4), rows (u, e_right, e_up, e_forward) in Kerr-Schild components
      (`scene.tetrad`).
    - `x`: (3,) Cartesian position of the observer.
    - `R`: the horizon radius, a scalar.
    - `direction`: (3,) unit (right, up, forward) components.
    - `rounding` (static; None in every render): the hook at each rounding site
      (`scene.exact_rounding`), with c counted as in `scene.tetrad_at`: a sum of n nonzero
      products gamma_n = n eps/2 on the terms' magnitudes (K and E by their nonzero terms, k_r
      1.5, L 1), p = g K 5 (the 4-term sum 2 and g's entries eta + (R/r) l l 3), a norm
      sqrt(sum v^2) 1.25 (3/4 from the squares' sum, halved by the root, and the root's 1/2), a
      quotient 1/2, r_hat 1.75 (|x| and the quotient; exact when x has one nonzero component,
      sqrt(fl(x^2)) = |x|), t 1.
    - `energies`: (4,) the rows' Killing energies (`scene.tetrad_energies`), from which E = p_t
      is formed without the cancellation of g K's Kerr-Schild components (without them, from
      p = g K: 4.6e6 eps relative for an observer falling from 2 R at r = 1e-3 R, where both
      terms of p_t are ~30 and E = 0.007; docs/physics.md §13); None (default): E from p.

    **Returns:**

    The `Photon`, in the dtype of the inputs.
    """
    rnd = sc.exact_rounding if rounding is None else rounding
    a = jnp.abs
    k = direction[0] * tetrad[1] + direction[1] * tetrad[2] + direction[2] * tetrad[3] - tetrad[0]
    # gamma_n = n eps/2 over the n nonzero terms (zero terms round nothing)
    terms = jnp.concatenate([direction[:, None] * tetrad[1:], tetrad[:1]])
    k = rnd("K", k, 0.5 * jnp.sum(terms != 0, axis=0), lambda: jnp.sum(a(terms), axis=0))
    g, _ = ks_metric(x, R)
    p = g @ k
    eta = jnp.diag(jnp.array([-1.0, 1.0, 1.0, 1.0], dtype=x.dtype))
    p = rnd("p", p, 5.0, lambda: (a(eta) + a(g - eta)) @ a(k))
    E = p[0]
    if energies is not None:  # (p keeps g K: the ODE formulations' start, which E hardly moves)
        E = energies[0] - jnp.dot(direction, energies[1:])
        e_terms = jnp.concatenate([energies[:1], direction * energies[1:]])
        E = rnd("E", E, 0.5 * jnp.sum(e_terms != 0), lambda: jnp.sum(a(e_terms)))
    L = jnp.cross(x, p[1:])
    L = rnd(
        "L",
        L,
        1.0,
        lambda: (
            jnp.roll(a(x), -1) * jnp.roll(a(p[1:]), -2)
            + jnp.roll(a(x), -2) * jnp.roll(a(p[1:]), -1)
        ),
    )
    Lmag = _norm(L)
    Lmag = rnd("Lmag", Lmag, 1.25, lambda: Lmag)
    b = Lmag / jnp.abs(E)
    b = rnd("b", b, 0.5, lambda: b)
    r = jnp.sqrt(jnp.sum(x * x))
    r_hat = x / r
    exact_r = jnp.sum(x != 0) <= 1
    r_hat = rnd("r_hat", r_hat, jnp.where(exact_r, 0.0, 1.75), lambda: a(r_hat))
    kr = jnp.dot(r_hat, k[1:])
    kr = rnd("kr", kr, 1.5, lambda: a(r_hat) @ a(k[1:]))
    t = k[1:] - kr * r_hat
    t = rnd("t", t, 1.0, lambda: a(k[1:]) + a(kr * r_hat))
    tn = _norm(t)
    tn = rnd("tn", tn, 1.25, lambda: tn)
    # Radial rays (L = 0) have no plane; any perpendicular unit vector serves (dphi = 0).
    alt = jnp.cross(
        r_hat, jnp.where(jnp.abs(r_hat[2]) < 0.9, jnp.array([0.0, 0, 1]), jnp.array([1.0, 0, 0]))
    )
    alt = alt / jnp.sqrt(jnp.sum(alt * alt))
    tangent = jnp.where(tn > 1e-300, t / jnp.where(tn > 1e-300, tn, 1.0), alt)
    return Photon(
        x=x,
        k=k,
        p=p,
        energy=E,
        ang_mom=L,
        impact=b,
        outward=kr >= 0,
        tangent=tangent,
        k_r=kr,
        k_perp=tn,
    )
