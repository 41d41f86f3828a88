"""The frequency shift of the sky's light (docs/physics.md §16), shared by both renderers.

g = nu_observed / nu_emitted of a photon that left the static sky sphere at r_sphere (or
infinity) and reaches the observer: with the backward tangent K = d - u of a unit viewing
direction d (so the observer measures unit frequency), the photon's Killing energy is
E = g(K, d/dt) = E(u) - sum_i d_i E(e_i) (`scene.tetrad_energies`), and a static emitter at
r_sphere measures E / sqrt(h(r_sphere)), so

    g = sqrt(h(r_sphere)) / E        (h = 1 at infinity).

Spectral model "mallett2019": a texel's linear sRGB (r, g, b) is the emission of the spectrum
S(lambda) = r S_r + g S_g + b S_b (Mallett & Yuksel 2019's reflectance-bounded sRGB basis, by
colour-science; white = 1 at every wavelength) lit by a Planck spectrum at WHITE_K (the CCT
of D65, the sRGB white): L(lambda) = S(lambda) B_lambda(lambda, WHITE_K). Seen with ratio g,
with I_nu / nu^3 invariant (beaming), I_lambda,obs(lambda) = g^5 L(g lambda) = S(g lambda)
B_lambda(lambda, g WHITE_K). The observed colour is linear in (r, g, b): a 3 x 3 matrix M(g),
normalised so that M(1) = I (the unshifted sky is the texture). A white texel seen with ratio
g is a Planck spectrum at g WHITE_K, exactly, which the tests check through colour-science's
own blackbody. Outside the basis's 380-780 nm the basis is held at its end values (about 1/3
each: the RGB carries no information there, so the UV and IR are grey); CMFs: CIE 1931 2 deg.

The reference evaluates M(g) per pixel (`shift_matrices`, float64); the fast path reads a
1-D table of M in log2 g (`ShiftTable`, `shift_table`, `shift_colour`). The spectral data
(colour-science's CMFs, the resampled basis and the sRGB matrix) ship as package data
(`scene/spectra/mallett2019.npz`, written by `python -m scene._shift`), so that the fast path
runs without colour-science. G = c = 1."""

import functools as ft
import os

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ._spacetime import h

SHIFTS = ("none", "doppler")
SPECTRA = ("mallett2019",)
WHITE_K = 6504.0  # the white texel's blackbody temperature (K): D65's correlated colour temp.
C2_NM_K = 1.438776877e7  # second radiation constant hc/k (CODATA 2018: 1.438776877e-2 m K)
DATA = os.path.join(os.path.dirname(__file__), "spectra", "mallett2019.npz")

# The fast path's table: nodes at log2 g = LOG2_LO + k / PER_OCTAVE. Below g = 2^LOG2_LO the
# sky is black (a white texel's luminance there is below 1e-70); above 2^LOG2_HI every
# visible wavelength samples the Rayleigh-Jeans tail (hc/(lambda k T) < 4e-4), where M grows
# linearly in g, and M(g) = M(g_hi) g / g_hi (relative error below 2e-4).
LOG2_LO, LOG2_HI, PER_OCTAVE = -6, 14, 256


def spectral_data_from_colour() -> dict:
    """The arrays of DATA from colour-science: wavelengths (nm) and CIE 1931 2 deg CMFs at
    1 nm over 360-830 nm, Mallett 2019's sRGB basis resampled to 0.1 nm over 380-780 nm (by
    colour-science's own Sprague interpolation) and the sRGB XYZ -> RGB matrix."""
    import diskio

    colour = diskio.colour_science()

    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    basis = colour.recovery.MSDS_BASIS_FUNCTIONS_sRGB_MALLETT2019
    fine = 380.0 + np.arange(4001) / 10.0  # 0.1 nm: S(g lambda) read between these linearly
    sprague = [
        colour.algebra.SpragueInterpolator(basis.wavelengths, basis.values[:, j])(fine)
        for j in range(3)
    ]
    return {
        "wavelengths": np.asarray(cmfs.wavelengths, np.float64),
        "cmfs": np.asarray(cmfs.values, np.float64),
        "basis_wavelengths": fine,
        "basis": np.stack(sprague, axis=-1).astype(np.float64),
        "xyz_to_rgb": np.asarray(colour.RGB_COLOURSPACES["sRGB"].matrix_XYZ_to_RGB, np.float64),
        "rgb_to_xyz": np.asarray(colour.RGB_COLOURSPACES["sRGB"].matrix_RGB_to_XYZ, np.float64),
    }


@ft.cache
def spectral_data() -> dict:
    """The shipped spectral data (`spectral_data_from_colour`, as written to DATA); read once.

    **Returns:**

    A dict of float64 NumPy arrays: `wavelengths` (471,) nm (360-830 at 1 nm), `cmfs`
    (471, 3) the CIE 1931 2 deg CMFs there, `basis_wavelengths` (4001,) nm (380-780 at
    0.1 nm), `basis` (4001, 3) Mallett 2019's sRGB basis there, and the (3, 3) sRGB matrices
    `xyz_to_rgb` and `rgb_to_xyz`.
    """
    with np.load(DATA) as z:
        return {k: z[k] for k in z.files}


def _basis_at(lam, grid, basis):
    """The basis (n, 3) on its uniform wavelength grid (n,) read linearly at wavelengths lam
    (...) in JAX: three arrays (...), one per channel, the numbers of jnp.interp(lam, grid,
    basis[:, j]), bit for bit (tests/test_shift.py checks the equality), with the cell found
    once for the three channels by arithmetic on the uniform grid (and one comparison each
    way, so that it is searchsorted's cell) instead of a binary search per channel (0.19 ->
    0.07 s per 4096 g), and each channel apart, with no trailing axis of 3 (0.07 -> 0.04 s:
    XLA CPU writes such an axis slowly; `_raw_matrices` then takes one matrix product per
    channel, and M(g) is the same as with the (..., 3) reading, bit for bit, on 8192 g of
    the table's range). The grid's cells are 0.1 nm wide, so interp's guard for empty cells
    never acts."""
    n = len(grid)
    lo0, step = float(grid[0]), (float(grid[-1]) - float(grid[0])) / (n - 1)
    grid = jnp.asarray(grid)
    # i: searchsorted(grid, lam, side="right") = the number of nodes <= lam, clipped to
    # [1, n - 1] as interp does; the estimate is off by at most one either way
    i = jnp.clip(jnp.floor((lam - lo0) / step).astype(jnp.int32) + 1, 1, n - 1)
    i = jnp.where((i < n - 1) & (grid[i] <= lam), i + 1, i)
    i = jnp.where((i > 1) & (grid[i - 1] > lam), i - 1, i)
    lo, hi = grid[i - 1], grid[i]
    t = (lam - lo) / (hi - lo)
    out = []
    for j in range(3):
        col = jnp.asarray(np.ascontiguousarray(basis[:, j]))
        f_lo, f_hi = col[i - 1], col[i]
        f = f_lo + t * (f_hi - f_lo)
        f = jnp.where(lam < grid[0], col[0], f)
        out.append(jnp.where(lam > grid[-1], col[-1], f))
    return out


def _planck(lam, ratio, xp):
    """B_lambda(lam, ratio WHITE_K) up to 2hc^2 (lam in nm): lam^-5 / (exp(c2 / (lam ratio
    WHITE_K)) - 1); 1/inf = 0 far in Wien."""
    return (1e3 / lam) ** 5 / xp.expm1(C2_NM_K / (lam * (ratio * WHITE_K)))


def _raw_matrices(g, xp):
    """M_XYZ->RGB sum_lambda cmf(lambda) S_j(g lambda) B_lambda(lambda, g T) (1 nm steps), up
    to a constant: (..., 3, 3), float64. g > 0."""
    d = spectral_data()
    lam = xp.asarray(d["wavelengths"])
    g = xp.asarray(g, np.float64)[..., None]
    lam_e = g * lam  # the emitted wavelength of what is seen at lam
    if xp is np:  # (the fast path's table and the normaliser: NumPy's own interp)
        S = np.stack(
            [np.interp(lam_e, d["basis_wavelengths"], d["basis"][:, j]) for j in range(3)], -1
        )
        xyz = xp.einsum("li,...l,...lj->...ij", d["cmfs"], _planck(lam, g, xp), S)
    else:  # a matrix product per channel of the basis (`_basis_at`: no axis of 3 per sample)
        w = _planck(lam, g, xp)
        cmfs = xp.asarray(d["cmfs"])
        S = _basis_at(lam_e, d["basis_wavelengths"], d["basis"])
        xyz = xp.stack([(w * S_j) @ cmfs for S_j in S], axis=-1)
    return xp.einsum("ki,...ij->...kj", d["xyz_to_rgb"], xyz)


@ft.cache
def _normaliser() -> np.ndarray:
    return np.linalg.inv(_raw_matrices(np.array(1.0), np))


def shift_matrices(g, xp=jnp):
    """M(g), for ratios g > 0: the observed linear sRGB is M(g) @ (texel's linear sRGB).

    M(1) = I to rounding (module docstring).

    **Arguments:**

    - `g`: the frequency ratios, > 0; array (...), converted to float64.
    - `xp`: numpy or jax.numpy (the default).

    **Returns:**

    A (..., 3, 3) float64 array.
    """
    return xp.einsum("ki,...ij->...kj", xp.asarray(_normaliser()), _raw_matrices(g, xp))


def white_luminance(M, xp=jnp):
    """The luminance Y of a white texel, (1, 1, 1), seen through M (..., 3, 3)."""
    y = xp.asarray(spectral_data()["rgb_to_xyz"][1])
    return xp.einsum("i,...ij->...", y, M)


class ShiftTable(eqx.Module):
    """M(g) at nodes log2 g = lo + k / per_octave, for the fast path.

    As log2 of the white texel's luminance s(g) (interpolated linearly: log s is smooth where s
    spans 250 octaves) and the matrix M / s (bounded), in the fast path's dtype; M / s is
    stored by entry (9 rows of n nodes), so that a reading gathers each entry from a
    contiguous row.

    **Fields:**

    - `log2_s`: (n,) log2 s at the nodes.
    - `m`: (9, n): entry k = 3 row + column of M / s at each node.
    - `lo`: log2 g of node 0 (static).
    - `per_octave`: nodes per octave of g (static).
    """

    log2_s: jnp.ndarray  # (n,)
    m: jnp.ndarray  # (9, n): entry k = 3 row + column of M / s at each node
    lo: float = eqx.field(static=True)
    per_octave: int = eqx.field(static=True)


@ft.cache
def _table_nodes():
    n = (LOG2_HI - LOG2_LO) * PER_OCTAVE + 1
    g = np.exp2(LOG2_LO + np.arange(n) / PER_OCTAVE)
    M = shift_matrices(g, np)
    s = white_luminance(M, np)
    return np.log2(s), (M / s[:, None, None]).reshape(n, 9)


@ft.cache
def shift_table(dtype="float32") -> ShiftTable:
    """The fast path's `ShiftTable` in dtype (built once per dtype in float64, then cast).

    Nodes at log2 g = LOG2_LO + k / PER_OCTAVE up to LOG2_HI (module constants).

    **Arguments:**

    - `dtype`: the table's dtype (default "float32").

    **Returns:**

    The `ShiftTable` (cached).
    """
    log2_s, m = _table_nodes()
    return ShiftTable(
        jnp.asarray(log2_s, dtype), jnp.asarray(m.T, dtype), lo=LOG2_LO, per_octave=PER_OCTAVE
    )


@ft.cache
def blackbody_table(dtype="float32") -> ShiftTable:
    """The blackbody's colour (`blackbody_colour`) at the shift table's nodes, for the fast
    path's disk frame (built once per dtype in float64, then cast).

    A `ShiftTable` whose `m` holds 3 rows (the linear sRGB channels at each node of log2 of
    the ratio g T / WHITE_K) and whose `log2_s` is 0 (no luminance factor): `table_reading`
    finds a ratio's node and weight, `table_colour` blends the channels. A Planck colour is
    smooth in log2 of the ratio, so linear reading at 1/256 octave errs by ~h^2/8 of its
    curvature, which grows down Wien's tail: against `blackbody_colour` on 4e4 ratios
    (2026-12-24), relative to the largest channel, max 6.7e-4 at ratios 1/8 to 1/4, 1.7e-4 at
    1/4 to 1/2, 3.8e-5 at 1/2 to 2, 4.9e-6 at 2 to 8 (0.17 of an 8-bit level at the worst);
    above the table the colour grows as the ratio (Rayleigh-Jeans), below it is black.

    **Arguments:**

    - `dtype`: the table's dtype (default "float32").

    **Returns:**

    The `ShiftTable` (cached).
    """
    n = (LOG2_HI - LOG2_LO) * PER_OCTAVE + 1
    rgb = blackbody_colour(np.exp2(LOG2_LO + np.arange(n) / PER_OCTAVE))
    return ShiftTable(jnp.zeros(n, dtype), jnp.asarray(rgb.T, dtype), lo=LOG2_LO,
                      per_octave=PER_OCTAVE)  # fmt: skip


def table_colour(table: ShiftTable, i, t, scale, dt):
    """The 3 channels per pixel of a colour table (`blackbody_table`) at a `table_reading`.

    **Arguments:**

    - `table`: the `ShiftTable` of a colour (3 rows in `m`).
    - `i`, `t`, `scale`: a `table_reading`, arrays of one shape (...).
    - `dt`: the dtype of the arithmetic and of the result.

    **Returns:**

    A list of 3 arrays (...): r, g, b.
    """
    m = table.m.astype(dt)
    return [scale * (m[k][i] + t * (m[k][i + 1] - m[k][i])) for k in range(3)]


def table_reading(table: ShiftTable, g):
    """Where ratios g read the table.

    **Arguments:**

    - `table`: the `ShiftTable`.
    - `g`: the ratios, > 0, in the reading's dtype; array (...).

    **Returns:**

    `(i, t, scale)`, each of g's shape: the node index i (int32), the weight t towards node
    i + 1 (linear in log2 g, g's dtype), and the scale of the reading: 0 below the table
    (black), g / g_hi above it (Rayleigh-Jeans, module docstring), else 1.
    """
    dt = g.dtype
    n = table.log2_s.shape[0]
    x = (jnp.log2(jnp.maximum(g, jnp.finfo(dt).tiny)) - table.lo) * table.per_octave
    xc = jnp.clip(x, 0.0, n - 1.0)
    i = jnp.clip(jnp.floor(xc).astype(jnp.int32), 0, n - 2)
    scale = jnp.where(x < 0, 0.0, jnp.maximum(g * jnp.asarray(2.0**-LOG2_HI, dt), 1.0))
    return i, xc - i.astype(dt), scale


def table_matrix(table: ShiftTable, i, t, scale, dt):
    """M(g)'s 9 entries (row-major) per pixel at a `table_reading`, in dt.

    Each entry's row of the table gathered at i and i + 1 and blended, times the blended
    luminance.

    **Arguments:**

    - `table`: the `ShiftTable`.
    - `i`, `t`, `scale`: a `table_reading`, arrays of one shape (...).
    - `dt`: the dtype of the arithmetic and of the result.

    **Returns:**

    A list of 9 arrays (...), entry k = 3 row + column of M(g).
    """
    ls, m = table.log2_s.astype(dt), table.m.astype(dt)
    s = jnp.exp2(ls[i] + t * (ls[i + 1] - ls[i])) * scale
    return [s * (m[k][i] + t * (m[k][i + 1] - m[k][i])) for k in range(9)]


def apply_matrix(M, c):
    """M's 9 entries (row-major) applied to a colour given as 3 arrays.

    **Arguments:**

    - `M`: a list of 9 arrays (`table_matrix`), entry k = 3 row + column.
    - `c`: the colour, a list of 3 arrays (r, g, b).

    All broadcasting.

    **Returns:**

    A list of 3 arrays of the broadcast shape, the colour M c.
    """
    return [M[3 * k] * c[0] + M[3 * k + 1] * c[1] + M[3 * k + 2] * c[2] for k in range(3)]


def shift_colour(table: ShiftTable, g, rgb):
    """The observed colour M(g) rgb per pixel from the table, in rgb's dtype.

    Linear in log2 g between nodes; black below the table, M(g_hi) g / g_hi above it (module
    docstring).

    **Arguments:**

    - `table`: the `ShiftTable`.
    - `g`: the ratios, array (...) (cast to rgb's dtype).
    - `rgb`: the texels' linear sRGB, (..., 3).

    **Returns:**

    A (..., 3) array in rgb's dtype.
    """
    c = [rgb[..., k] for k in range(3)]
    dt = rgb.dtype
    M = table_matrix(table, *table_reading(table, g.astype(dt)), dt)
    return jnp.stack(apply_matrix(M, c), axis=-1)


def sqrt_h_sphere(r_sphere, R):
    """sqrt(h(r_sphere)) of the sky sphere, 1 for the sphere at infinity.

    A static emitter's factor in g (docs/physics.md §16).

    **Arguments:**

    - `r_sphere`: the sphere's radius, > R or inf; array (converted to float64).
    - `R`: the Schwarzschild radius.

    **Returns:**

    A float64 array of r_sphere's shape (broadcast with R).
    """
    r_sph = jnp.asarray(r_sphere, jnp.float64)
    far = jnp.isinf(r_sph)
    return jnp.where(far, 1.0, jnp.sqrt(h(jnp.where(far, 2.0 * R, r_sph), R)))


def exact_colour(g, rgb, chunk=1024):
    """M(g) rgb per pixel from `shift_matrices` (float64, the reference's).

    In chunks of `chunk` pixels (each holds chunk x 471 x 3 spectral samples: at 1024 they stay
    in cache, ~14 us per pixel on a 2-core CPU against ~20-25 at 4096; the same numbers, bit for
    bit).

    **Arguments:**

    - `g`: the ratios, (n,) (converted to float64).
    - `rgb`: the texels' linear sRGB, (n, 3).
    - `chunk`: pixels per compiled call (default 1024).

    **Returns:**

    A (n, 3) NumPy float64 array; 0 where g <= 0.

    **Raises:**

    - `RuntimeError` without JAX's 64-bit mode (the sums run in float64).
    """
    g = np.asarray(g, np.float64)
    rgb = np.asarray(rgb, np.float64)
    M = _per_ratio(_program(), g, (3, 3), chunk)
    out = np.zeros(rgb.shape)
    ok = g > 0
    out[ok] = np.einsum("nij,nj->ni", M[ok], rgb[ok])
    return out


def _per_ratio(program, ratio, shape, chunk):
    """program's value (shape) per ratio > 0 (n,), 0 elsewhere, float64: in chunks of `chunk`
    ratios, the last padded with 1 (one compiled shape).

    **Raises:**

    - `RuntimeError` without JAX's 64-bit mode: the programs would silently run in float32
      (JAX truncates their float64 inputs), outside the bounds documented for every colour
      read through here (`exact_colour`, `blackbody_colour`, `node_colour`, `node_blackbody`:
      the Doppler-shifted sky of the reference and the disk's colours of every renderer).
    """
    _require_x64()
    ratio = np.asarray(ratio, np.float64)
    out = np.zeros((ratio.size, *shape))
    idx = np.flatnonzero(ratio > 0)
    for s in range(0, idx.size, chunk):
        j = idx[s : s + chunk]
        rj = np.pad(ratio[j], (0, chunk - j.size), constant_values=1.0)
        out[j] = np.asarray(program(jnp.asarray(rj)))[: j.size]
    return out


def _require_x64():
    if not jax.config.read("jax_enable_x64"):
        raise RuntimeError(
            "scene's spectral sums (the Doppler-shifted sky's colours and the disk's) run in "
            "float64: set JAX_ENABLE_X64=1, or call jax.config.update('jax_enable_x64', True) "
            "before creating any array."
        )


def _planck_rgb(ratio, xp):
    """N M_XYZ->RGB sum_lambda cmf(lambda) B_lambda(lambda, ratio WHITE_K) (1 nm steps, up to
    the constant of `_raw_matrices`; N its normaliser): (..., 3), float64. ratio > 0."""
    d = spectral_data()
    lam = xp.asarray(d["wavelengths"])
    ratio = xp.asarray(ratio, np.float64)[..., None]
    rgb = xp.asarray(_normaliser() @ d["xyz_to_rgb"] @ d["cmfs"].T)  # (3, wavelengths)
    return xp.einsum("kl,...l->...k", rgb, _planck(lam, ratio, xp))


@ft.cache
def _planck_white() -> np.ndarray:
    return _planck_rgb(np.array(1.0), np)


def blackbody_colour(ratio, chunk=4096):
    """The linear sRGB of a Planck spectrum at ratio WHITE_K, normalised so that ratio 1 is white.

    Beaming included: what a blackbody at T seen with frequency ratio g gives at
    ratio = g T / WHITE_K (docs/physics.md §19); normalised per channel so that ratio 1 is
    white, (1, 1, 1). It is a white texel's colour at the ratio (`exact_colour(ratio, ones)`)
    without the basis, whose white is 1 only to 1e-5: a Planck spectrum exactly, and no basis
    to read (~15x faster).

    **Arguments:**

    - `ratio`: the ratios, (n,).
    - `chunk`: ratios per compiled call (one compiled shape; default 4096).

    **Returns:**

    A (n, 3) NumPy float64 array; 0 where ratio <= 0.

    **Raises:**

    - `RuntimeError` without JAX's 64-bit mode (the sums run in float64).
    """
    return _per_ratio(_planck_program(), ratio, (3,), chunk)


@ft.cache
def _planck_program():
    white = _planck_white()
    return jax.jit(lambda r: _planck_rgb(r, jnp) / jnp.asarray(white))


@ft.cache
def _program():
    return jax.jit(shift_matrices)


def main():
    """Write DATA from colour-science (run when colour-science's data would change)."""
    import io

    import diskio

    buf = io.BytesIO()
    np.savez(buf, **spectral_data_from_colour())
    diskio.write_bytes(DATA, buf.getvalue())
    print(DATA)


if __name__ == "__main__":
    main()
