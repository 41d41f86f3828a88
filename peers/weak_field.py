"""A minimal NumPy renderer: first-order weak-field light bending (the example of README,
"Validating your renderer"). Honest about what it is: right to O(R/b) far from the hole,
wrong near the shadow's edge, where the suite's metrics show it.

Orbit to first order in R (M = R/2): u(phi) = sin(phi)/b + (M/b^2)(1 + cos^2 phi), so the
angle swept from the periapsis out to radius r is
    Phi(r) = arccos(b/r) + (R/2b) (2 - b^2/r^2) / sqrt(1 - b^2/r^2)
(2M/b = R/b for each half of a ray from infinity: the Einstein angle 2R/b in all). A static
observer at r_o sees the ray at angle alpha from the centre with b = r_o sin(alpha)/sqrt(1 - R/r_o);
an inward ray sweeps Phi(r_o) + Phi(r_s), an outward one Phi(r_s) - Phi(r_o); inward rays
with b < b_c = 3 sqrt(3)/2 R fall into the hole."""

import numpy as np

import scene as sc
from benchmarks.renderers import Declined
from scene import Status

B_C = 1.5 * np.sqrt(3.0)  # critical impact parameter in units of R


def _swept(b, r, R):
    q = np.clip(b / r, 0.0, 1.0 - 1e-12)  # at the periapsis itself the first order diverges
    return np.arccos(q) + (R / (2.0 * b)) * (2.0 - q * q) / np.sqrt(1.0 - q * q)


class WeakField:
    """The renderer: name, version, supports, render, deflection (benchmarks.renderers)."""

    name = "weak-field"
    version = "1.0"

    def supports(self, scene):
        o = scene.observer
        if o.kind != "canonic":
            return f"static (canonic) observers only, not {o.kind!r}"
        if not float(o.r) >= 10.0 * float(scene.R):
            return f"weak field: the observer must be at r >= 10 R, got r = {float(o.r):g} R"
        if not float(scene.r_sphere) > float(o.r):
            return "the sky sphere must lie outside the observer"
        return True

    def deflection(self, alpha, r_obs, r_sphere, *, observer="canonic", r_start=None, R=1.0):
        if observer != "canonic":
            raise Declined(f"weak-field: canonic observers only, got {observer!r}")
        if np.any(np.asarray(r_obs) < 10.0 * R):
            raise Declined("weak field: observers at r >= 10 R only")
        alpha, r_o, r_s = np.broadcast_arrays(
            *(np.asarray(v, float) for v in (alpha, r_obs, r_sphere))
        )
        b = r_o * np.sin(alpha) / np.sqrt(1.0 - R / r_o)
        b = np.maximum(b, 1e-300)
        inward = alpha < np.pi / 2
        with np.errstate(divide="ignore", invalid="ignore"):
            dphi = np.where(
                inward, _swept(b, r_s, R) + _swept(b, r_o, R), _swept(b, r_s, R) - _swept(b, r_o, R)
            )
        hole = inward & (b < B_C * R)
        status = np.where(hole, Status.HOLE, Status.SPHERE).astype(np.int32)
        return status, np.where(hole, 0.0, dphi)

    def render(self, scene):
        o, R = scene.observer, float(scene.R)
        E = np.asarray(sc.tetrad(o))[1:, 1:]  # rows: e_right, e_up, e_forward (global x, y, z)
        x = np.asarray(o.position())
        r = np.linalg.norm(x)
        r_hat = x / r
        c = np.linalg.solve(E.T, -r_hat)  # the direction of the centre in the rest frame
        c /= np.linalg.norm(c)
        d = np.asarray(sc.pixel_directions(scene.camera), float)  # (H, W, 3) rest frame
        cos_a = np.clip(d @ c, -1.0, 1.0)
        g = (d - cos_a[..., None] * c) @ E  # the transverse part, in global axes
        g -= (g @ r_hat)[..., None] * r_hat
        n = np.linalg.norm(g, axis=-1, keepdims=True)
        t = np.where(n > 0, g / np.where(n > 0, n, 1.0), 0.0)  # the ray's in-plane tangent
        status, dphi = self.deflection(np.arccos(cos_a), r, float(scene.r_sphere), R=R)
        landing = np.cos(dphi)[..., None] * r_hat + np.sin(dphi)[..., None] * t
        return {"status": status, "landing": landing}


renderer = WeakField()
