"""The fast path's frequency shift (scene sky.shift = "doppler"; docs/physics.md §16): the
ratio g per pixel from each pipeline's own per-pixel pieces, and the shifted colour from the
1-D table of 3 x 3 matrices in log2 g (`scene.shift_table`). A scene with shift = "none" runs
none of this: its programs are the ones it ran before the shift existed.

- sigma and exact: the photon's energy is linear in the pixel's NDC (x, y, 1, n - 1), like its
  momenta (`_momenta`), with per-frame coefficients from the tetrad's closed-form Killing
  energies (`scene.tetrad_energies`, which keep the cancellation of E(u) - E(e_forward) for
  fast observers in float64, per frame): n E = x a + y b + c - (n - 1) d, g = sqrt(h_s) n /
  (n E);
- psi (the thesis's pipeline): the Doppler factor of the aberration it already applies,
  1 / (gamma (1 - beta . d)) = 1 / its denominator (`_psi.aberrate_components`), times the
  canonic observer's own ratio sqrt(h_s) / (E(O) - d_c,forward E(e_forward)): sqrt(h_s / h)
  outside, sqrt(h_s) / (-d_c,forward sqrt(-h)) inside the horizon. Its velocity is the one
  the pipeline uses (after PsiConfig.tilt), so the thesis's tilt shows in g as it does in
  the landing point.

G = c = 1; lengths in units of R."""

import functools as ft

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import scene as sc
from scene import Status

from . import _texture
from ._config import pixel_dtype


class EnergyCoefficients(eqx.Module):
    """Per frame, in the pixel dtype: n E = x a + y b + c - (n - 1) d for the pixel at NDC
    (x, y), n = |(x, y, 1)|, E the Killing energy of K = d_unit - u; and sqrt(h(r_sphere))."""

    a: jnp.ndarray
    b: jnp.ndarray
    c: jnp.ndarray
    d: jnp.ndarray
    sqrt_hs: jnp.ndarray


@ft.partial(jax.jit, static_argnames=("dt", "radial"))
def energy_coefficients(obs, camera, r_sphere, dt, radial: bool) -> EnergyCoefficients:
    """`EnergyCoefficients` of the observer's tetrad seen through the camera (float64 per
    frame, then cast): E(K) = E(u) - sum_i d_i E(e_i) with the camera's axes C = R_cam^T
    (e_right, e_up, e_forward), so n E = -x E(C_0) - y E(C_1) + (E(u) - E(C_2)) + (n - 1) E(u)."""
    en = sc.tetrad_energies(obs, radial)
    rot = sc.camera_rotation(camera)
    ec = rot.T @ en[1:4]
    return EnergyCoefficients(
        a=(-ec[0]).astype(dt),
        b=(-ec[1]).astype(dt),
        c=(en[0] - ec[2]).astype(dt),
        d=(-en[0]).astype(dt),
        sqrt_hs=sc.sqrt_h_sphere(r_sphere, obs.R).astype(dt),
    )


def ratio_from_ndc(ec: EnergyCoefficients, X, Y):
    """g per pixel at NDC (X, Y) (broadcasting, in ec's dtype): sqrt(h_s) n / (n E)."""
    q = X * X + Y * Y
    m = q / (jnp.sqrt(q + 1.0) + 1.0)
    ne = X * ec.a + Y * ec.b + ec.c - m * ec.d
    return ec.sqrt_hs * (1.0 + m) / ne


@jax.jit
def _momentum_ratio_program(ec, x1, y1):
    return ratio_from_ndc(ec, x1[None, :], y1[:, None])


def momentum_ratio(scene: sc.Scene, cfg, table):
    """The sigma and exact pipelines' g per pixel (`FastConfig.ratio`): the photon's energy
    linear in the NDC, like its momenta, from the tetrad's closed-form energies."""
    obs, cam = scene.observer, scene.camera
    dt = jnp.dtype(cfg.dtype)
    ec = energy_coefficients(obs, cam, scene.r_sphere, dt, obs.radial)
    x1, y1 = sc.ndc_axes(cam, pixel_dtype(dt))
    return _momentum_ratio_program(ec, x1.astype(dt), y1.astype(dt))


class CanonicEnergies(eqx.Module):
    """The canonic observer's ratio's constants, in the pixel dtype: g_can = sqrt(h_s) /
    (E(O) - d_forward E(e_forward)); (E(O), E(e_forward)) = (sqrt h, 0) outside the horizon,
    (0, sqrt(-h)) inside (thesis Def. 10; `scene.canonic_vectors`)."""

    sqrt_hs: jnp.ndarray
    e_o: jnp.ndarray
    e_f: jnp.ndarray


def canonic_energies(obs, r_sphere, dt) -> CanonicEnergies:
    hr = sc.h(obs.r, obs.R)
    s = jnp.sqrt(jnp.abs(hr))
    out = hr > 0
    return CanonicEnergies(
        sqrt_hs=sc.sqrt_h_sphere(r_sphere, obs.R).astype(dt),
        e_o=jnp.where(out, s, 0.0).astype(dt),
        e_f=jnp.where(out, 0.0, s).astype(dt),
    )


def canonic_ratio(ce: CanonicEnergies, den, d_forward):
    """g = sqrt(h_s) / (den (E(O) - d_forward E(e_forward))): den = gamma (1 - beta . d) the
    aberration's denominator, d_forward the canonic viewing direction's forward component."""
    return ce.sqrt_hs / (den * (ce.e_o - d_forward * ce.e_f))


@jax.jit
def _shift_program(tab, status, colour, g):
    ok = status == Status.SPHERE
    c = sc.shift_colour(tab, jnp.where(ok, g, 1.0), colour)
    return jnp.where(ok[..., None], c, 0.0).astype(jnp.float32), jnp.where(ok, g, 0.0)


def shifted(status, colour, g, dtype):
    """(colour, g): the sampled linear colour shifted by M(g) through the table in dtype, and
    g, both 0 off the sphere."""
    tab = sc.shift_table(str(jnp.dtype(dtype)))
    return _shift_program(tab, status, colour.astype(tab.m.dtype), g.astype(tab.m.dtype))


# The displayed frame's shift: after the sampler's sRGB8 blend, decode to linear (the 256
# sRGB8 values' linear values, a table), M(g) from the shift table, Reinhard's tone map on
# the luminance (`diskio.tone_map`, exposure 0 EV) and sRGB encoding back to RGBA8.
_SRGB8_LINEAR = np.where(
    (v := np.arange(256) / 255.0) <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4
).astype(np.float32)
# sRGB's Y row (colour-science's RGB -> XYZ matrix, as diskio.tone_map uses)
_LUMINANCE = tuple(float(x) for x in sc.spectral_data()["rgb_to_xyz"][1])


def _encode(c):
    return _texture.srgb_encode(c, xp=jnp)


def encode8_formula(c):
    """The 8-bit sRGB code of linear float32 values c: floor(encode(c) 255 + 0.5), by the
    power (`_texture.srgb_encode`); what `encode8` reads from its table."""
    return jnp.floor(_encode(c) * 255.0 + 0.5).astype(jnp.uint32)


# The 8-bit code by table (`encode8`): bins of 1/ENCODE_BINS in linear value, each holding
# the code at its lower edge and the one threshold inside it, if any, where the code steps
# by 1. The thresholds are 3.0e-4 apart at the least (sRGB's linear segment, slope 12.92:
# 1/(12.92 255)), wider than a bin (2.4e-4), so a bin holds at most one. Read so: two
# gathers from 16 KiB tables instead of a power per value, 25 -> 5-7 ms for the three
# channels of a 1920x1080 frame on XLA CPU (2026-12-25).
ENCODE_BINS = 4096
_encode_formula_program = jax.jit(encode8_formula)


@ft.cache
def _encode_table():
    """(base (ENCODE_BINS,) uint32, threshold (ENCODE_BINS,) float32, inf where the bin
    holds none): the code at each bin's lower edge, and the least float32 value in the bin
    whose code is one more, both from `encode8_formula` as this device's XLA compiles it
    (bisected over the float32 bit patterns of [0, 1]). So `encode8` gives the formula's
    code for every float32 value where the formula's code does not decrease as the value
    grows (over all of [0, 1] on this CPU; tests/test_shift.py checks it around every
    threshold and bin edge on the machine it runs on, and everywhere in [0, 1] in `make
    test-all`)."""

    def code(bits):  # the formula's code at float32 bit patterns (int64 holding int32)
        return np.asarray(_encode_formula_program(bits.astype(np.int32).view(np.float32)))

    with jax.ensure_compile_time_eval():  # (first met inside a traced program)
        want = np.arange(1, 256)
        lo = np.zeros(255, np.int64)  # code(lo) < want <= code(hi), as float32 bit patterns
        hi = np.full(255, np.float32(1.0).view(np.int32), np.int64)
        while np.any(hi - lo > 1):
            mid = (lo + hi) // 2
            up = code(mid) >= want
            hi, lo = np.where(up, mid, hi), np.where(up, lo, mid)
        thresholds = hi.astype(np.int32).view(np.float32)
        edges = (np.arange(ENCODE_BINS) / ENCODE_BINS).astype(np.float32)
        base = code(edges.view(np.int32)).astype(np.uint32)
    bins = np.floor(thresholds.astype(np.float64) * ENCODE_BINS).astype(np.int64)
    if len(np.unique(bins)) != 255:
        raise RuntimeError("sRGB8 thresholds: a bin of the encoding table holds two")
    threshold = np.full(ENCODE_BINS, np.inf, np.float32)
    threshold[bins] = thresholds
    return base, threshold


def encode8(c):
    """`encode8_formula`'s code of linear float32 values c, from the table
    (`_encode_table`)."""
    base, threshold = (jnp.asarray(a) for a in _encode_table())
    cc = jnp.clip(c, 0.0, 1.0)
    j = jnp.clip(jnp.floor(cc * ENCODE_BINS), 0, ENCODE_BINS - 1).astype(jnp.int32)
    return base[j] + (cc >= threshold[j]).astype(jnp.uint32)


def _index_rows(tab, g):
    """`scene.table_reading` of the frame's g in float32; off the sphere the pixel is black
    and g may be anything (E <= 0 inside the horizon), read as 1."""
    g = g.astype(jnp.float32)
    return sc.table_reading(tab, jnp.where(jnp.isfinite(g) & (g > 0), g, 1.0))


def decode_rows(rgba):
    """The sampler's sRGB8 (uint32 RGBA8, R in the low byte) decoded to linear float32 (a
    256-entry table), 3 arrays."""
    lut = jnp.asarray(_SRGB8_LINEAR)
    return [lut[((rgba >> (8 * k)) & 255).astype(jnp.int32)] for k in range(3)]


def sky_matrix(tab, g):
    """M(g)'s 9 entries per pixel of the frame's g in float32 (`_index_rows`)."""
    return sc.table_matrix(tab, *_index_rows(tab, g), jnp.float32)


def _apply_rows(rgba, M):
    """Decode the sampler's sRGB8 (a 256-entry table), M(g) per pixel, Reinhard's tone map
    on the luminance and sRGB8 again."""
    return tone_encode(sc.apply_matrix(M, decode_rows(rgba)))


def tone_encode(o):
    """Linear float32 colour (3 arrays) to uint32 RGBA8: Reinhard's L / (1 + L) on the
    luminance (`diskio.tone_map`, 0 EV), sRGB encoding, 8 bits (alpha 255; `encode8`)."""
    L = jnp.maximum(_LUMINANCE[0] * o[0] + _LUMINANCE[1] * o[1] + _LUMINANCE[2] * o[2], 0.0)
    inv = 1.0 / (1.0 + L)
    out = jnp.full(o[0].shape, np.uint32(255 << 24), jnp.uint32)
    for k in range(3):
        v = encode8(o[k] * inv)
        out = out | (v << (8 * k))
    return out


_index_program = jax.jit(_index_rows)


@jax.jit
def _shift_rows_program(tab, rgba, i, t, scale):
    return _apply_rows(rgba, sc.table_matrix(tab, i, t, scale, jnp.float32))


def shift_frame(rgba, g):
    """The displayed frame's pixels (uint32 RGBA8, R in the low byte; black off the sphere)
    shifted by g and tone mapped, float32, in two programs: the table index and weight
    (materialised), then the matrix entries from the table's columns, decode, shift, tone
    map and encode. Measured on XLA CPU at 1920x1080: gathering the table's 9-entry rows
    took 105 ms, materialising the 9 entries between programs 65 ms, this 50 ms."""
    tab = sc.shift_table("float32")
    return _shift_rows_program(tab, rgba, *_index_program(tab, g))
