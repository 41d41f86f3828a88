"""The observers' tetrads (4-velocity and rest-space basis) in Cartesian Kerr-Schild
components (t, x, y, z), t = v - r, from the (v, r, theta-hat, phi-hat) components of
`scene._observer`, regular at r = R; and the tetrad vectors' Killing energies. G = c = 1;
lengths in units of R. Derivations: docs/physics.md §2-§3."""

import jax.numpy as jnp

from ._observer import Observer, ef_inner, unit_vectors
from ._spacetime import exact_rounding, h


def _ef_to_ks(a, r_hat, th_hat, ph_hat):
    """(v, r, th-hat, ph-hat) components -> Cartesian Kerr-Schild (t, x, y, z); t = v - r."""
    spatial = a[1] * r_hat + a[2] * th_hat + a[3] * ph_hat
    return jnp.concatenate([jnp.reshape(a[0] - a[1], (1,)), spatial])


def radial_vectors(E, u_r):
    """4-velocity and outward unit vector of a radial observer with energy E and dr/dtau = u_r.

    (v, r, th, ph) components: u = (w, u_r), e_out = (w, E), w = 1/(E - u_r). The form
    (E + u_r)/h of u^v is rewritten so that nothing divides by h (docs/physics.md §2).

    **Arguments:**

    - `E`: the Killing energy; array.
    - `u_r`: dr/dtau; array of E's shape.

    **Returns:**

    `(u, e_out)`: two arrays of shape (4, *E.shape), components on the first axis.
    """
    w = 1.0 / (E - u_r)
    zero = jnp.zeros_like(w)
    return jnp.stack([w, u_r, zero, zero]), jnp.stack([w, E, zero, zero])


def canonic_vectors(hr):
    """The canonic observer's 4-velocity O and outward unit vector N (thesis Def. 10).

    (v, r, th, ph) components, at h = hr != 0: outside O = e_t/sqrt(h) = (1/s, 0),
    N = (1/s, s); inside O = -e_r sqrt(-h) = (1/s, -s), N = (1/s, 0), s = sqrt|h|
    (traceable).

    **Arguments:**

    - `hr`: h(r), != 0; array of any shape.

    **Returns:**

    `(O, N)`: two arrays of shape (4, *hr.shape), components on the first axis.
    """
    s = jnp.sqrt(jnp.abs(hr))
    zero = jnp.zeros_like(s)
    outside = hr > 0
    O = jnp.where(outside, jnp.stack([1 / s, zero, zero, zero]), jnp.stack([1 / s, -s, zero, zero]))
    N = jnp.where(outside, jnp.stack([1 / s, s, zero, zero]), jnp.stack([1 / s, zero, zero, zero]))
    return O, N


def tetrad(observer: Observer, radial: bool | None = None):
    """The observer's tetrad: its 4-velocity and the standard rest-space basis (thesis Remark 3).

    In Kerr-Schild Cartesian contravariant components.

    At zero yaw/pitch/roll, forward is the direction of the centre (Def. 13) and up the
    projection of +theta-hat. Radial observers (canonic, fall, rain) use the closed form,
    regular at r = R; others the pure boost of the canonic tetrad (thesis §5.3), which is what
    the thesis's rotation-aberration-rotation pipeline implements for radial and circular
    motion (its alpha of (5.3.6) turns the camera otherwise: docs/physics.md §15,
    `fastpath.thesis_basis`).

    **Arguments:**

    - `observer`: the `Observer`.
    - `radial`: True for the closed form, False for the boost; by default (None)
      `observer.radial`.

    **Returns:**

    A (4, 4) array: rows (u, e_right, e_up, e_forward), columns (t, x, y, z).
    """
    if radial is None:
        radial = observer.radial
    return tetrad_at(observer.r, observer.theta, observer.phi, observer.u, observer.R, radial)


def tetrad_at(r, theta, phi, u, R, radial: bool, hr=None, rounding=None):
    """`tetrad` from raw arrays (traceable, vmappable).

    **Arguments:**

    - `r`, `theta`, `phi`: the position (theta the latitude, rad); scalar arrays, shape ().
    - `u`: the 4-velocity as (v, r, theta-hat, phi-hat) components, (4,).
    - `R`: the Schwarzschild radius.
    - `radial`: static bool, the closed form (True) or the boost (False).
    - `hr`: h(r) as the caller has it; by default (None) `h`.
    - `rounding`: a hook at each rounding site (default None: `exact_rounding`;
      `reference.uncertainty` perturbs hr and the sites).

    vmap over them for batches.

    **Returns:**

    The (4, 4) tetrad, as `tetrad`.
    """
    rows, _, hats = _ef_tetrad(r, theta, phi, u, R, radial, hr, rounding)
    ks = [_ef_to_ks(v, *hats) for v in rows]
    if rounding is not None:
        # t = a^v - a^r (1/2 on |a^v| + |a^r|); spatial: up to three products with the unit
        # vectors, each entry of which is a product of trigonometric values good to 1 ulp
        # (2.5), summed (1.5): 4 on the terms' magnitudes (an exact 0 stays 0), or exact when
        # the unit vectors are the coordinate axes (theta = phi = 0: one term per entry, x 1).
        axes = jnp.all(jnp.isin(jnp.stack(hats), jnp.array([-1.0, 0.0, 1.0])))
        c = jnp.concatenate([jnp.array([0.5]), jnp.where(axes, 0.0, 4.0) * jnp.ones(3)])
        ks = [
            rounding(f"ks{k}", v, c, lambda e=e: _ef_to_ks_magnitude(e, *hats))  # fmt: skip
            for k, (v, e) in enumerate(zip(ks, rows, strict=True))
        ]
    return jnp.stack(ks)


def _ef_to_ks_magnitude(a, r_hat, th_hat, ph_hat):
    """The magnitudes the rounding of `_ef_to_ks` scales with, per component."""
    b = jnp.abs
    spatial = b(a[1]) * b(r_hat) + b(a[2]) * b(th_hat) + b(a[3]) * b(ph_hat)
    return jnp.concatenate([jnp.reshape(b(a[0]) + b(a[1]), (1,)), spatial])


def tetrad_energies(observer: Observer, radial: bool | None = None):
    """The Killing energies -g(d/dt, e) of the rows e of `tetrad`, in closed form.

    The rows are (u, e_right, e_up, e_forward). A photon's E = p_t with backward tangent
    K = sum d_i e_i - u is then E(u) - sum d_i E(e_i), with no cancellation of Kerr-Schild
    components (which from an observer falling at r = 1e-3 R costs 5e6 eps in p_t;
    docs/physics.md §13). Radial observers: E(u) = E, E(e_forward) = -E(e_out) = -u^r,
    0 across; boosted ones: linear in the boost, from E(O) and E(N) of the canonic vectors.

    **Arguments:**

    - `observer`: the `Observer`.
    - `radial`: as `tetrad` (default None: `observer.radial`).

    **Returns:**

    A (4,) array, one energy per row of `tetrad`.
    """
    if radial is None:
        radial = observer.radial
    o = observer
    return tetrad_energies_at(o.r, o.theta, o.phi, o.u, o.R, radial)


def tetrad_energies_at(r, theta, phi, u, R, radial: bool, hr=None, rounding=None):
    """`tetrad_energies` from raw arrays (traceable, vmappable), as `tetrad_at`.

    **Arguments:**

    As `tetrad_at`: `r`, `theta`, `phi` (shape ()), `u` (4,), `R`, `radial` (static), `hr`
    and `rounding` (default None).

    **Returns:**

    A (4,) array, one energy per row of the tetrad.
    """
    _, energies, _ = _ef_tetrad(r, theta, phi, u, R, radial, hr, rounding)
    return jnp.stack(energies)


def _ef_tetrad(r, theta, phi, u, R, radial, hr, rounding):
    """The tetrad's rows in (v, r, th-hat, ph-hat) components, their Killing energies
    -g(d/dv, a) = h a^v - a^r in closed form, and the unit vectors. Rounding sites (c in eps,
    on the magnitude given): E = h u^v - u^r (1: two roundings of eps/2), w = 1/(E - u^r)
    (1, a sum of non-negative terms and a division); boosted: gamma = -<u, O> (2.5: five
    terms), each row's coefficient <u, e>/(1 + gamma) (3.5) and the row and energy it forms
    (1)."""
    rnd = exact_rounding if rounding is None else rounding
    a = jnp.abs
    hr = h(r, R) if hr is None else hr
    r_hat, th_hat, ph_hat = unit_vectors(theta, phi)
    zero = jnp.zeros_like(r)
    one = jnp.ones_like(r)
    e_th = jnp.stack([zero, zero, one, zero])
    e_ph = jnp.stack([zero, zero, zero, one])
    if radial:
        E = rnd("E_obs", hr * u[0] - u[1], 1.0, lambda: a(hr * u[0]) + a(u[1]))
        uu, e_out = radial_vectors(E, u[1])
        if rounding is not None:  # w = 1/(E - u^r), shared by both rows
            w = rnd("w", uu[0], 1.0, lambda: a(uu[0]))
            uu, e_out = uu.at[0].set(w), e_out.at[0].set(w)
        # h w - u_r = E and, with h w = E + u_r (normalisation), h w - E = u_r.
        en_u, en_out, en_th, en_ph = E, u[1], zero, zero
    else:
        O, N = canonic_vectors(hr)

        def inner_terms(x, y):  # |terms| of ef_inner(x, y)
            return (a(hr * x[0] * y[0]) + a(x[0] * y[1]) + a(x[1] * y[0]) + a(x[2] * y[2])
                    + a(x[3] * y[3]))  # fmt: skip

        gamma = rnd("gamma", -ef_inner(u, O, hr), 2.5, lambda: inner_terms(u, O))
        s = jnp.sqrt(jnp.abs(hr))
        outside = hr > 0
        en_O, en_N = jnp.where(outside, s, zero), jnp.where(outside, zero, -s)
        en_u = rnd("E_obs", hr * u[0] - u[1], 1.0, lambda: a(hr * u[0]) + a(u[1]))

        def boost(k, e, en_e):
            c = ef_inner(u, e, hr) / (1.0 + gamma)
            c = rnd(f"coef{k}", c, 3.5, lambda: inner_terms(u, e) / a(1.0 + gamma))
            row = rnd(f"row{k}", e + c * (u + O), 1.0, lambda: a(e) + a(c) * (a(u) + a(O)))
            en = rnd(f"en{k}", en_e + c * (en_u + en_O), 1.0,
                     lambda: a(en_e) + a(c) * (a(en_u) + a(en_O)))  # fmt: skip
            return row, en

        (e_out, en_out), (e_th, en_th), (e_ph, en_ph) = (
            boost(0, N, en_N), boost(1, e_th, zero), boost(2, e_ph, zero)
        )  # fmt: skip
        uu = u
    rows = (uu, e_ph, e_th, -e_out)
    energies = (en_u, en_ph, en_th, -en_out)
    return rows, energies, (r_hat, th_hat, ph_hat)
