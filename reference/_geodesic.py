"""Right-hand sides of the two ODE formulations. G = c = 1; lengths in units of R.

Kerr-Schild: state (x, p, Phi) with Cartesian Kerr-Schild x (regular at r = R), covariant
spatial momentum p and the swept orbital angle Phi; p_t = E is a constant of the motion
(t is cyclic) and enters as an argument. H = 1/2 g^{mu nu}(x) p_mu p_nu with the metric
written once (`ks_metric`); dx/dl = dH/dp, dp/dl = -dH/dx by autodiff; dPhi/dl = |x cross
dx/dl| / r^2.

Binet: state (x, v, Phi), x'' = -(3/2) R L^2 x / r^5 with L^2 = |x cross v|^2 fixed at
its initial value: in Schwarzschild r and angles this is the orbit equation u'' + u =
(3/2) R u^2 for any L (docs/physics.md §4); it has no singularity at r = R."""

import jax
import jax.numpy as jnp

from ._initial import ks_metric


def hamiltonian(x, p, E, R):
    P = jnp.concatenate([jnp.reshape(E, (1,)), p])
    _, ginv = ks_metric(x, R)
    return 0.5 * P @ ginv @ P


_dH = jax.grad(hamiltonian, argnums=(0, 1))


def ks_rhs(t, y, args):
    x, p = y[0:3], y[3:6]
    E, R = args["E"], args["R"]
    dHdx, dHdp = _dH(x, p, E, R)
    r2 = jnp.sum(x * x)
    c = jnp.cross(x, dHdp)
    return jnp.concatenate([dHdp, -dHdx, jnp.reshape(jnp.sqrt(jnp.sum(c * c)) / r2, (1,))])


def ks_velocity(y, args):
    return _dH(y[0:3], y[3:6], args["E"], args["R"])[1]


def binet_rhs(t, y, args):
    x, v = y[0:3], y[3:6]
    r2 = jnp.sum(x * x)
    r = jnp.sqrt(r2)
    acc = -1.5 * args["R"] * args["L2"] * x / (r2 * r2 * r)
    c = jnp.cross(x, v)
    return jnp.concatenate([v, acc, jnp.reshape(jnp.sqrt(jnp.sum(c * c)) / r2, (1,))])


def binet_velocity(y, args):
    return y[3:6]
