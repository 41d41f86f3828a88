"""The observer-frame table (beyond the thesis): one deflection table per (r_obs, r_sphere),
shared by every observer at r_obs (canonic, falling, orbiting, inside or outside, at r = R),
indexed by sigma = cos(psi~), a bounded signed form of the inverse impact parameter.

Derivation (docs/physics.md §9). A backward ray leaves r_obs with u0 = 1/r_obs and
v0 = du/dphi; its orbit u(phi) (thesis 4.1) depends on (u0, v0) alone. Define psi~ in [0, pi]
by cot psi~ = v0 / u0 and sigma = cos psi~. From the backward tangent K = d - u built with the
observer's own tetrad (Kerr-Schild Cartesian, regular at r = R):

    sigma = -(k . r_hat) / |k|,   k = spatial part of K,   1/b^2 = u0^2 (1/omega - R u0)

with omega = 1 - sigma^2 = sin^2 psi~ = |k_perp|^2/|k|^2 (|k|^2 = k_r^2 + |k_perp|^2 and
v0/u0 = -k_r/|k_perp|). The landing point is cos(dphi) r_hat + sin(dphi) t_hat with
t_hat = k_perp/|k_perp| and |k_perp|/|k| = sin psi~, so

    landing = A r_hat + Q k_perp/|k|,   A = cos dphi,   Q = sin dphi / sin psi~,

with A and Q smooth (even in psi~, hence analytic in sigma) at the radial rays sigma = +-1:
no arccos, no normalisation of the ray plane, no sin/cos per pixel. The status is decided
exactly per pixel from omega against per-frame thresholds (the turning-point analysis in
terms of z = 1/b^2), so the shadow edge is where the analytic criterion puts it. Nodes are
uniform in w = sign(s) |s|^(1/p), s = sigma - sigma*, graded toward the critical sigma*
(b = b_c), where dphi diverges like -ln|sigma - sigma*|; node values are exact (Carlson R_F).

Stable forms (far observers, docs/physics.md §11): k is taken in the local basis (r_hat,
theta_hat, phi_hat), so k_perp carries no cancellation even when it is 1e-7 of |k|; omega
comes from k_perp, never from 1 - sigma^2; and sigma - sigma* = (omega* - omega)/(sigma +
sigma*) where the two have the same sign. At 1e7 R sigma* = 1 - 3e-14, which float32 (and
nearly float64) rounds to 1, while omega* = 6.7e-14 is exact to working precision.
G = c = 1; lengths in units of R."""

import functools as ft

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from analytic import fate, swept_angle
from scene import Status


class SigmaTable(eqx.Module):
    """The observer-frame table (`build_sigma_table`) and its node map.

    **Fields:**

    - `A`, `Q`, `dphi`: (N,) the values at the nodes (non-SPHERE nodes carry their nearest
      SPHERE node's values so that interpolation next to a status edge stays continuous).
    - `node_status`: (N,) int32 `scene.Status` codes of the nodes.
    - `w_lo`, `inv_dw`, `s_star`: () the node map.
    - `om_c`, `om_s`: () thresholds on omega = 1 - sigma^2 (z = z_c and z = f(u_sphere)),
      om_c = omega* of the critical ray.
    - `r_obs`, `r_sphere`, `R`: () what it was built for.
    - `grading`: the node map's power p (static; default 4).
    - `c`: () the split scale of far observers (`split_scale`), else None. Then nodes
      [0, n_far] cover s in [s_lo, -c] graded toward -c, nodes [n_far, N - 1] cover [-c, s_hi]
      with the node map scaled by c.
    - `n_far`: the number of far nodes (static; default 0: no split).
    """

    A: jnp.ndarray
    Q: jnp.ndarray
    dphi: jnp.ndarray
    node_status: jnp.ndarray
    w_lo: jnp.ndarray
    inv_dw: jnp.ndarray
    s_star: jnp.ndarray
    om_c: jnp.ndarray
    om_s: jnp.ndarray
    r_obs: jnp.ndarray
    r_sphere: jnp.ndarray
    R: jnp.ndarray
    grading: int = eqx.field(static=True, default=4)
    # Far observers (`split_scale`): nodes [0, n_far] cover s in [s_lo, -c] graded toward
    # -c, nodes [n_far, N - 1] cover [-c, s_hi] with the map above scaled by c.
    c: jnp.ndarray | None = None
    n_far: int = eqx.field(static=True, default=0)


def inverse_impact_sq(sigma, r_obs, R, omega=None):
    """z = 1/b^2 = u0^2 (1/omega - R u0), omega = 1 - sigma^2 (pass it where it is known
    more accurately than 1 - sigma^2), of the backward ray with coordinate sigma at r_obs
    (docs/physics.md §9); negative z marks sigma no photon can have (inside R)."""
    u0 = 1.0 / r_obs
    om = 1.0 - sigma * sigma if omega is None else omega
    return u0 * u0 * (1.0 / om - R * u0)


def _thresholds(r_obs, u_s, R):
    """omega = 1 - sigma^2 where z = z_c = 4/(27 R^2) (om_c) and where z = u_s^2 (1 - R u_s)
    (om_s): omega = 1/(z/u0^2 + R u0), with no cancellation at any r_obs."""
    u0 = 1.0 / r_obs
    zc = 4.0 / (27.0 * R * R)
    om_c = 1.0 / (zc / (u0 * u0) + R * u0)
    fs = u_s * u_s * (1.0 - R * u_s)
    om_s = 1.0 / (fs / (u0 * u0) + R * u0)
    return om_c, om_s


def sigma_offset(sigma, omega, s_star, om_star):
    """s = sigma - sigma*, stable: (omega* - omega)/(sigma + sigma*) where sigma and sigma*
    have the same sign (then |sigma + sigma*| >= |sigma|) and sigma^2 > 1/2 (then omega, from
    k_perp, is more accurate than sigma near +-1); the plain difference otherwise, where
    sigma itself is the accurate one (using the quotient there made p90 of "sigma" 50% worse
    on the catalogue)."""
    same = (sigma * s_star > 0) & (omega < 0.0625)
    den = jnp.where(same, sigma + s_star, 1.0)
    return jnp.where(same, (om_star - omega) / den, sigma - s_star)


# Far observers: the critical scale omega* ~ 27 R^2 / 4 r^2 shrinks, and a field of view a few
# shadow radii wide spans |s| <~ 100 omega*, which the map above, spread over s in [-2, 0],
# reaches with a handful of nodes (9 of 2048 for 8 shadow radii at 1e6 R). Where SPLIT_K
# omega* < 1 (r_obs >~ 260 R) the table splits: a quarter of the nodes for s < -c, c =
# SPLIT_K omega* (angles beyond ~100 shadow radii: weak, smooth deflection), three quarters
# for [-c, s_hi].
SPLIT_K = 1e4


def split_scale(r_obs, R) -> float | None:
    """c = SPLIT_K omega* where it is below 1 (the table splits there), else None (host
    floats)."""
    c = SPLIT_K * _thresholds(r_obs, 0.0, R)[0]
    return c if c < 1.0 else None


def build_sigma_table(r_obs, r_sphere, R, *, table_size=4096, grading=4) -> SigmaTable:
    """The exact node values of the observer-frame table for r_obs and r_sphere.

    Its exact node values compile once per power of two of table_size (`node_bucket`); the
    node map, cheap, once per (table_size, grading) and per whether the observer is far enough
    for the split node map (`split_scale`).

    **Arguments:**

    - `r_obs`: the observer's radius (any r > 0, r = R included).
    - `r_sphere`: the sky sphere's radius (may be inf).
    - `R`: the horizon radius.
    - `table_size` (keyword-only): the number of nodes N (default 4096).
    - `grading` (keyword-only): the node map's power p (default 4).

    **Returns:**

    A `SigmaTable` of N nodes, float64 (float32 when JAX's x64 is off).
    """
    r_obs, R = float(r_obs), float(R)
    # numpy scalars, not jnp arrays: each jnp.asarray (and jnp.zeros for the dtype) is a
    # dispatch of its own (measured: docs/performance.md).
    dt = np.float64 if jax.config.jax_enable_x64 else np.float32
    n_far = table_size // 4 if split_scale(r_obs, R) is not None and table_size >= 16 else 0
    args = (np.asarray(r_obs, dt), np.asarray(r_sphere, dt), np.asarray(R, dt))
    return _build(*args, table_size, grading, n_far)


def nearest_source(ok):
    """Per node, the index of the nearest node where ok holds (itself where it does; the
    earlier one on a tie; clipped into range where none does)."""
    n = ok.shape[0]
    idx = jnp.arange(n)
    prev = jax.lax.cummax(jnp.where(ok, idx, -1))
    nxt = jax.lax.cummin(jnp.where(ok, idx, n), reverse=True)
    use_prev = (prev >= 0) & ((nxt >= n) | (idx - prev <= nxt - idx))
    return jnp.clip(jnp.where(ok, idx, jnp.where(use_prev, prev, nxt)), 0, n - 1)


def node_rays(r_obs, r_sphere, R, n: int, grading: int, n_far: int = 0) -> dict:
    """The table's node rays (traced inside a jitted builder): the node map's scalars and per
    node sigma, omega (floored, `one_m`), b, (du/dphi)^2 at the observer (`v2`) and whether
    the ray is outward, as `_build` makes them (the disk's table, `_sigma_disk`, reads the
    same nodes)."""
    u0 = 1.0 / r_obs
    u_s = jnp.where(jnp.isfinite(r_sphere), 1.0 / r_sphere, 0.0)
    om_c, om_s = _thresholds(r_obs, u_s, R)
    # The critical ray is inward (sigma > 0) from outside the photon sphere, outward inside.
    sgn = jnp.where(r_obs > 1.5 * R, 1.0, -1.0)
    s_star = sgn * jnp.sqrt(jnp.maximum(1.0 - om_c, 0.0))
    # 1 -+ sigma*, stable when |sigma*| is near 1 (1 - sigma*^2 = om_c).
    one_m_star = jnp.where(s_star > 0, om_c / (1.0 + s_star), 1.0 - s_star)
    one_p_star = jnp.where(s_star < 0, om_c / (1.0 - s_star), 1.0 + s_star)
    p = float(grading)
    dt = r_obs.dtype
    c = SPLIT_K * om_c if n_far else jnp.ones_like(om_c)
    # Near map (all nodes without the split): w = sign(s) (|s|/c)^(1/p) on [-c, s_hi], or on
    # [s_lo, s_hi] with c = 1.
    w_lo = -1.0 if n_far else -(one_p_star ** (1.0 / p))
    w_lo = jnp.asarray(w_lo, dt)
    w_hi = (one_m_star / c) ** (1.0 / p)
    w = jnp.linspace(0.0, 1.0, n - n_far, dtype=dt) * (w_hi - w_lo) + w_lo
    s = c * jnp.sign(w) * jnp.abs(w) ** p
    if n_far:
        # Far map: v = ((|s| - c)/(|s_lo| - c))^(1/p) from 1 at s_lo down to 0 at -c (the
        # near map's first node, shared).
        v = jnp.linspace(1.0, 0.0, n_far + 1, dtype=dt)[:-1]
        s = jnp.concatenate([-(c + (one_p_star - c) * v**p), s])
    sigma = jnp.clip(s_star + s, -1.0, 1.0)
    # omega = 1 - sigma^2 = om_c - s (2 sigma* + s) on sigma*'s side; floored away from the
    # radial rays sigma = +-1 (b = 0), whose limits the nodes next to them carry: a relative
    # floor of 1e-6 om_c keeps every node's b distinct and Q = sin(dphi)/sin(psi~) finite.
    same = sigma * s_star > 0
    om = jnp.where(same, om_c - s * (2.0 * s_star + s), 1.0 - sigma * sigma)
    one_m = jnp.maximum(om, jnp.minimum(1e-6 * om_c, 1e-12))
    z = inverse_impact_sq(sigma, r_obs, R, one_m)
    b = 1.0 / jnp.sqrt(jnp.maximum(z, 1e-300))
    # (du/dphi)^2 = u0^2 cot^2(psi~) at the observer: the stable form at the photon sphere;
    # nodes no photon can have (z <= 0, inside R) keep the form from b
    v2_b = jnp.maximum(1.0 / (b * b) - u0 * u0 * (1.0 - R * u0), 0.0)
    v2 = jnp.where(z > 0, u0 * u0 * sigma * sigma / one_m, v2_b)
    return dict(u0=u0, u_s=u_s, om_c=om_c, om_s=om_s, s_star=s_star, w_lo=w_lo, w_hi=w_hi,
                c=c, sigma=sigma, one_m=one_m, b=b, v2=v2, outward=sigma <= 0)  # fmt: skip


# A table's per-node program (the exact node values: Carlson's swept angle here, the disk's
# rows in `_sigma_disk`) compiles in seconds; it used to compile once per (table size,
# grading, split), 76 times in the tests. It runs at the node count rounded up to a power of
# two (`node_bucket`), the node map and the finish (cheap) in programs of their own, so one
# compile serves every grading and split and every size up to the bucket. Each node's value is
# its own arithmetic whatever the batch (the Carlson and Jacobi loops freeze the elements that
# have converged), and the pieces meet where no product crosses them (b, v2 and one_m end in a
# division, a select and a max, which FMA contraction cannot absorb): the table is the same bit
# for bit at every bucket (tests/test_fastpath_sigma.py). One call, not fixed chunks: a chunk
# per call costs ~4.5 ms of loop overhead each on this CPU (8192 nodes: 12 ms in one call, 28
# ms in 512-node chunks), and the frame of a moving observer builds its table every frame.
MIN_BUCKET = 512


def node_bucket(n: int) -> int:
    """The node count a table's per-node programs run at: n rounded up to a power of two, at
    least `MIN_BUCKET` (the nodes past n repeat the last one and are cut off)."""
    return max(MIN_BUCKET, 1 << (int(n) - 1).bit_length())


@ft.partial(jax.jit, static_argnames=("n", "grading", "n_far", "bucket"))
def padded_nodes(r_obs, r_sphere, R, n: int, grading: int, n_far: int, bucket: int):
    """`node_rays`, and its per-node b, outward, v2 and one_m padded to `bucket` nodes with
    copies of the last node (the per-node programs' input)."""
    nr = node_rays(r_obs, r_sphere, R, n, grading, n_far)

    def pad(a):
        return jnp.concatenate([a, jnp.broadcast_to(a[-1:], (bucket - n,))])

    return nr, {k: pad(nr[k]) for k in ("b", "outward", "v2", "one_m")}


@jax.jit
def _node_values(u0, u_s, R, r_obs, b, outward, v2, one_m):
    status, dphi = swept_angle(u0, u_s, b, outward, R, v2, r_obs)
    ok = (status == Status.SPHERE) & jnp.isfinite(dphi) & (dphi < 1e3)
    A = jnp.cos(dphi)
    Q = jnp.sin(dphi) / jnp.sqrt(one_m)
    return status.astype(jnp.int32), ok, A, Q, jnp.where(ok, dphi, 0.0)


@ft.partial(jax.jit, static_argnames=("n", "grading", "n_far"))
def _finish(nr, values, r_obs, r_sphere, R, n: int, grading: int, n_far: int) -> SigmaTable:
    status, ok, A, Q, dphi = (v[:n] for v in values)
    # Nearest SPHERE node's values for the others (continuity at status edges).
    src = nearest_source(ok)
    any_ok = jnp.any(ok)
    A, Q, dphi_f = (jnp.where(any_ok, a[src], 0.0) for a in (A, Q, dphi))
    return SigmaTable(
        A=A,
        Q=Q,
        dphi=dphi_f,
        node_status=status,
        w_lo=nr["w_lo"],
        inv_dw=(n - n_far - 1) / (nr["w_hi"] - nr["w_lo"]),
        s_star=nr["s_star"],
        om_c=nr["om_c"],
        om_s=nr["om_s"],
        r_obs=r_obs,
        r_sphere=r_sphere,
        R=R,
        grading=grading,
        c=nr["c"] if n_far else None,
        n_far=n_far,
    )


def _build(r_obs, r_sphere, R, n: int, grading: int, n_far: int = 0, bucket=None) -> SigmaTable:
    """The table of n nodes (scalar arrays in the table's dtype), its per-node program run at
    `bucket` nodes (default `node_bucket(n)`; any bucket >= n gives the same table)."""
    bucket = node_bucket(n) if bucket is None else int(bucket)
    nr, p = padded_nodes(r_obs, r_sphere, R, n, grading, n_far, bucket)
    values = _node_values(nr["u0"], nr["u_s"], R, r_obs, p["b"], p["outward"], p["v2"],
                          p["one_m"])  # fmt: skip
    return _finish(nr, values, r_obs, r_sphere, R, n, grading, n_far)


class SigmaConstants(eqx.Module):
    """Everything per frame that the per-pixel status and node coordinate need, in the pixel
    dtype (`sigma_constants`). Computed once outside the per-pixel program: XLA CPU
    otherwise evaluates scalar work (casts, 1/r_obs, comparisons) inside every per-pixel loop
    it fuses them into (docs/performance.md)."""

    s_star: jnp.ndarray
    om_c: jnp.ndarray
    om_s: jnp.ndarray
    w_lo: jnp.ndarray
    inv_dw: jnp.ndarray
    c: jnp.ndarray  # split scale (far tables), else 1
    a_lo1: jnp.ndarray  # a_lo - 1, a_lo = (1 + sigma*)/c (far tables), else 1
    # inner observer, sphere outside it, u_s <= 2/(3R), u_s >= 2/(3R), observer inside R
    flags: jnp.ndarray
    n: int = eqx.field(static=True)
    n_far: int = eqx.field(static=True)
    grading: int = eqx.field(static=True)


def sigma_constants(tab: SigmaTable, dt) -> SigmaConstants:
    """`SigmaConstants` of tab in dtype dt (the same casts and the same arithmetic that
    `sigma_status` and `sigma_coordinate` apply, so results are identical)."""
    R = tab.R
    u0 = 1.0 / tab.r_obs
    us = jnp.where(jnp.isfinite(tab.r_sphere), 1.0 / tab.r_sphere, 0.0)
    flags = jnp.stack(
        [u0 > 2.0 / (3.0 * R), us < u0, us <= 2.0 / (3.0 * R), us >= 2.0 / (3.0 * R), tab.r_obs < R]
    )
    s_star = tab.s_star.astype(dt)
    one = jnp.ones((), dt)
    c = tab.c.astype(dt) if tab.n_far else one
    return SigmaConstants(
        s_star=s_star,
        om_c=tab.om_c.astype(dt),
        om_s=tab.om_s.astype(dt),
        w_lo=tab.w_lo.astype(dt),
        inv_dw=tab.inv_dw.astype(dt),
        c=c,
        a_lo1=(1.0 + s_star) / c - 1.0 if tab.n_far else one,
        flags=flags,
        n=tab.A.shape[0],
        n_far=tab.n_far,
        grading=tab.grading,
    )


def sigma_status(sigma, e_pos, tab: SigmaTable, omega=None):
    """Exact per-pixel status from sigma, omega and the sign of the photon's energy.

    The energy's sign only matters inside the horizon: E <= 0 there is OTHER_UNIVERSE. The
    turning-point analysis (`analytic.fate`) with b replaced by z = 1/b^2, which is decreasing
    in omega: b > b_c <=> omega > om_c; u_s <= u2 (periapsis) <=> u_s <= 2/(3R) and omega <=
    om_s; u_s >= u3 (apoapsis) <=> u_s >= 2/(3R) and omega <= om_s.

    **Arguments:**

    - `sigma`: sigma = -k_r/|k|, any shape, in the pixel dtype.
    - `e_pos`: bool, E > 0 (broadcasting with sigma).
    - `tab`: the `SigmaTable`.
    - `omega`: omega = 1 - sigma^2 (more accurate from k_perp); None (default): computed from
      sigma.

    **Returns:**

    int32 `scene.Status` codes of the broadcast shape.
    """
    om = 1.0 - sigma * sigma if omega is None else omega
    return status_of(sigma_constants(tab, sigma.dtype), sigma, om, e_pos)


def status_of(k: SigmaConstants, sigma, omega, e_pos):
    """`sigma_status` from precomputed `SigmaConstants` (omega given)."""
    inner_obs, sphere_out, us_low, us_high, inside = (k.flags[i] for i in range(5))
    beyond = omega <= k.om_s
    st = fate(
        sigma <= 0,  # outward
        omega > k.om_c,  # real roots: b > b_c
        inner_obs,
        sphere_out,
        ~sphere_out,  # the observer is never on the sphere
        us_low & beyond,
        us_high & beyond,
    )
    st = jnp.where(inside & ~e_pos, int(Status.OTHER_UNIVERSE), st)
    return st.astype(jnp.int32)


def sigma_coordinate(sigma, tab: SigmaTable, omega=None):
    """Fractional node coordinate x in [0, N - 1] of sigma (and omega = 1 - sigma^2 when
    known more accurately; see `sigma_offset`)."""
    return coordinate_of(sigma_constants(tab, sigma.dtype), sigma, omega)


def coordinate_of(k: SigmaConstants, sigma, omega=None):
    """`sigma_coordinate` from precomputed `SigmaConstants`."""
    if omega is None:
        s = sigma - k.s_star
    else:
        s = sigma_offset(sigma, omega, k.s_star, k.om_c)
    return _offset_x(k, s)


def offset_coordinate(s, tab: SigmaTable):
    """Fractional node coordinate x in [0, N - 1] of the offset s = sigma - sigma*."""
    return _offset_x(sigma_constants(tab, s.dtype), s)


def _offset_x(k: SigmaConstants, s):
    n = k.n
    if not k.n_far:
        r = _root(jnp.abs(s), k.grading)
        w = jnp.where(s < 0, -r, r)
        return jnp.clip((w - k.w_lo) * k.inv_dw, 0.0, n - 1.0)
    a = jnp.abs(s) / k.c
    r = _root(a, k.grading)
    w = jnp.where(s < 0, -r, r)
    x_near = k.n_far + (w + 1.0) * k.inv_dw
    # Far map: |s| = c (1 + (a_lo - 1) v^p), a_lo = |s_lo|/c = (1 + sigma*)/c.
    v = _root(jnp.maximum(a - 1.0, 0.0) / k.a_lo1, k.grading)
    x_far = k.n_far * (1.0 - v)
    return jnp.clip(jnp.where(s < -k.c, x_far, x_near), 0.0, n - 1.0)


def node_offset(tab: SigmaTable, x):
    """s = sigma - sigma* at fractional node coordinates x: the inverse of
    `offset_coordinate` (float64; for tests and plots)."""
    x = jnp.asarray(x, tab.w_lo.dtype)
    p = tab.grading
    if not tab.n_far:
        w = tab.w_lo + x / tab.inv_dw
        return jnp.sign(w) * jnp.abs(w) ** p
    w = -1.0 + (x - tab.n_far) / tab.inv_dw
    v = 1.0 - x / tab.n_far
    far = -(tab.c + (1.0 + tab.s_star - tab.c) * jnp.abs(v) ** p)
    return jnp.where(x >= tab.n_far, tab.c * jnp.sign(w) * jnp.abs(w) ** p, far)


def _root(a, p: int):
    """a^(1/p) for a >= 0, by square roots where p allows."""
    if p == 4:
        return jnp.sqrt(jnp.sqrt(a))
    if p == 2:
        return jnp.sqrt(a)
    if p == 1:
        return a
    return a ** (1.0 / p)
