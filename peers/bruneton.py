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
ComputeRayInverseRadiusTexture): a second table U(e, phi), the u = 1/r of the ray from
infinity after sweeping phi (64 x 32: tex_u = 1/(1 + 6 e^2), tex_v = phi / phi_ub(e) with
phi_ub = (1 + e^2) / (1/3 + 2 e^3), the same Euler steps as D, linear resampling at the texel
centres), and per pixel the disc's line in the ray's plane at the angle alpha from e_x'
(t = e_z x e_z', t . e_y' >= 0), the camera's angle on the reference ray phi = D(e, u) +
(pi - delta or delta) + s alpha (s the sign of du/dphi), and at most two crossings: slot 0 at
phi mod pi (before the apsis, with the code's side test), slot 1 at the mirror 2 phi_a - phi
mod pi (rays that turn, e^2 < mu, inward); each crossing's u is U's reading and its angle in
the camera's plane alpha + phi - (phi mod pi); on the disc where FilteredPulse(u_oc, u_ic, u,
1e-6) > 0 (no screen derivative: the code's C++ test's hard test). Its Doppler factor is
the code's: the camera's energy of the photon over the disc matter's, e sqrt(2/(2 - 3u)) -
u sqrt(u/(2 - 3u)) (e_z . e_z') in the units of L = 1 (`disc_crossings`). It has no third
crossing and no camera inside the horizon: it declines disk scenes with max_order > 1, a
camera in the disc's plane (the disc's line passes through it in every ray plane), and (as
for the sky) views from inside."""

import dataclasses
import functools
import io
import math
import os

import jax
import jax.numpy as jnp
import numpy as np

import diskio
import scene as sc
from benchmarks.renderers import Declined
from scene import Status

MU = 4.0 / 27.0  # the maximum of u^2 (1 - u), at the photon sphere u = 2/3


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


def u_apsis(e2):
    """The apsis u_a of a ray with e^2 < mu (paper eq. 9)."""
    x = jnp.clip((2.0 / MU) * e2 - 1.0, -1.0, 1.0)
    return 1.0 / 3.0 + (2.0 / 3.0) * jnp.sin(jnp.arcsin(x) / 3.0)


def tex_u_of(e2):
    """Appendix A's texture coordinate of e^2 (both branches; infinite e^2 maps to 1/2)."""
    lo = 0.5 - jnp.sqrt(-jnp.log1p(-jnp.minimum(e2 / MU, 1.0)) / 50.0)
    hi = 0.5 + jnp.sqrt(-jnp.log1p(-jnp.minimum(MU / e2, 1.0)) / 50.0)
    return jnp.where(e2 < MU, lo, hi)


def tex_v_of(e2, u):
    """Appendix A's texture coordinate of u for the ray e^2."""
    s23, s13 = math.sqrt(2.0 / 3.0), math.sqrt(1.0 / 3.0)
    x = jnp.where(u < 2.0 / 3.0, -jnp.sqrt(jnp.maximum(2.0 / 3.0 - u, 0.0)),
                  jnp.sqrt(jnp.maximum(u - 2.0 / 3.0, 0.0)))  # fmt: skip
    captured = (s23 + x) / (s23 + s13)
    ua = u_apsis(jnp.minimum(e2, MU))
    turning = 1.0 - jnp.sqrt(jnp.maximum(1.0 - u / ua, 0.0))
    return jnp.where(e2 > MU, captured, turning)


def e2_of_tex_u(t):
    """The inverse of `tex_u_of` at the precompute's rows (the paper's code)."""
    x = 1.0 - jnp.exp(-50.0 * (t - 0.5) ** 2)
    return jnp.where(t < 0.5, MU * x, MU / x)


def u_of_tex_v(e2, v):
    """The inverse of `tex_v_of`: the u at texture coordinate v of row e^2."""
    s23, s13 = math.sqrt(2.0 / 3.0), math.sqrt(1.0 / 3.0)
    x = v * (s23 + s13) - s23
    captured = jnp.where(x < 0, 2.0 / 3.0 - x * x, 2.0 / 3.0 + x * x)
    turning = u_apsis(jnp.minimum(e2, MU)) * (1.0 - (1.0 - v) ** 2)
    return jnp.where(e2 > MU, captured, turning)


@functools.partial(jax.jit, static_argnames=("width", "height", "max_steps"))
def _precompute_plain(dphi, width, height, max_steps):
    """The paper's Precompute for D as its code states it, step by step (`_precompute` is the
    same table, faster): per row e (the inverse mapping of tex_u at i/(W-1)), Euler steps of
    u'' = 3u^2/2 - u from infinity, each texel k of tex_v crossed (k < j = tex_v (H - 1))
    filled by linear interpolation in j between the steps' deflections phi - atan2(u, u'), the
    last texel set to the last deflection at the end (u >= 1 or u' < 0). float64."""
    e2 = e2_of_tex_u(jnp.arange(width, dtype=jnp.float64) / (width - 1))
    rows = jnp.arange(width)
    z = jnp.zeros(width)
    state = (0, z, jnp.sqrt(e2), z, z, z, jnp.ones(width, bool), jnp.zeros((width, height)))

    def body(s):
        n, u, ud, phi, prev_d, prev_j, active, table = s
        done = active & ((u >= 1.0) | (ud < 0.0))
        table = table.at[rows, height - 1].set(jnp.where(done, prev_d, table[:, height - 1]))
        active = active & ~done
        d = phi - jnp.arctan2(u, ud)
        j = tex_v_of(e2, u) * (height - 1)
        k0, k1 = jnp.ceil(prev_j), jnp.ceil(j)
        for m in range(4):
            k = k0 + m
            hit = active & (k < k1)
            lerp = (k - prev_j) / jnp.where(j > prev_j, j - prev_j, 1.0)
            kk = jnp.clip(k, 0, height - 1).astype(jnp.int32)
            val = prev_d * (1.0 - lerp) + d * lerp
            table = table.at[rows, kk].set(jnp.where(hit, val, table[rows, kk]))
        prev_d, prev_j = jnp.where(active, d, prev_d), jnp.where(active, j, prev_j)
        ud_n = ud + (1.5 * u * u - u) * dphi
        u_n = u + ud_n * dphi
        return (n + 1, jnp.where(active, u_n, u), jnp.where(active, ud_n, ud),
                jnp.where(active, phi + dphi, phi), prev_d, prev_j, active, table)  # fmt: skip

    out = jax.lax.while_loop(lambda s: (s[0] < max_steps) & jnp.any(s[6]), body, state)
    return out[7], jnp.sum(out[6])


@functools.partial(jax.jit, static_argnames=("width", "height", "max_steps"))
def _precompute(dphi, width, height, max_steps):
    """`_precompute_plain`'s table with the per-step work cut to the Euler step and one
    comparison per row: texel k is crossed when u passes u_k = `u_of_tex_v`(k / (H - 1))
    (tex_v is increasing in u); the deflections and j of the two steps around a crossing, and
    the interpolation, are computed only in the steps where some row crosses or ends."""
    e2 = e2_of_tex_u(jnp.arange(width, dtype=jnp.float64) / (width - 1))
    rows = jnp.arange(width)
    ks = jnp.arange(height, dtype=jnp.float64)
    thr = u_of_tex_v(e2[:, None], ks[None, :] / (height - 1))  # (W, H): u at each texel
    thr = jnp.concatenate([thr, jnp.full((width, 1), jnp.inf)], axis=1)
    z = jnp.zeros(width)
    # carry: step, (u, u', phi) now and one step before, the next texel, active, table
    state = (0, z, jnp.sqrt(e2), z, z, jnp.sqrt(e2), z, jnp.zeros(width, jnp.int32),
             jnp.ones(width, bool), jnp.zeros((width, height)))  # fmt: skip

    def events(args):
        u, ud, phi, pu, pud, pphi, nk, active, table, cross, done = args
        d, pd = phi - jnp.arctan2(u, ud), pphi - jnp.arctan2(pu, pud)
        j, pj = tex_v_of(e2, u) * (height - 1), tex_v_of(e2, pu) * (height - 1)
        table = table.at[rows, height - 1].set(jnp.where(done, pd, table[:, height - 1]))
        for _ in range(4):  # texels crossed in one step (several only near the apsis)
            k = nk.astype(jnp.float64)
            hit = cross & (k < j)
            lerp = (k - pj) / jnp.where(j > pj, j - pj, 1.0)
            kk = jnp.minimum(nk, height - 1)
            val = pd * (1.0 - lerp) + d * lerp
            table = table.at[rows, kk].set(jnp.where(hit, val, table[rows, kk]))
            nk = jnp.where(hit, nk + 1, nk)
        return nk, table

    def body(s):
        n, u, ud, phi, pu, pud, pphi, nk, active, table = s
        done = active & ((u >= 1.0) | (ud < 0.0))
        active = active & ~done
        cross = active & (u > thr[rows, nk])
        nk, table = jax.lax.cond(
            jnp.any(cross | done), events, lambda a: (a[6], a[8]),
            (u, ud, phi, pu, pud, pphi, nk, active, table, cross, done),
        )  # fmt: skip
        ud_n = ud + (1.5 * u * u - u) * dphi
        u_n = u + ud_n * dphi
        keep = lambda new, old: jnp.where(active, new, old)  # noqa: E731
        return (n + 1, keep(u_n, u), keep(ud_n, ud), keep(phi + dphi, phi), keep(u, pu),
                keep(ud, pud), keep(phi, pphi), nk, active, table)  # fmt: skip

    out = jax.lax.while_loop(lambda s: (s[0] < max_steps) & jnp.any(s[8]), body, state)
    return out[9], jnp.sum(out[8])


CACHE_VERSION = 1  # of the precompute's code: bumped when the table it makes changes


def cache_dir() -> str:
    """Where precomputed tables are kept between runs: $BH_VALIDATION_CACHE, else
    $XDG_CACHE_HOME/bh-validation, else ~/.cache/bh-validation."""
    if os.environ.get("BH_VALIDATION_CACHE"):
        return os.environ["BH_VALIDATION_CACHE"]
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "bh-validation")


def _cached(path, shape, compute) -> np.ndarray:
    """A precomputed float32 table: the copy at path when it is whole (its shape, finite),
    else compute() (float64, on the default device) saved there atomically (a read-only
    home: recomputed next time)."""
    try:
        tab = np.load(path)
        if tab.shape == shape and tab.dtype == np.float32 and np.all(np.isfinite(tab)):
            return tab
    except (OSError, ValueError):
        pass
    if not jax.config.jax_enable_x64:
        raise ValueError("bruneton2020's precompute runs in float64: enable jax_enable_x64.")
    tab = np.asarray(compute(), np.float32)
    buf = io.BytesIO()
    np.save(buf, tab)
    try:
        diskio.write_bytes(path, buf.getvalue())
    except OSError:
        pass
    return tab


@functools.cache
def deflection_table(width=512, height=512, dphi=1e-5) -> np.ndarray:
    """D(e, u) as a (width, height) float32 texture (rows: tex_u; columns: tex_v), computed
    once (the paper's 512 x 512 at dphi = 1e-5: 33 s measured on 2 busy cores) and kept in
    `cache_dir()` (written atomically; a damaged file is recomputed)."""
    path = os.path.join(cache_dir(), f"bruneton-D-v{CACHE_VERSION}-{width}x{height}-{dphi!r}.npy")

    def compute():
        max_steps = int(60.0 / dphi)  # 60 rad: beyond any row's winding at 512 texels
        table, unfinished = _precompute(jnp.float64(dphi), width, height, max_steps)
        if int(unfinished):
            raise RuntimeError(f"the precompute left {int(unfinished)} rows unfinished.")
        return table

    return _cached(path, (width, height), compute)


def _bilinear(tex, tu, tv, bits):
    """A GPU's linear filtering of a (W, H) texture at coordinates (tu, tv) in [0, 1]: texel
    centres at (i + 1/2)/n, clamp to edge, fractional weights rounded to `bits` bits."""
    W, H = tex.shape
    x, y = tu * W - 0.5, tv * H - 0.5
    i0, j0 = jnp.floor(x), jnp.floor(y)
    fx, fy = x - i0, y - j0
    if bits:
        q = float(2**bits)
        fx, fy = jnp.round(fx * q) / q, jnp.round(fy * q) / q
    i0, j0 = i0.astype(jnp.int32), j0.astype(jnp.int32)
    i1, j1 = jnp.clip(i0 + 1, 0, W - 1), jnp.clip(j0 + 1, 0, H - 1)
    i0, j0 = jnp.clip(i0, 0, W - 1), jnp.clip(j0, 0, H - 1)
    a = tex[i0, j0] * (1 - fy) + tex[i0, j1] * fy
    b = tex[i1, j0] * (1 - fy) + tex[i1, j1] * fy
    return a * (1 - fx) + b * fx


def _unit_range(x, n):
    """GetTextureCoordFromUnitRange: [0, 1] onto the texel centres' [0.5/n, 1 - 0.5/n]."""
    return 0.5 / n + x * (1.0 - 1.0 / n)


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


# ---- the accretion disc (issue 33): the table U(e, phi) and TraceRay's two crossings ----

U_WIDTH, U_HEIGHT = 64, 32  # the code's inverse-radius texture (preprocess/definitions.h)


def phi_ub(e2):
    """The upper bound of U's phi axis for the ray e^2 (functions.glsl)."""
    return (1.0 + e2) / (1.0 / 3.0 + 2.0 * e2 * jnp.sqrt(e2))


@functools.partial(jax.jit, static_argnames=("width", "height", "max_steps"))
def _precompute_u(dphi, width, height, max_steps):
    """ComputeRayInverseRadiusTexture: per column e^2 = (1/tex_u - 1)/6 (tex_u = i/(W - 1)
    clamped to [0.001, 0.999]), Euler steps of u'' = 3u^2/2 - u from infinity (u = 0, u' = e,
    phi = 0; u' first, then u, as D's), each texel k crossed by j = phi / phi_ub (H - 1)
    (j_prev <= k < j) filled by linear interpolation in j of the steps' u; texel 0 is u = 0.
    float64."""
    tu = jnp.clip(jnp.arange(width, dtype=jnp.float64) / (width - 1), 0.001, 0.999)
    e2 = (1.0 / tu - 1.0) / 6.0
    ub = phi_ub(e2)
    rows = jnp.arange(width)
    z = jnp.zeros(width)
    state = (0, z, jnp.sqrt(e2), z, z, z, jnp.ones(width, jnp.int32),
             jnp.zeros((width, height)))  # fmt: skip

    def body(st):
        n, u, ud, phi, pu, pj, nk, table = st
        j = phi / ub * (height - 1)
        for _ in range(2):  # at most one texel a step (j grows by < 1e-4 per step)
            k = nk.astype(jnp.float64)
            hit = (k < j) & (nk < height)
            val = pu + (u - pu) * (k - pj) / jnp.where(j > pj, j - pj, 1.0)
            kk = jnp.minimum(nk, height - 1)
            table = table.at[rows, kk].set(jnp.where(hit, val, table[rows, kk]))
            nk = jnp.where(hit, nk + 1, nk)
        ud_n = ud + (1.5 * u * u - u) * dphi
        return n + 1, u + ud_n * dphi, ud_n, phi + dphi, u, j, nk, table

    out = jax.lax.while_loop(lambda st: (st[0] < max_steps) & jnp.any(st[6] < height), body,
                             state)  # fmt: skip
    return out[7], jnp.sum(out[6] < height)


@functools.cache
def inverse_radius_table(width=U_WIDTH, height=U_HEIGHT, dphi=1e-5) -> np.ndarray:
    """U(e, phi) as a (width, height) float32 texture (rows: tex_u; columns: tex_v), computed
    once and kept in `cache_dir()` as `deflection_table` is (the code's 64 x 32 at dphi = 1e-5:
    ~3e5 steps, ~1 s)."""
    path = os.path.join(cache_dir(), f"bruneton-U-v{CACHE_VERSION}-{width}x{height}-{dphi!r}.npy")

    def compute():
        max_steps = int(3.5 / dphi)  # phi_ub <= 3 (e -> 0)
        table, unfinished = _precompute_u(jnp.float64(dphi), width, height, max_steps)
        if int(unfinished):
            raise RuntimeError(f"the precompute of U left {int(unfinished)} rows unfinished.")
        return table

    return _cached(path, (width, height), compute)


def lookup_u(tex_u_table, e2, phi, bits):
    """LookupRayInverseRadius: u of the ray e^2 after sweeping phi from infinity."""
    W, H = tex_u_table.shape
    tu = _unit_range(1.0 / (1.0 + 6.0 * e2), W)
    return _bilinear(tex_u_table, tu, _unit_range(phi / phi_ub(e2), H), bits)


def _pulse(u_oc, u_ic, x, fw=1e-6):
    """FilteredPulse: the fraction of [x - fw/2, x + fw/2] inside [u_oc, u_ic]."""
    x0 = x - fw / 2.0
    return jnp.maximum(0.0, (jnp.minimum(x0 + fw, u_ic) - jnp.maximum(x0, u_oc)) / fw)


@functools.partial(jax.jit, static_argnames=("bits",))
def trace_disc(tex_d, tex_u, u, delta, alpha, u_ic, u_oc, bits):
    """TraceRay's disc crossings (functions.glsl), per ray from u = R/r, the angle delta
    between e_x' and the ray and the disc line's angle alpha: (u0, phi0, a0, u1, phi1, a1),
    u_i = -1 where slot i has no crossing, phi_i the crossing's angle in the camera's ray
    plane from e_x', a_i = FilteredPulse(u_oc, u_ic, u_i) (0: off the disc)."""
    W, H = tex_d.shape
    ud = -u / jnp.tan(delta)
    e2 = ud * ud + u * u * (1.0 - u)
    tu = _unit_range(tex_u_of(e2), W)
    d = _bilinear(tex_d, tu, _unit_range(tex_v_of(e2, u), H), bits)
    d_apsis = _bilinear(tex_d, tu, jnp.full_like(tu, _unit_range(1.0, H)), bits)
    s = jnp.where(ud >= 0.0, 1.0, -1.0)  # the C++ port's sign(0) = +1
    pi = math.pi
    phi = d + jnp.where(s == 1.0, pi - delta, delta) + s * alpha
    phi_apsis = d_apsis + pi / 2.0
    p0 = jnp.mod(phi, pi)
    ui0 = lookup_u(tex_u, e2, p0, bits)
    side = s * (ui0 - u)
    take0 = (p0 < phi_apsis) & ((side > 1e-3) | ((side > -1e-3) & (alpha < delta)))
    phi_m = 2.0 * phi_apsis - phi
    p1 = jnp.mod(phi_m, pi)
    ui1 = lookup_u(tex_u, e2, p1, bits)
    take1 = (e2 < MU) & (s == 1.0) & (p1 < phi_apsis)
    trapped = (e2 < MU) & (u > 2.0 / 3.0)
    u0 = jnp.where(take0 & ~trapped, ui0, -1.0)
    u1 = jnp.where(take1 & ~trapped, ui1, -1.0)
    phi0 = alpha + phi - p0
    phi1 = alpha + phi_m - p1
    return u0, phi0, _pulse(u_oc, u_ic, u0), u1, phi1, _pulse(u_oc, u_ic, u1)


def disc_crossings(tex_d, tex_u, rh, k, u, R, u_ic, u_oc, bits, n_orders):
    """Per pixel (k: the backward ray's spatial Kerr-Schild components, three arrays; rh: the
    camera's unit position e_x'): the disc's crossings in the suite's form, (r, azimuth,
    hit, g) as lists of n_orders (<= 2) arrays: the crossings along the backward ray (slot 0,
    then slot 1; a slot 1 alone is the first crossing, as the code's test reads them), r = R /
    u_i, the azimuth of the hit point e_x' cos(phi_i) + e_y' sin(phi_i), on the disc where
    a_i > 0, and the code's Doppler factor (module docstring) with e = -sqrt(e^2) and the
    camera's energy of the photon per unit angular momentum 1 / (r |k_perp|) (the backward
    tangent K = d - u has camera energy 1 and angular momentum r |k_perp|)."""
    k_r = k[0] * rh[0] + k[1] * rh[1] + k[2] * rh[2]
    perp = [k[i] - k_r * rh[i] for i in range(3)]
    kp = jnp.sqrt(perp[0] * perp[0] + perp[1] * perp[1] + perp[2] * perp[2])
    inv = 1.0 / jnp.where(kp > 0, kp, 1.0)
    ey = [p * inv for p in perp]  # e_y' = normalize(e_z' x e_x'), in the ray's plane
    # e_z' = e_x' x e_y' (normalised); t = e_z x e_z' = (-e_z'_y, e_z'_x, 0), t . e_y' >= 0
    ezx = rh[1] * ey[2] - rh[2] * ey[1]
    ezy = rh[2] * ey[0] - rh[0] * ey[2]
    ezz = rh[0] * ey[1] - rh[1] * ey[0]
    tn = jnp.sqrt(ezx * ezx + ezy * ezy)
    tinv = 1.0 / jnp.where(tn > 0, tn, 1.0)
    tx, ty = -ezy * tinv, ezx * tinv
    flip = jnp.where(tx * ey[0] + ty * ey[1] < 0, -1.0, 1.0)
    tx, ty = tx * flip, ty * flip
    alpha = jnp.arccos(jnp.clip(rh[0] * tx + rh[1] * ty, -1.0, 1.0))
    delta = jnp.arctan2(kp, k_r)
    uu = jnp.full_like(k_r, u)
    u0, phi0, a0, u1, phi1, a1 = trace_disc(tex_d, tex_u, uu, delta, alpha, u_ic, u_oc, bits)
    edge_on = tn == 0  # the ray's plane is the disc's: no crossing (the suite's rule)
    slots = [(u0, phi0, a0), (u1, phi1, a1)]
    first_missing = u0 < 0
    order = [
        tuple(jnp.where(first_missing, b, a) for a, b in zip(slots[0], slots[1], strict=True)),
        tuple(
            jnp.where(first_missing, -1.0, b) if i == 0 else b for i, b in enumerate(slots[1])
        ),  # fmt: skip
    ]
    ud = -uu / jnp.tan(delta)
    e = -jnp.sqrt(ud * ud + uu * uu * (1.0 - uu))
    recv = u / jnp.where(kp > 0, kp, 1.0)  # 1 / L, L = r |k_perp| with r = 1 / u (r_s = R = 1)
    rs, azs, hits, gs = [], [], [], []
    for ui, ph, a in order[:n_orders]:
        ok = (ui >= 0) & ~edge_on
        r = jnp.where(ok, R / jnp.where(ok, ui, 1.0), jnp.nan)
        c, s_ = jnp.cos(ph), jnp.sin(ph)
        px = c * rh[0] + s_ * ey[0]
        py = c * rh[1] + s_ * ey[1]
        hit = ok & (a > 0)
        u_e = jnp.where(hit, ui, 0.5)
        src = e * jnp.sqrt(2.0 / (2.0 - 3.0 * u_e)) - u_e * jnp.sqrt(u_e / (2.0 - 3.0 * u_e)) * ezz
        # (the code's e < 0 is the photon's, which travels against the backward ray: its
        # ratio of the two energies is the suite's g with the sign of the backward tangent)
        rs.append(r)
        azs.append(jnp.where(ok, jnp.arctan2(py, px), jnp.nan))
        hits.append(hit)
        gs.append(jnp.where(hit, -recv / src, 0.0))
    return rs, azs, hits, gs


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

    def deflection(self, alpha, r_obs, r_sphere, *, observer="canonic", r_start=None, R=1.0):
        a, ro, r_sph = np.broadcast_arrays(
            *(np.asarray(v, np.float64) for v in (alpha, r_obs, r_sphere))
        )
        if np.any(ro <= R):
            raise Declined("bruneton2020: observers outside the horizon only")
        if self.config.sky == "infinity" and np.any(np.isfinite(r_sph)):
            raise Declined("bruneton2020: the sky at infinity only (the paper's table)")
        if np.any(r_sph <= ro):
            raise Declined("bruneton2020: the sky sphere must lie outside the observer")
        if len(set(np.unique(r_sph).tolist())) > 1:
            raise Declined("bruneton2020: one sky sphere per call")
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
                f"bruneton2020: observer must be canonic, rain or fall, got {observer!r}"
            )
        # the backward ray K = d - u of a radial observer (E_o, u_r): dr/dl and r dphi/dl
        k_r = -(E_o * np.cos(a) + u_r)
        k_perp = np.sin(a)
        dt = jnp.dtype(self.config.dtype)
        u_s = float(R / r_sph.flat[0]) if r_sph.size else 0.0
        cap, dphi = trace(self._table(), jnp.asarray(R / ro, dt), jnp.asarray(k_r, dt),
                          jnp.asarray(k_perp, dt), self.config.weight_bits, u_s,
                          self.config.sky == "sphere")  # fmt: skip
        cap = np.asarray(cap)
        st = np.where(cap, Status.HOLE, Status.SPHERE).astype(np.int32)
        return st, np.where(cap, 0.0, np.asarray(dphi, np.float64))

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
            tex_u = _device_u_table(U_WIDTH, U_HEIGHT, c.dphi, c.dtype)
            out.update(_render_disc(self._table(), tex_u, tet, x, scene.camera, R,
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


@functools.cache
def _device_u_table(width, height, dphi, dtype):
    return jnp.asarray(inverse_radius_table(width, height, dphi), jnp.dtype(dtype))


@functools.partial(jax.jit, static_argnames=("bits", "n_orders"))
def _render_disc(tex_d, tex_u, tet, x, camera, R, u_ic, u_oc, bits, n_orders):
    """The disc's crossings per pixel (`disc_crossings`) as the suite's fields, (H, W, K)."""
    dr, du, df = sc.pixel_direction_components(camera, tet.dtype)
    k = [dr * tet[1, i] + du * tet[2, i] + df * tet[3, i] - tet[0, i] for i in (1, 2, 3)]
    r = jnp.sqrt(jnp.sum(x * x))
    rh = [x[i] / r for i in range(3)]
    rs, azs, hits, gs = disc_crossings(tex_d, tex_u, rh, k, R / r, R, u_ic, u_oc, bits,
                                       n_orders)  # fmt: skip
    return {
        "disk_radius": jnp.stack(rs, -1),
        "disk_phi": jnp.stack(azs, -1),
        "disk_hit": jnp.stack(hits, -1),
        "disk_g": jnp.stack(gs, -1),
    }


class BrunetonSphere(Bruneton):
    """The extension beyond the paper: its table and lookups, and a finite sky sphere."""

    name = "bruneton2020-sphere"

    def __init__(self, config: BrunetonConfig | None = None):
        super().__init__(config or BrunetonConfig(sky="sphere"))

    def with_config(self, **fields):
        return BrunetonSphere(dataclasses.replace(self.config, **fields))


renderer = Bruneton()
sphere = BrunetonSphere()
