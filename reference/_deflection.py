"""The per-ray reference API (issue 2's contract): `deflection(alpha, r_obs, r_sphere, *,
observer, r_start, R)` -> (status, dphi) for radial observers on the x axis, each ray traced
by the same `trace_ray` as a render's pixels, in the chunks of `_image`.
G = c = 1; lengths in units of R."""

import math

import jax
import jax.numpy as jnp
import numpy as np

import scene as sc

from . import _shard
from ._chunks import run_chunks
from ._config import ReferenceConfig
from ._image import trace_chunk_observers
from ._multiprecision import DIGITS, deflection_mp
from ._precision import require_x64
from ._uncertainty import BOUND_CHUNK, kind_index, trace_uncertainty_observers, velocity_rounding


def _validated(alpha, r_obs, r_sphere, observer, r_start, R):
    """The per-ray APIs' inputs, checked (errors name the value and the rule) and flattened:
    (shape, alpha, r_obs, r_sphere, r_start or None, R, kind), kind the observer's
    `scene.RadialKind` (the name resolved once, here)."""
    kind = sc.radial_kind(observer)
    R = float(R)
    if not (math.isfinite(R) and R > 0):
        raise ValueError(f"R must be finite and > 0, got R={R!r}.")
    a, ro, r_sph = np.broadcast_arrays(
        np.asarray(alpha, np.float64),
        np.asarray(r_obs, np.float64),
        np.asarray(r_sphere, np.float64),
    )
    shape = a.shape
    a, ro, r_sph = a.ravel(), ro.ravel(), r_sph.ravel()
    if not np.all(np.isfinite(a)):
        raise ValueError(f"alpha must be finite, got {a[~np.isfinite(a)][:3]}.")
    if np.any((a < 0) | (a > math.pi)):
        raise ValueError(f"alpha must lie in [0, pi] rad, got {a[(a < 0) | (a > math.pi)][:3]}.")
    if not np.all(np.isfinite(ro) & (ro > 0)):
        raise ValueError(
            f"r_obs must be finite and > 0, got {ro[~(np.isfinite(ro) & (ro > 0))][:3]}."
        )
    bad = np.isnan(r_sph) | ~(r_sph > R)
    if np.any(bad):
        raise ValueError(f"r_sphere must be > R = {R} (or inf), got {r_sph[bad][:3]}.")
    if np.any(r_sph == ro):
        raise ValueError("r_obs must differ from r_sphere (the observer cannot sit on the sphere).")
    rst = None
    if kind is sc.CANONIC:
        if np.any(ro == R):
            raise ValueError(
                f"canonic observer exactly on the horizon (r_obs = R = {R}) is "
                "undefined because h(R) = 0; use R*(1 +- 1e-6) or observer='fall'."
            )
        if r_start is not None:
            raise ValueError("r_start applies only to observer='fall'.")
    elif kind.needs_r_start:
        if r_start is None:
            raise ValueError("observer='fall' needs r_start (the radius of rest).")
        rst = np.broadcast_to(np.asarray(r_start, np.float64), shape).ravel()
        if not np.all(np.isfinite(rst) & (rst > R)):
            raise ValueError(f"r_start must be finite and > R = {R}, got {rst[~(rst > R)][:3]}.")
        if np.any(ro > rst):
            raise ValueError(
                f"fall from rest at r_start needs r_obs <= r_start, got r_obs="
                f"{ro[ro > rst][:3]} > r_start={rst[ro > rst][:3]}."
            )
    elif r_start is not None:
        raise ValueError("r_start applies only to observer='fall'.")
    return shape, a, ro, r_sph, rst, R, kind


def _bucketed(chunk, a, *more, minimum=_shard.MIN_BUCKET):
    """(n, chunk, arrays): a call of n rays that fits in one chunk is padded to m rays, n
    rounded up to a power of two (at least `minimum`), and runs as one chunk of m; a larger
    call runs in chunks of the configured size as given (`run_chunks` pads the last). Programs
    compile once per array shape, so calls of nearby sizes share them: the conformance set's
    55 calls of 1 to 450 rays compiled 55 times (40 s) before. The padding repeats the first
    ray (valid input); rays are independent, and callers keep the first n results."""
    n = a.size
    m = max(minimum, 1 << (n - 1).bit_length())
    if m > chunk:
        return n, _shard.chunk_multiple(chunk), [a, *more]
    m = _shard.chunk_multiple(m)

    def pad(v):
        return None if v is None else np.concatenate([v, np.broadcast_to(v[:1], (m - n,))])

    return n, m, [pad(v) for v in (a, *more)]


def _per_ray(program, a, ro, r_sph, rst, kind, R, chunk, extra=()):
    """program(tetrads, xs, dirs, R, r_spheres, energies, *extra) over the flat rays in padded
    chunks (extra: more per-ray arrays, as `reference.radius_at`'s swept angles)
    (split over the local devices and the processes, `reference._shard`; `_bucketed`): each
    ray's radial observer at (r_obs, 0, 0), looking at alpha from the direction of the centre
    in the (right = +phi-hat, forward = centre) plane; energies: the tetrads' Killing
    energies."""
    n, chunk, (a, ro, r_sph, rst, *extra) = _bucketed(chunk, a, ro, r_sph, rst, *extra)
    u = sc.radial_velocity(kind, ro, rst, R=R)
    zeros = np.zeros_like(ro)
    tetrads = jax.vmap(lambda r, uu: sc.tetrad_at(r, 0.0, 0.0, uu, R, True))(
        jnp.asarray(ro), jnp.asarray(u)
    )
    energies = jax.vmap(lambda r, uu: sc.tetrad_energies_at(r, 0.0, 0.0, uu, R, True))(
        jnp.asarray(ro), jnp.asarray(u)
    )
    xs = np.stack([ro, zeros, zeros], axis=-1)

    def run(rr, f, xx, d, r_s, en, *ex):
        return program(f, xx, d, rr, r_s, en, *ex)

    per_ray = [tetrads, xs, _directions(a), r_sph, energies, *extra]
    ray = run_chunks(run, [jnp.asarray(R)], per_ray, a.size, chunk, desc="per ray")
    return jax.tree.map(lambda v: v[:n], ray)


def _directions(a):
    """The per-ray API's unit directions at alpha from the centre: (sin, 0, cos) in (right =
    +phi-hat, up, forward = centre)."""
    return np.stack([np.sin(a), np.zeros_like(a), np.cos(a)], axis=-1)


def deflection(
    alpha,
    r_obs,
    r_sphere,
    *,
    observer="canonic",
    r_start=None,
    R=1.0,
    formulation="elliptic",
    config: ReferenceConfig | None = None,
    digits: int = DIGITS,
):
    """Per-ray reference: the fate and swept angle of backward rays from radial observers.

    Each ray's radial observer sits at (r_obs, 0, 0) on the x axis; the ray is traced by the same
    `trace_ray` as a render's pixels, in the chunks of `reference.render`. `alpha`, `r_obs`,
    `r_sphere` (and `r_start`) broadcast against each other.

    **Arguments:**

    - `alpha`: angle (rad, in [0, pi]) between the viewing direction and the direction of the
      centre in the observer's rest space.
    - `r_obs`: the observers' radii (finite, > 0; a canonic observer not exactly at R).
    - `r_sphere`: the sky sphere's radii (> R, or inf), different from `r_obs`.
    - `observer` (keyword-only): "canonic" (default), "fall" (from rest at `r_start`) or "rain"
      (or a `scene.RadialKind`).
    - `r_start` (keyword-only): the radius of rest of observer="fall" (finite, > R and >=
      `r_obs`); None (default) for the other observers.
    - `R` (keyword-only): the horizon radius (finite, > 0; default 1.0).
    - `formulation` (keyword-only): the integrator, "elliptic" (default), "kerr_schild" or
      "binet" (see `ReferenceConfig`), or "mpmath": the same orbit integrals in mpmath at
      `digits` significant digits, the float inputs converted exactly (`reference._multiprecision`;
      slow, for spot checks of any ray).
    - `config` (keyword-only): a `ReferenceConfig` (its formulation is used); None (default):
      `ReferenceConfig(formulation=formulation)`.
    - `digits` (keyword-only): mpmath's working precision for formulation="mpmath", an integer
      in [16, 10000] (default 40).

    **Returns:**

    A tuple `(status, dphi)` of numpy arrays of the broadcast shape: `status` int32
    `scene.Status` codes; `dphi` float64, the total orbital angle swept from the observer to the
    landing point, windings included, not reduced mod 2 pi; meaningful where status ==
    Status.SPHERE (0 elsewhere).

    **Raises:**

    - `ValueError` naming the value and the rule for inputs outside the ranges above, r_start
      given for an observer other than "fall" (or missing for it), a `config` with
      formulation="mpmath", or a `formulation` that differs from `config`'s.
    - `RuntimeError` unless JAX runs in float64 (`require_x64`).
    """
    require_x64()
    shape, a, ro, r_sph, rst, R, kind = _validated(alpha, r_obs, r_sphere, observer, r_start, R)
    if formulation == "mpmath":
        if config is not None:
            raise ValueError("formulation='mpmath' takes no config (it has no solver).")
        if isinstance(digits, bool) or not isinstance(digits, int) or not 16 <= digits <= 10_000:
            raise ValueError(f"digits must be an integer in [16, 10000], got {digits!r}.")
        st, dp = deflection_mp(a, ro, r_sph, kind, rst, R, digits)
        return st.reshape(shape), dp.reshape(shape)
    cfg = config or ReferenceConfig(formulation=formulation)
    if config is not None and formulation != "elliptic" and config.formulation != formulation:
        raise ValueError("pass the formulation either in formulation= or in config, not both.")
    if a.size == 0:
        return np.zeros(shape, np.int32), np.zeros(shape)
    ray = _per_ray(
        lambda f, xx, d, rr, r_s, en: trace_chunk_observers(f, xx, d, rr, r_s, cfg, en),
        a,
        ro,
        r_sph,
        rst,
        kind,
        R,
        cfg.chunk,
    )
    return ray.status.reshape(shape), ray.dphi.reshape(shape)


def uncertainty(alpha, r_obs, r_sphere, *, observer="canonic", r_start=None, R=1.0):
    """Per-ray bound on |dphi - exact| of the elliptic formulation's `deflection`.

    Exact means the result for the float inputs taken exactly: first-order propagation of the
    rounding of every float64 quantity the elliptic path computes, by reverse-mode autodiff over
    its rounding sites (`reference._uncertainty`, docs/physics.md §13).

    **Arguments:**

    As `deflection` (`alpha`, `r_obs`, `r_sphere`, broadcasting; keyword-only `observer`,
    `r_start`, `R`), with the same rules.

    **Returns:**

    The bound (rad) as a numpy float64 array of the broadcast shape: 0 where the ray does not
    reach the sphere; inf where it cannot be bounded (a singular derivative).

    **Raises:**

    - `ValueError` for inputs `deflection` refuses.
    - `RuntimeError` unless JAX runs in float64 (`require_x64`).
    """
    require_x64()
    shape, a, ro, r_sph, rst, R, kind = _validated(alpha, r_obs, r_sphere, observer, r_start, R)
    if a.size == 0:
        return np.zeros(shape)
    rst_ = np.ones_like(ro) if rst is None else rst
    n, chunk, (a, ro, r_sph, rst_) = _bucketed(BOUND_CHUNK, a, ro, r_sph, rst_, minimum=BOUND_CHUNK)
    du = velocity_rounding(kind, ro, rst_, R)

    def run(rr, k, r, r_st, d_u, d, r_s):
        return trace_uncertainty_observers(r, r_st, d_u, d, rr, r_s, k)[0]

    per_ray = [ro, rst_, du, _directions(a), r_sph]
    bound = run_chunks(
        run, [jnp.asarray(R), kind_index(kind)], per_ray, a.size, chunk, desc="uncertainty"
    )
    return np.asarray(bound)[:n].reshape(shape)
