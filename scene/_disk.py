"""A thin accretion disk in the global equatorial plane z = 0 (issue 31): its extent, its
matter (prograde circular geodesics), its emission and how it is composited; shared by every
renderer (one definition of what the disk shows). docs/physics.md §19.

Matter: on the circular geodesic at r, Omega = dphi/dt = sqrt(R / 2 r^3) (prograde: about +z)
and u^t = 1/sqrt(1 - 3R/2r) (Schwarzschild t; the Kerr-Schild t differs by a function of r,
so u^t is the same on a circle). Orbits inside 3 R (the ISCO) are unstable but still
geodesics: r_inner in (1.5 R, 3 R) is accepted (the photon sphere is the limit, u^t -> inf).

The frequency ratio of a crossing: with the backward tangent K = d - u (unit frequency at the
observer, Killing energy E = p_t, angular momentum L = x cross p, `reference.photon`), the
forward photon is k = -K, k . u_obs = -1 and k . u_disk = -u^t (E + Omega L_z), so

    g = nu_obs / nu_emit = 1 / (u^t (E + Omega L_z)).

Emission (I_nu / nu^3 invariant along the ray, as the sky's, docs/physics.md §16):
- "texture": a procedural pattern in (r, phi) (`disk_texture`) read as the sky's texels are,
  its spectrum the Mallett 2019 basis lit at WHITE_K, seen through M(g) with shift =
  "doppler" (the sky's `scene.exact_colour`, read between exact nodes: `scene.node_colour`),
  as it is with shift = "none";
- "blackbody": the Page-Thorne flux of a Schwarzschild disk with zero torque at r_inner,
  T = temperature (F / F_max)^(1/4) (`page_thorne_temperature`), seen as a blackbody at g T
  exactly (g^3 B_nu(nu / g, T) = B_nu(nu, g T)): `scene.blackbody_colour(g T / WHITE_K)`
  (read between exact nodes, `scene.node_blackbody`), a
  Planck spectrum's linear sRGB normalised per channel so that a disk at T = WHITE_K at rest
  is white, 1 (a white texel's colour at that ratio to the basis's white, 1e-5). shift =
  "none": T itself.

Opacity: "opaque" (the first crossing k <= max_order that lies on the disk is what the pixel
shows) or "thin" (no absorption: every crossing on the disk up to max_order adds its light,
then the sky's). G = c = 1; lengths in units of R."""

import math

import equinox as eqx
import jax.numpy as jnp
import numpy as np

EMISSIONS = ("texture", "blackbody")
OPACITIES = ("opaque", "thin")
DISK_SHIFTS = ("doppler", "none")
MAX_ORDER = 8  # the most crossings a disk scene may ask for (k = 0 .. 8)


class Disk(eqx.Module):
    """The thin disk of a scene, in the global equatorial plane z = 0 (module docstring).

    Radii and temperature are arrays; emission, opacity, shift and max_order static.

    **Fields:**

    - `r_inner`: the inner edge (units of R), finite and > 1.5 R (inside the photon sphere
      there is no circular orbit for the disk's matter); scalar array.
    - `r_outer`: the outer edge (R), finite and > r_inner; scalar array.
    - `temperature`: the blackbody's maximum (K), finite and > 0; scalar array.
    - `R`: the Schwarzschild radius; scalar array.
    - `emission`: "texture" (default) or "blackbody" (`EMISSIONS`).
    - `opacity`: "opaque" (default) or "thin" (`OPACITIES`).
    - `shift`: "doppler" (default) or "none" (`DISK_SHIFTS`).
    - `max_order`: the last crossing k shown (k = 0 .. max_order), an integer in
      [0, `MAX_ORDER` = 8] (default 2).

    **Raises:**

    ValueError naming every rule above that the fields break (`disk_problems`).
    """

    r_inner: jnp.ndarray = eqx.field(converter=jnp.asarray)
    r_outer: jnp.ndarray = eqx.field(converter=jnp.asarray)
    temperature: jnp.ndarray = eqx.field(converter=jnp.asarray)
    R: jnp.ndarray = eqx.field(converter=jnp.asarray)
    emission: str = eqx.field(static=True, default="texture")
    opacity: str = eqx.field(static=True, default="opaque")
    shift: str = eqx.field(static=True, default="doppler")
    max_order: int = eqx.field(static=True, default=2)

    def __check_init__(self):
        ri, ro, T, R = (float(v) for v in (self.r_inner, self.r_outer, self.temperature, self.R))
        problems = disk_problems(ri, ro, T, R, self.emission, self.opacity, self.shift,
                                 self.max_order)  # fmt: skip
        if problems:
            raise ValueError(" ".join(problems))


def disk_problems(r_inner, r_outer, temperature, R, emission, opacity, shift, max_order):
    """Every rule a disk breaks, as messages naming the field, the value and the rule."""
    out = []
    if not (math.isfinite(r_inner) and r_inner > 1.5 * R):
        out.append(
            f"disk.r_inner must be finite and > 1.5 R = {1.5 * R} (inside the photon sphere "
            f"there is no circular orbit for the disk's matter), got {r_inner!r}."
        )
    if not (math.isfinite(r_outer) and r_outer > r_inner):
        out.append(f"disk.r_outer must be finite and > disk.r_inner = {r_inner}, got {r_outer!r}.")
    if not (math.isfinite(temperature) and temperature > 0):
        out.append(f"disk.temperature must be finite and > 0 (K), got {temperature!r}.")
    if emission not in EMISSIONS:
        out.append(f"disk.emission must be one of {list(EMISSIONS)}, got {emission!r}.")
    if opacity not in OPACITIES:
        out.append(f"disk.opacity must be one of {list(OPACITIES)}, got {opacity!r}.")
    if shift not in DISK_SHIFTS:
        out.append(f"disk.shift must be one of {list(DISK_SHIFTS)}, got {shift!r}.")
    if (
        isinstance(max_order, bool)
        or not isinstance(max_order, int)
        or not (0 <= max_order <= MAX_ORDER)
    ):
        out.append(f"disk.max_order must be an integer in [0, {MAX_ORDER}], got {max_order!r}.")
    return out


def disk_matter(r, R, xp=jnp):
    """(u^t, Omega) of the prograde circular geodesic at r > 1.5 R.

    u^t = 1/sqrt(1 - 3R/2r) and Omega = dphi/dt = sqrt(R / 2 r^3) (module docstring).

    **Arguments:**

    - `r`: the orbit's radius, > 1.5 R; float array of any shape.
    - `R`: the Schwarzschild radius.
    - `xp`: the array module, jax.numpy (default) or numpy.

    **Returns:**

    `(ut, omega)`: two arrays of r's shape (broadcast with R).
    """
    return 1.0 / xp.sqrt(1.0 - 1.5 * R / r), xp.sqrt(0.5 * R / (r * r * r))


def disk_ratio(energy, L_z, r, R, xp=jnp):
    """g = 1 / (u^t (E + Omega L_z)) of a crossing at r (module docstring).

    **Arguments:**

    - `energy`: E, the backward tangent's Killing energy (`reference.photon`); float array.
    - `L_z`: the backward tangent's angular momentum about z; float array.
    - `r`: the crossing's radius, > 1.5 R; float array.
    - `R`: the Schwarzschild radius.
    - `xp`: the array module, jax.numpy (default) or numpy.

    The arrays broadcast.

    **Returns:**

    g = nu_obs / nu_emit, an array of the broadcast shape.
    """
    ut, om = disk_matter(r, R, xp)
    return 1.0 / (ut * (energy + om * L_z))


def disk_texture(r, phi, r_inner, r_outer, R, xp=jnp):
    """The procedural disk's colour at (r, phi), linear sRGB.

    A warm gradient from r_inner (pale yellow) to r_outer (deep orange), rings one R wide
    (counted from r_inner) and 16 azimuthal sectors in a checker (the sectors darker by 0.55),
    so that a crossing's r and phi both show.

    **Arguments:**

    - `r`: the crossings' radii; float array (...).
    - `phi`: their azimuths (rad); float array broadcasting with `r`.
    - `r_inner`, `r_outer`: the disk's edges (the gradient's ends; outside them it is held at
      its end colours).
    - `R`: the Schwarzschild radius (the rings' width).
    - `xp`: the array module, jax.numpy (default) or numpy.

    **Returns:**

    A (..., 3) array, ... the broadcast shape of r and phi.
    """
    t = xp.clip((r - r_inner) / (r_outer - r_inner), 0.0, 1.0)
    inner = xp.asarray([1.0, 0.85, 0.55], t.dtype)  # (in r's dtype: float32 in a frame)
    outer = xp.asarray([0.75, 0.3, 0.08], t.dtype)
    base = inner * (1.0 - t[..., None]) + outer * t[..., None]
    ring = xp.floor((r - r_inner) / R).astype(np.int32)
    sector = xp.floor(xp.mod(phi, 2 * math.pi) / (2 * math.pi / 16)).astype(np.int32)
    dark = ((ring + sector) % 2) == 1
    return base * xp.where(dark, 0.55, 1.0)[..., None]


def page_thorne_flux(r, r_inner, R, xp=jnp):
    """The Page-Thorne (1974) flux of a Schwarzschild disk with zero torque at r_inner.

    In units of 3 Mdot / (8 pi) (F -> 3 M Mdot / (8 pi r^3) far out). With M = R/2,
    x = sqrt(r/M), x0 = sqrt(r_inner/M) and
    L = ln((x - sqrt 3)(x0 + sqrt 3) / ((x0 - sqrt 3)(x + sqrt 3))):
    F = [x - x0 - (sqrt 3 / 2) L] / (x^4 (x^3 - 3x)) / M^2, 0 at r_inner and inside it. With
    r_inner inside the ISCO (3 R) the torque integral is negative near the edge (L decreases
    outward there) and so is F, out to ~2.65 r_inner at r_inner = 2 R: the blackbody emission
    takes max(F, 0).

    **Arguments:**

    - `r`: the radii; float array of any shape.
    - `r_inner`: the zero-torque inner edge, > 1.5 R; scalar.
    - `R`: the Schwarzschild radius.
    - `xp`: the array module, jax.numpy (default) or numpy.

    **Returns:**

    F, an array of r's shape; 0 where r <= r_inner.
    """
    M = 0.5 * R
    s3 = math.sqrt(3.0)
    x = xp.sqrt(xp.maximum(r, r_inner) / M)
    x0 = xp.sqrt(r_inner / M)
    br = x - x0 - 0.5 * s3 * xp.log((x - s3) * (x0 + s3) / ((x0 - s3) * (x + s3)))
    return xp.where(r > r_inner, br / (x**4 * (x**3 - 3.0 * x)) / (M * M), 0.0)


def _flux_peak(r_inner, R):
    """max F over r > r_inner, float64: the largest of 4000 points on log r in [r_inner,
    100 r_inner] (F has one maximum there, and a negative minimum before it when r_inner is
    inside the ISCO), refined by golden-section search between its neighbours."""
    grid = np.log(r_inner) + np.linspace(0.0, math.log(100.0), 4000)
    i = int(np.argmax(page_thorne_flux(np.exp(grid), r_inner, R, np)))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    gr = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(200):
        a, b = hi - gr * (hi - lo), lo + gr * (hi - lo)
        fa = float(page_thorne_flux(np.exp(a), r_inner, R, np))
        fb = float(page_thorne_flux(np.exp(b), r_inner, R, np))
        lo, hi = (lo, b) if fa > fb else (a, hi)
    r_pk = math.exp(0.5 * (lo + hi))
    return r_pk, float(page_thorne_flux(r_pk, r_inner, R, np))


def page_thorne_temperature(r, disk: Disk, xp=jnp):
    """T(r) = temperature (F / F_max)^(1/4) (K), 0 at and inside r_inner.

    F is `page_thorne_flux` floored at 0 and F_max its maximum over r > r_inner (found in
    float64 with NumPy, on each call).

    **Arguments:**

    - `r`: the radii; float array of any shape.
    - `disk`: the `Disk` (its r_inner, R and temperature, read as Python floats: concrete,
      not traced).
    - `xp`: the array module, jax.numpy (default) or numpy.

    **Returns:**

    T (K), an array of r's shape.
    """
    ri, R = float(disk.r_inner), float(disk.R)
    _, f_max = _flux_peak(ri, R)
    f = page_thorne_flux(r, ri, R, xp)
    return float(disk.temperature) * (xp.maximum(f, 0.0) / f_max) ** 0.25


def flux_peak(disk: Disk):
    """(r, F) at the Page-Thorne flux's maximum of the disk (F up to 3 Mdot / (8 pi M))."""
    return _flux_peak(float(disk.r_inner), float(disk.R))
