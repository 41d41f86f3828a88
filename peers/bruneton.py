"""Bruneton 2020, "Real-time High-Quality Rendering of Non-Rotating Black Holes"
(arXiv:2010.08735; code: github.com/ebruneton/black_hole_shader), its background-star path
written anew in JAX from the paper, using only the suite's public interface.

The method (paper §3.2-3.3.2, Algorithm 1, Appendix A), in its units (horizon radius 1,
u = 1/r; here u = R/r):

- Beam initialisation: the backward ray's direction d, reduced by spherical symmetry to the
  angle delta between it and the radial direction e_x' at the camera, measured in the
  (pseudo-)Cartesian Schwarzschild coordinates: cot(delta) = (dr/dl) / (r dphi/dl). Then
  du/dphi = -u cot(delta) and e^2 = (du/dphi)^2 + u^2 (1 - u), e = 1/b.
- A precomputed table D(e, u): the deflection Delta = phi - atan2(u, du/dphi) of the ray that
  comes from infinity (u = 0, du/dphi = e at phi = 0), integrated by Euler steps dphi (the
  paper's precompute: 1e-5) up to u = 1 (captured, e^2 > mu = 4/27) or to the apsis u_a
  (du/dphi < 0), and linearly resampled at the texel centres of a non-linear mapping
  (Appendix A): tex_u = 1/2 -+ sqrt(-log(1 - (e^2/mu)^+-1) / 50), tex_v = 1 - sqrt(1 - u/u_a)
  (e^2 < mu) or (sqrt(2/3) +- sqrt|u - 2/3|) / (sqrt(2/3) + sqrt(1/3)).
- TraceRay (Algorithm 1): rays with e^2 < mu and u > 2/3 are trapped (HOLE); an inward ray
  (du/dphi > 0) turns at the apsis, Delta = 2 D(e, u_a) - D(e, u), or falls (e^2 > mu); the
  escape direction is at delta' = delta + Delta from e_x' in the ray's plane.
- Lookups as a GPU texture does them: float32 texels at half-texel centres, bilinear
  filtering with `weight_bits`-bit fractional weights (8 on current GPUs; 0: exact), clamped
  to the edges, and the per-pixel arithmetic in float32 (GLSL highp).

Scope, as the paper's: cameras outside the horizon (the static basis, eq. 2, is undefined
inside; it declines views from inside) and the sky at infinity (its table gives escape
directions; it declines finite sky spheres). Any camera motion outside the horizon works (the
paper's Lorentz transform Lambda; the tetrad here). The retarded time and the star filtering
are not part of what the suite measures and are left out.

The accretion disc (issue 33; paper §3.3.3, Appendix A; the code's TraceRay and
ComputeRayInverseRadiusTexture; `peers.bruneton_disc`): a second table U(e, phi), the u = 1/r
of the ray from infinity after sweeping phi (64 x 32: tex_u = 1/(1 + 6 e^2), tex_v = phi /
phi_ub(e) with phi_ub = (1 + e^2) / (1/3 + 2 e^3), the same Euler steps as D, linear resampling
at the texel centres), and per pixel the disc's line in the ray's plane at the angle alpha from
e_x' (t = e_z x e_z', t . e_y' >= 0), the camera's angle on the reference ray phi = D(e, u) +
(pi - delta or delta) + s alpha (s the sign of du/dphi), and at most two crossings: slot 0 at
phi mod pi (before the apsis, with the code's side test), slot 1 at the mirror 2 phi_a - phi
mod pi (rays that turn, e^2 < mu, inward); each crossing's u is U's reading and its angle in
the camera's plane alpha + phi - (phi mod pi); on the disc where FilteredPulse(u_oc, u_ic, u,
1e-6) > 0 (no screen derivative: the code's C++ test's hard test). Its Doppler factor is the
code's: the camera's energy of the photon over the disc matter's, e sqrt(2/(2 - 3u)) - u
sqrt(u/(2 - 3u)) (e_z . e_z') in the units of L = 1 (`disc_crossings`). It has no third
crossing and no camera inside the horizon: it declines disk scenes with max_order > 1, a camera
in the disc's plane (the disc's line passes through it in every ray plane), and (as for the
sky) views from inside."""

import dataclasses
import functools
import math

import jax
import jax.numpy as jnp
import numpy as np

import scene as sc
from benchmarks.renderers import Declined
from scene import Status

from . import bruneton_disc as bd
from .bruneton_tables import (  # noqa: F401 (the public names, as before the split)
    CACHE_VERSION,
    MU,
    _bilinear,
    _precompute,
    _precompute_plain,
    _unit_range,
    cache_dir,
    deflection_table,
    e2_of_tex_u,
    tex_u_of,
    tex_v_of,
    u_apsis,
    u_of_tex_v,
)


@dataclasses.dataclass(frozen=True)
class BrunetonConfig:
    """width, height: the deflection texture's size (the paper: 512 x 512); dphi: the
    precompute's Euler step (the paper's code: 1e-5); weight_bits: the bilinear filter's
    fractional weight precision (8 as GPUs do it; 0: exact); dtype: the per-pixel arithmetic
    (float32 as GLSL highp; float64 for a study of the table alone); sky: "infinity" (the
    paper: escape directions) or "sphere" (an extension, not the paper's: a sky sphere at
    finite u_s outside the observer, through a third lookup, the angle phi(u_s) = D(e, u_s) +
    atan2(u_s, du/dphi(u_s)) swept from infinity to u_s, subtracted)."""

    width: int = 512
    height: int = 512
    dphi: float = 1e-5
    weight_bits: int = 8
    dtype: str = "float32"
    sky: str = "infinity"

    def __post_init__(self):
        for k in ("width", "height"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, int) or v < 4:
                raise ValueError(f"{k} must be an integer >= 4, got {v!r}.")
        if not (isinstance(self.dphi, float) and 1e-7 <= self.dphi <= 1e-2):
            raise ValueError(f"dphi must be a float in [1e-7, 1e-2], got {self.dphi!r}.")
        if self.weight_bits not in (0, 8, 16) or isinstance(self.weight_bits, bool):
            raise ValueError(f"weight_bits must be 0, 8 or 16, got {self.weight_bits!r}.")
        if self.dtype not in ("float32", "float64"):
            raise ValueError(f"dtype must be 'float32' or 'float64', got {self.dtype!r}.")
        if self.sky not in ("infinity", "sphere"):
            raise ValueError(f"sky must be 'infinity' or 'sphere', got {self.sky!r}.")


@functools.partial(jax.jit, static_argnames=("bits", "sphere"))
def trace(tex, u, k_r, k_perp, bits, u_s=0.0, sphere=True):
    """Algorithm 1's TraceRay for the stars: (captured, delta') per ray from u = R/r and the
    backward ray's dr/dl and r dphi/dl, in the dtype of the inputs; with a sky sphere at
    u_s > 0 (the "sphere" extension, `sphere`), delta' less the angle phi(u_s) swept from
    infinity (sphere=False skips that lookup: the sky at infinity)."""
    W, H = tex.shape
    delta = jnp.arctan2(k_perp, k_r)
    ud = -u * k_r / k_perp  # -u cot(delta)
    e2 = ud * ud + u * u * (1.0 - u)
    tu = _unit_range(tex_u_of(e2), W)
    d = _bilinear(tex, tu, _unit_range(tex_v_of(e2, u), H), bits)
    d_apsis = _bilinear(tex, tu, jnp.full_like(tu, _unit_range(1.0, H)), bits)
    inward = ud > 0.0
    captured = ((e2 < MU) & (u > 2.0 / 3.0)) | (inward & (e2 >= MU))  # k_perp = 0: e2 = inf
    defl = jnp.where(inward, 2.0 * d_apsis - d, d)
    if not sphere:  # the sky at infinity (the paper): no third lookup
        return captured, delta + defl
    u_s = jnp.asarray(u_s, u.dtype)
    d_s = _bilinear(tex, tu, _unit_range(tex_v_of(e2, jnp.full_like(u, u_s)), H), bits)
    phi_s = d_s + jnp.arctan2(u_s, jnp.sqrt(jnp.maximum(e2 - u_s * u_s * (1.0 - u_s), 0.0)))
    return captured, delta + defl - jnp.where(u_s > 0, phi_s, 0.0)


class Bruneton:
    """The renderer (`benchmarks.renderers`): name, version, config, supports, render,
    deflection, with_config, knobs (the table's size, for `sweep`)."""

    name = "bruneton2020"
    version = "1.0"
    knobs = {"width": [64, 128, 256], "dphi": [1e-3, 1e-4]}  # cheap to build: seconds

    def __init__(self, config: BrunetonConfig | None = None):
        self.config = config or BrunetonConfig()

    def with_config(self, **fields):
        return Bruneton(dataclasses.replace(self.config, **fields))

    def supports(self, scene):
        r, R, r_sph = float(scene.observer.r), float(scene.R), float(scene.r_sphere)
        if not r > R:
            return (
                f"the paper's camera is defined outside the horizon only (its static basis, eq. "
                f"2); the observer is at r = {r:g} R"
            )
        if self.config.sky == "infinity" and math.isfinite(r_sph):
            return (
                f"the paper's table gives escape directions at infinity; the sky sphere is at "
                f"r = {r_sph:g} R (the 'sphere' extension, bruneton2020-sphere, takes it)"
            )
        if not r_sph > r:
            return f"the sky sphere (r = {r_sph:g} R) must lie outside the observer (r = {r:g} R)"
        disk = getattr(scene, "disk", None)
        if disk is not None and float(np.asarray(scene.observer.position())[2]) == 0.0:
            return (
                "a camera in the disc's plane has the disc's line through itself in every ray "
                "plane (alpha = 0 or pi), where TraceRay's two slots are not the ray's "
                "crossings (measured on the edge-on view: radii off by 25x at the median)"
            )
        if disk is not None and disk.max_order > 1:
            return (
                f"the paper's TraceRay finds at most two crossings of the disc (one each side "
                f"of the apsis); the scene's disk asks for max_order = {disk.max_order} (set "
                "disk.max_order = 1 for this renderer)"
            )
        return True

    def _table(self):
        c = self.config
        return _device_table(c.width, c.height, c.dphi, c.dtype)

    def precompute(self):
        """The deflection table every frame reads (`deflection_table`, on the current default
        device, then cached in memory and on disk): a benchmark times it apart."""
        c = self.config
        deflection_table(c.width, c.height, c.dphi)

    def _rays(self, what, r_obs, r_sphere, alpha, observer, r_start, R):
        """The calls' refusals (`Declined`) and the backward rays K = d - u of a radial
        observer (E_o, u_r): dr/dl and r dphi/dl, float64."""
        a, ro, r_sph = np.broadcast_arrays(
            *(np.asarray(v, np.float64) for v in (alpha, r_obs, r_sphere))
        )
        if np.any(ro <= R):
            raise Declined(f"bruneton2020 {what}: observers outside the horizon only")
        if self.config.sky == "infinity" and np.any(np.isfinite(r_sph)):
            raise Declined(f"bruneton2020 {what}: the sky at infinity only (the paper's table)")
        if np.any(r_sph <= ro):
            raise Declined(f"bruneton2020 {what}: the sky sphere must lie outside the observer")
        if len(set(np.unique(r_sph).tolist())) > 1:
            raise Declined(f"bruneton2020 {what}: one sky sphere per call")
        h = 1.0 - R / ro
        if observer == "canonic":
            E_o, u_r = np.sqrt(h), np.zeros_like(ro)
        elif observer == "rain":
            E_o, u_r = np.ones_like(ro), -np.sqrt(R / ro)
        elif observer == "fall":
            rst = np.broadcast_to(np.asarray(r_start, np.float64), ro.shape)
            E_o, u_r = np.sqrt(1.0 - R / rst), -np.sqrt(np.maximum(R / ro - R / rst, 0.0))
        else:
            raise Declined(
                f"bruneton2020 {what}: observer must be canonic, rain or fall, got {observer!r}"
            )
        u_s = float(R / r_sph.flat[0]) if r_sph.size else 0.0
        return ro, -(E_o * np.cos(a) + u_r), np.sin(a), u_s

    def deflection(self, alpha, r_obs, r_sphere, *, observer="canonic", r_start=None, R=1.0):
        ro, k_r, k_perp, u_s = self._rays("deflection", r_obs, r_sphere, alpha, observer,
                                          r_start, R)  # fmt: skip
        dt = jnp.dtype(self.config.dtype)
        cap, dphi = trace(self._table(), jnp.asarray(R / ro, dt), jnp.asarray(k_r, dt),
                          jnp.asarray(k_perp, dt), self.config.weight_bits, u_s,
                          self.config.sky == "sphere")  # fmt: skip
        cap = np.asarray(cap)
        st = np.where(cap, Status.HOLE, Status.SPHERE).astype(np.int32)
        return st, np.where(cap, 0.0, np.asarray(dphi, np.float64))

    def radius_at(self, alpha, phi, r_obs, r_sphere, *, observer="canonic", r_start=None, R=1.0):
        """The disc's per-ray form (`benchmarks.renderers.DiskRayRenderer`): the radius of the
        backward ray after sweeping phi (rad, >= 0) from the camera, read from the U table as
        the disc's crossings are (`peers.bruneton_disc.radius_along`), float64 of the
        broadcast shape, NaN where the method says the ray has ended before phi. Declines
        (`Declined`) what `deflection` declines and phi < 0."""
        p = np.asarray(phi, np.float64)
        ro, k_r, k_perp, u_s = self._rays("radius_at", r_obs, r_sphere, alpha, observer,
                                          r_start, R)  # fmt: skip
        ro, k_r, k_perp, p = np.broadcast_arrays(ro, k_r, k_perp, p)
        if np.any(~(p >= 0)):
            raise Declined("bruneton2020 radius_at: phi must be >= 0 (swept from the camera)")
        c = self.config
        dt = jnp.dtype(c.dtype)
        tex_u = bd.device_u_table(bd.U_WIDTH, bd.U_HEIGHT, c.dphi, c.dtype)
        got = bd.radius_along(self._table(), tex_u, *(jnp.asarray(v, dt) for v in
                              (R / ro, k_r, k_perp, p)), jnp.asarray(u_s, dt), c.weight_bits,
                              c.sky == "sphere")  # fmt: skip
        got = np.asarray(got, np.float64)
        return np.where(got > 0.0, R / np.where(got > 0.0, got, 1.0), np.nan)

    def render(self, scene):
        dt = jnp.dtype(self.config.dtype)
        o = scene.observer
        tet = jnp.asarray(sc.tetrad(o), dt)  # the camera basis: the shader's uniforms
        x = jnp.asarray(o.position(), dt)
        u_s = float(scene.R) / float(scene.r_sphere)  # 0 at infinity
        out = _render(self._table(), tet, x, scene.camera, float(scene.R), u_s,
                      self.config.weight_bits, self.config.sky == "sphere")  # fmt: skip
        disk = getattr(scene, "disk", None)
        if disk is not None:  # the disc's crossings (module docstring), K = max_order + 1
            R = float(scene.R)
            c = self.config
            tex_u = bd.device_u_table(bd.U_WIDTH, bd.U_HEIGHT, c.dphi, c.dtype)
            out.update(bd.render_disc(self._table(), tex_u, tet, x, scene.camera, R,
                                    R / float(disk.r_inner), R / float(disk.r_outer),
                                    c.weight_bits, disk.max_order + 1))  # fmt: skip
        return out


@functools.cache
def _device_table(width, height, dphi, dtype):
    return jnp.asarray(deflection_table(width, height, dphi), jnp.dtype(dtype))


@functools.partial(jax.jit, static_argnames=("bits", "sphere"))
def _render(tex, tet, x, camera, R, u_s, bits, sphere):
    """Per pixel: the backward ray K = d_i e_i - u (Kerr-Schild components, whose spatial
    part is the Schwarzschild coordinates' dx/dl), its dr/dl and r dphi/dl, TraceRay, and
    the escape direction cos(delta') r_hat + sin(delta') t in the ray's plane. Vectors as
    three (H, W) arrays (a trailing axis of 3 defeats XLA CPU's vectorisation)."""
    dr, du, df = sc.pixel_direction_components(camera, tet.dtype)
    k = [dr * tet[1, i] + du * tet[2, i] + df * tet[3, i] - tet[0, i] for i in (1, 2, 3)]
    r = jnp.sqrt(jnp.sum(x * x))
    rh = x / r
    k_r = k[0] * rh[0] + k[1] * rh[1] + k[2] * rh[2]
    perp = [k[i] - k_r * rh[i] for i in range(3)]
    k_perp = jnp.sqrt(perp[0] * perp[0] + perp[1] * perp[1] + perp[2] * perp[2])
    inv = 1.0 / jnp.where(k_perp > 0, k_perp, 1.0)
    cap, dphi = trace(tex, jnp.full_like(k_r, R / r), k_r, k_perp, bits, u_s, sphere)
    c, s_ = jnp.cos(dphi), jnp.sin(dphi)
    landing = jnp.stack([c * rh[i] + s_ * perp[i] * inv for i in range(3)], axis=-1)
    status = jnp.where(cap, Status.HOLE, Status.SPHERE).astype(jnp.int32)
    return {"status": status, "landing": landing, "dphi": jnp.where(cap, 0.0, dphi)}


class BrunetonSphere(Bruneton):
    """The extension beyond the paper: its table and lookups, and a finite sky sphere."""

    name = "bruneton2020-sphere"

    def __init__(self, config: BrunetonConfig | None = None):
        super().__init__(config or BrunetonConfig(sky="sphere"))

    def with_config(self, **fields):
        return BrunetonSphere(dataclasses.replace(self.config, **fields))


renderer = Bruneton()
sphere = BrunetonSphere()
