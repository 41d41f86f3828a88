"""Bruneton 2020's precomputed tables and texture reads, shared by its renderer
(`peers.bruneton`) and its disc (`peers.bruneton_disc`): the deflection table D(e, u) (the
paper's Precompute and Appendix A's mappings), the on-disk cache of tables, and the GPU's
bilinear filtering. Units as the paper's: horizon radius 1, u = 1/r."""

import functools
import io
import math
import os

import jax
import jax.numpy as jnp
import numpy as np

import diskio

MU = 4.0 / 27.0  # the maximum of u^2 (1 - u), at the photon sphere u = 2/3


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
