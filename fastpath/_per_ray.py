"""The fast path's per-ray entry points, mirroring `reference.deflection` and
`reference.radius_at`: one table per distinct observer and sky sphere, read along given
viewing directions. G = c = 1; lengths in units of R."""

import math

import jax.numpy as jnp
import numpy as np

import scene as sc

from ._api import _prepared
from ._families import resolve


def _observer_groups(ro, r_sph, rst):
    """(unique (r_obs, r_sphere, r_start) rows, each ray's row index, of ro's shape): one
    table per distinct observer and sphere. r_start is NaN where there is none, and NaN rows
    are never equal in np.unique (which built one table per ray before), so it is keyed as
    -inf there and given back as NaN."""
    keys = np.stack([ro.ravel(), r_sph.ravel(), np.where(np.isnan(rst), -np.inf, rst).ravel()], -1)
    uniq, inv = np.unique(keys, axis=0, return_inverse=True)
    uniq[:, 2] = np.where(uniq[:, 2] == -np.inf, np.nan, uniq[:, 2])
    return uniq, inv.reshape(ro.shape)


def _groups(cfg, observer, a, ro, r_sph, r_start, R):
    """Per distinct observer and sphere (`_observer_groups`): (its rays' mask, their (n, 3)
    rest-space directions (sin alpha, 0, cos alpha), the observer, r_sphere, its table), after
    the checks both per-ray functions share: alpha in [0, pi], the configuration's refusal of
    the observer, r_sphere > R and != r_obs."""
    kind = sc.radial_kind(observer)  # the radial observers of the per-ray API
    rst = np.broadcast_to(np.asarray(r_start if r_start is not None else np.nan, float), a.shape)
    if np.any((a < 0) | (a > math.pi) | ~np.isfinite(a)):
        raise ValueError("alpha must lie in [0, pi] rad.")
    uniq, inv = _observer_groups(ro, r_sph, rst)
    for j, (r0, r1, r2) in enumerate(uniq):
        o = kind.observer(r0, r2 if kind.needs_r_start else None, R=R)
        reason = cfg.refusal(o)
        if reason:
            raise ValueError(reason)
        if not (r1 > R) or r1 == r0:
            raise ValueError(f"r_sphere must be > R = {R} and differ from r_obs, got {r1}.")
        table = _prepared(o, r1, R, cfg, None)
        m = inv == j
        d = jnp.stack([jnp.sin(a[m]), jnp.zeros(m.sum()), jnp.cos(a[m])], axis=-1)
        yield m, d, o, r1, table


def deflection(alpha, r_obs, r_sphere, *, config="thesis", observer="canonic", r_start=None, R=1.0):
    """Per-ray fast path mirroring `reference.deflection`: (status, dphi) through the table.

    One table is built per distinct (r_obs, r_sphere, r_start). `alpha`, `r_obs` and `r_sphere`
    broadcast against each other.

    **Arguments:**

    - `alpha`: angle (rad, in [0, pi]) between the viewing direction and the direction of the
      centre in the observer's rest space.
    - `r_obs`: the observers' radii.
    - `r_sphere`: the sky sphere's radii (> R, different from `r_obs`).
    - `config` (keyword-only): a configuration name (`configurations()`; default "thesis") or a
      `FastConfig`.
    - `observer` (keyword-only): "canonic" (default), "fall" (from rest at `r_start`) or "rain".
    - `r_start` (keyword-only): the radius of rest of observer="fall", broadcast to the shape
      of the other inputs; None (default) otherwise.
    - `R` (keyword-only): the horizon radius (default 1.0).

    **Returns:**

    A tuple `(status, dphi)` of numpy arrays of the broadcast shape: `status` int32
    `scene.Status` codes, `dphi` float64 (0 off the sphere).

    **Raises:**

    - `ValueError` for an observer other than "canonic", "rain" or "fall", alpha outside
      [0, pi], an r_sphere not > R or equal to r_obs, and the configuration's refusals.
    """
    cfg = resolve(config)
    a, ro, r_sph = np.broadcast_arrays(
        np.asarray(alpha, float), np.asarray(r_obs, float), np.asarray(r_sphere, float)
    )
    status = np.zeros(a.shape, np.int32)
    dphi = np.zeros(a.shape)
    for m, d, o, r1, table in _groups(cfg, observer, a, ro, r_sph, r_start, R):
        st_, dp = cfg.deflection(o, d, r1, table)
        status[m], dphi[m] = np.asarray(st_), np.asarray(dp, float)
    return status, dphi


def radius_at(alpha, phi, r_obs, r_sphere, *, config="sigma", observer="canonic", r_start=None,
              R=1.0):  # fmt: skip
    """Per-ray fast path mirroring `reference.radius_at`: the radius along the backward ray
    after it has swept the orbital angle phi, through the configuration's disk table.

    The ray is `deflection`'s; phi is the in-plane angle swept from the observer (rad). The
    table is the one a disk scene's pixels read (`fastpath._sigma_disk`, docs/physics.md
    §20) with crossings k = 0, 1, 2, so phi must lie in [0, 3 pi); the ray's end is its
    status's, as for a pixel. One table is built per distinct (r_obs, r_sphere, r_start).

    **Arguments:**

    - `alpha`, `r_obs`, `r_sphere`: as `deflection` (broadcasting with `phi`).
    - `phi`: the swept angle (rad), in [0, 3 pi).
    - `config` (keyword-only): a configuration with a disk table (the sigma family; default
      "sigma"), a name or a `FastConfig`.
    - `observer`, `r_start`, `R` (keyword-only): as `deflection`.

    **Returns:**

    A numpy float64 array of the broadcast shape: the radius (units of R; computed in the
    configuration's dtype), NaN where the ray has ended before phi.

    **Raises:**

    - `ValueError` for `deflection`'s refusals, phi outside [0, 3 pi), and a configuration
      without a disk table (its reason: the thesis's table has no radius along the ray;
      "exact" solves its crossings per pixel, as `reference.radius_at` does per ray).
    """
    cfg = resolve(config)
    if cfg.disk_refusal():
        label = repr(config) if isinstance(config, str) else f"of the {cfg.family} family"
        raise ValueError(f"config {label}: {cfg.disk_refusal()}.")
    a, p, ro, r_sph = np.broadcast_arrays(*(np.asarray(v, float) for v in (alpha, phi, r_obs,
                                                                         r_sphere)))  # fmt: skip
    if np.any(~(p >= 0) | ~(p < 3 * math.pi)):
        raise ValueError(
            "phi must lie in [0, 3 pi) rad: the disk table holds the crossings k = 0, 1, 2."
        )
    out = np.full(a.shape, np.nan)
    for m, d, o, _, table in _groups(cfg, observer, a, ro, r_sph, r_start, R):
        out[m] = np.asarray(cfg.radius_rays(o, d, p[m], table), float)
    return out
