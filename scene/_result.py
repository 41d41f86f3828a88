"""The per-pixel result type shared by both renderers (so the harness compares like with like)."""

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from ._status import Status


class RenderResult(eqx.Module):
    """Per-pixel result, every field (height, width, ...). Shared by both renderers.

    **Fields:**

    - `status`: (h, w) int32, `Status` codes.
    - `landing`: (h, w, 3) unit landing direction on the sphere, global Cartesian.
    - `colour`: (h, w, 3) linear RGB, float32; 0 where status != SPHERE.
    - `dphi`: (h, w) swept orbital angle (windings included), 0 where not SPHERE.
    - `impact`: (h, w) b = |L|/|E| of each pixel's photon.
    - `steps`: (h, w) solver steps (0 for table or analytic lookups).
    - `null_residual`: (h, w) the ray's null-condition residual at its end.
    - `ang_mom_residual`: (h, w) the ray's angular-momentum residual at its end.
    - `uncertainty`: (h, w) rad: a bound on the landing direction's own error (the
      reference's elliptic formulation with uncertainty=True; docs/physics.md §13), 0 off the
      sphere; None when not computed (the fast path, the ODE formulations, a render without
      it).
    - `g`: (h, w) the frequency ratio g = nu_observed / nu_emitted of each SPHERE pixel's
      photon (float64 in the reference, the fast path's dtype there), 0 off the sphere; None
      when the scene's sky has shift = "none" (docs/physics.md §16).
    - `magnification`: (h, w) the signed lensing magnification dOmega_view / dOmega_sky of each
      SPHERE pixel (negative where the image is mirrored), 0 elsewhere; from the fast path's
      footprint Jacobian (SigmaConfig.footprint); None when not computed (docs/physics.md §17).
    - `disk_radius`, `disk_phi`, `disk_hit`, `disk_g`: the thin disk's crossings
      k = 0 .. max_order (docs/physics.md §19), each (h, w, K) with K = max_order + 1; None in
      a scene without a disk. disk_radius: r at the crossing (float64 in the reference; NaN
      where the ray has ended before it); disk_phi: its global azimuth atan2(y, x) (rad; NaN
      where disk_radius is); disk_hit: whether it lies on the disk (r_inner <= r <= r_outer);
      disk_g: the frequency ratio nu_obs / nu_emit of the disk's matter there, 0 off the disk.
      The colour composites them (opaque: the first hit; thin: every hit).
    """

    status: jnp.ndarray  # int32 Status
    landing: jnp.ndarray  # (h, w, 3) unit landing direction on the sphere, global Cartesian
    colour: jnp.ndarray  # (h, w, 3) linear RGB, float32; 0 where status != SPHERE
    dphi: jnp.ndarray  # swept orbital angle (windings included), 0 where not SPHERE
    impact: jnp.ndarray  # b = |L|/|E| of each pixel's photon
    steps: jnp.ndarray  # solver steps (0 for table or analytic lookups)
    null_residual: jnp.ndarray
    ang_mom_residual: jnp.ndarray
    uncertainty: jnp.ndarray | None = None
    g: jnp.ndarray | None = None
    magnification: jnp.ndarray | None = None
    disk_radius: jnp.ndarray | None = None
    disk_phi: jnp.ndarray | None = None
    disk_hit: jnp.ndarray | None = None
    disk_g: jnp.ndarray | None = None

    def counts(self) -> dict:
        """The number of pixels of each status: a dict from every `Status` name to an int."""
        s = np.asarray(self.status)
        return {st.name: int(np.sum(s == st)) for st in Status}


def angle_between(a, b):
    """Angle (rad) between unit vectors, computed stably as atan2(|a x b|, a . b).

    (arccos of the dot product loses half the digits near 0 and pi.)

    **Arguments:**

    - `a`, `b`: unit vectors, (..., 3) arrays that broadcast (converted to NumPy float64).

    **Returns:**

    A NumPy float64 array of the broadcast shape without the last axis, in [0, pi].
    """
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))
