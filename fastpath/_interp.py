"""Reading a node table between its nodes: the sigma family's interpolants (`SigmaConfig.interp`:
"linear", "cubic"), shared by the sky table's A, Q and dphi (`_sigma_table`) and the
per-pixel programs that read them (`_sigma`)."""

import jax.numpy as jnp

# Reading a table between its nodes (SigmaConfig.interp). Each interpolant is written three
# ways with the same arithmetic in the same dtype, so that they agree bit for bit: from the
# node values (`interpolate`), as per-interval coefficient columns (`node_columns`), and from
# the columns gathered with one index (`interpolate_columns`, what the per-pixel programs do).


def _linear_columns(v):
    v0, v1 = v[:-1], v[1:]
    return (v0, v1 - v0)


def _linear_poly(g, t):
    return g[0] + t * g[1]


def _linear_read(v, i, t):
    v0, v1 = v[i], v[i + 1]
    return v0 + t * (v1 - v0)


def _cubic_coefficients(vm, v0, v1, v2):
    """Catmull-Rom (cubic Hermite with central-difference slopes): interpolation error
    O(h^3) per node spacing h, against O(h^2 f"/8) for linear."""
    c1 = v1 - vm
    c2 = 2.0 * vm - 5.0 * v0 + 4.0 * v1 - v2
    c3 = -vm + 3.0 * v0 - 3.0 * v1 + v2
    return c1, c2, c3


def _cubic_columns(v):
    vm = jnp.concatenate([v[:1], v[:-2]])
    v2 = jnp.concatenate([v[2:], v[-1:]])
    return (v[:-1], *_cubic_coefficients(vm, v[:-1], v[1:], v2))


def _cubic_poly(g, t):
    return g[0] + 0.5 * t * (g[1] + t * (g[2] + t * g[3]))


def _cubic_read(v, i, t):
    n = v.shape[0]
    vm = v[jnp.maximum(i - 1, 0)]
    v2 = v[jnp.minimum(i + 2, n - 1)]
    v0 = v[i]
    return _cubic_poly((v0, *_cubic_coefficients(vm, v0, v[i + 1], v2)), t)


INTERPOLANTS = {  # SigmaConfig.interp -> (columns, polynomial in t, read from node values)
    "linear": (_linear_columns, _linear_poly, _linear_read),
    "cubic": (_cubic_columns, _cubic_poly, _cubic_read),
}


def node_columns(values, interp: str, dt):
    """The per-interval coefficients of `interpolate` as columns ((N - 1,) arrays in dt), so
    that a per-pixel program gathers finished numbers with one index: linear (v_i,
    v_i+1 - v_i); cubic (v_i, c1, c2, c3) with the clamped neighbours of `interpolate`."""
    return INTERPOLANTS[interp][0](values.astype(dt))


def interpolate_columns(columns, x, interp: str):
    """`interpolate` from `node_columns`: one index, 2 (linear) or 4 (cubic) gathers."""
    dt = x.dtype
    i = jnp.clip(jnp.floor(x).astype(jnp.int32), 0, columns[0].shape[0] - 1)
    t = x - i.astype(dt)
    return INTERPOLANTS[interp][1]([c.at[i].get(mode="clip") for c in columns], t)


def interpolate(values, x, interp: str):
    """values (N,) at integer nodes, x fractional coordinates: linear, or Catmull-Rom cubic
    (clamped at the ends)."""
    n = values.shape[0]
    dt = x.dtype
    i = jnp.clip(jnp.floor(x).astype(jnp.int32), 0, n - 2)
    t = x - i.astype(dt)
    return INTERPOLANTS[interp][2](values.astype(dt), i, t)
