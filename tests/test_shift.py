"""The frequency shift (sky.shift = "doppler", docs/physics.md §16): g per pixel in both
renderers against the closed forms, the spectral model against colour-science, the fast
path's table against the exact matrices, the displayed frame, the harness's scoring of g, and
"none" doing no spectral work."""

import math
import tomllib

import colour
import jax.numpy as jnp
import numpy as np
import pytest
import rounding  # tests/ is on sys.path
from shift_forms import (
    EPS32,
    EPS64,
    closed_form,
    pixel_directions,
    sigma_bound,
    static_frame_velocity,
)

import diskio
import fastpath
import reference
import scene as sc
from benchmarks import renderers
from benchmarks.harness import _metrics
from scene import Status
from scene import _shift as sh


def _scene(
    observer: str, *, r_sphere="50.0", width=40, height=24, yaw=40.0, pitch=5.0, shift="doppler"
):
    text = f"""
[sky]
r_sphere = {r_sphere}
texture_width = 64
shift = "{shift}"
[observer]
{observer}
[camera]
width = {width}
height = {height}
fov_deg = 90.0
yaw_deg = {yaw}
pitch_deg = {pitch}
"""
    return sc.from_dict(tomllib.loads(text), name="t")


# the closed-form scenes: static outside, radial falls outside and inside the horizon, the
# circular orbit and a fast generic observer (0.9 c along phi-hat at r = 6 R)
STATIC = 'kind = "canonic"\nr = 4.0'
FALL_OUT = 'kind = "fall"\nr = 1.5\nr_start = 3.0'
FALL_IN = 'kind = "fall"\nr = 0.5\nr_start = 3.0'
ORBIT = 'kind = "orbit"\nr = 4.0\nr_turn = 4.0\nL = 1.7888543819998317\npsi_deg = 40\nzeta_deg = 30'
FAST = 'kind = "generic"\nr = 6.0\nu = [2.5131234497501733, 0.0, 0.0, 2.0647416048350564]'


@pytest.fixture(scope="module")
def renders():
    out = {}
    for name, ob in (("static", STATIC), ("fall-out", FALL_OUT), ("fall-in", FALL_IN),
                     ("orbit", ORBIT), ("fast", FAST)):  # fmt: skip
        s = _scene(ob, r_sphere="inf" if name == "fast" else "50.0")
        out[name] = (s, reference.render(s))
    return out


@pytest.mark.parametrize("name", ["static", "fall-out", "fall-in", "orbit", "fast"])
def test_reference_g_matches_the_closed_forms(renders, name):
    s, ref = renders[name]
    on = np.asarray(ref.status) == Status.SPHERE
    assert on.sum() > 100  # the scene shows the sky
    g, gc = np.asarray(ref.g), closed_form(s)
    assert g.dtype == np.float64
    assert np.all(g[~on] == 0)
    rel = np.abs(g[on] / gc[on] - 1.0)
    # Both sides are short chains of float64 operations on O(1) terms without cancellation
    # (the tetrad energies in closed form; the closed form written without it): under ~30
    # roundings each, 64 eps = 1.4e-14, well inside the 1e-12.
    assert rel.max() <= 64 * EPS64, (name, rel.max())
    if name == "static":  # every pixel sees the same g = sqrt(h(50) / h(4))
        assert np.allclose(g[on], math.sqrt((1 - 1 / 50) / (1 - 1 / 4)), rtol=8 * EPS64, atol=0)


def test_free_fall_sideways_g_is_constant_across_the_horizon():
    """Looking sideways in free fall from rest at r_start (d_forward = 0): g = sqrt(h_s) / E =
    sqrt(h(50) / h(3)) at every r, inside the horizon too."""
    want = math.sqrt((1 - 1 / 50) / (1 - 1 / 3))
    for r in (2.0, 1.0, 0.3):
        s = _scene(f'kind = "fall"\nr = {r}\nr_start = 3.0', width=1, height=1, yaw=90.0, pitch=0.0)
        ref = reference.render(s)
        assert int(ref.status[0, 0]) == Status.SPHERE
        # E = sqrt(h(3)) exactly up to ~4 roundings (h u^v - u^r and the quotient)
        assert abs(float(ref.g[0, 0]) / want - 1) <= 8 * EPS64, r


@pytest.mark.parametrize("name", ["static", "fall-out", "fall-in", "orbit", "fast"])
@pytest.mark.parametrize("config", ["sigma", "exact"])
def test_fast_g_matches_the_closed_forms(renders, name, config):
    s, ref = renders[name]
    fast = fastpath.render(s, config)
    dt = fastpath.configurations()[config].dtype
    assert np.asarray(fast.g).dtype == np.dtype(dt)
    on = (np.asarray(fast.status) == Status.SPHERE) & (np.asarray(ref.status) == Status.SPHERE)
    gc = closed_form(s)
    rel = np.abs(np.asarray(fast.g, np.float64) / gc - 1.0)
    bound = sigma_bound(s, dt) + 64 * EPS64  # + the closed form's own (test above)
    assert np.all(rel[on] <= bound[on]), (name, config, float(np.max(rel[on] / bound[on])))


@pytest.mark.parametrize("name", ["static", "fall-out", "orbit", "fast"])
def test_thesis_g_matches_the_closed_forms_outside(renders, name):
    """The psi pipeline's g (its aberration's Doppler factor, outside the horizon) in float32:
    den = gamma (1 + beta . n) is 1 plus a 3-term dot product of magnitude gamma |beta| (4
    roundings on gamma (1 + |beta|)), the pixel direction rounded to eps/2 per component (3 on
    gamma |beta|), then the canonic constants (3 casts, a product and a quotient): eps (7 gamma
    (1 + |beta|) / den + 5). With the exact tilt (the thesis's tilt moves the orbit's beta:
    measured, not rounding)."""
    s, ref = renders[name]
    fast = fastpath.render(s, "thesis-tilt-exact")
    on = (np.asarray(fast.status) == Status.SPHERE) & (np.asarray(ref.status) == Status.SPHERE)
    bound = _thesis_g_rounding(s)
    rel = np.abs(np.asarray(fast.g, np.float64) / closed_form(s) - 1.0)
    assert np.all(rel[on] <= bound[on]), (name, float(np.max(rel[on] / bound[on])))


def _thesis_g_rounding(s):
    """Per pixel, the relative rounding bound of the psi pipeline's float32 g
    (test_thesis_g_matches_the_closed_forms_outside)."""
    beta = static_frame_velocity(s.observer)
    bm = float(np.linalg.norm(beta))
    gamma = 1.0 / math.sqrt(1.0 - bm * bm)
    den = gamma * (1.0 - pixel_directions(s.camera) @ beta)
    return EPS32 * (7.0 * gamma * (1.0 + bm) / den + 5.0)


def test_thesis_tilt_shows_in_g(renders):
    """The thesis's tilt (5.3.7) gamma = zeta cos(phi) against the exact sin(gamma) = sin(zeta)
    cos(phi) (docs/physics.md §2) turns the plane it aberrates in about the direction of the
    centre by delta = zeta cos(phi) - asin(sin(zeta) cos(phi)) (0.0072 rad on this orbit,
    zeta = 30 deg, phi = 36.0 deg), so its g is the closed form's with beta turned by delta
    about the forward axis: g / g_exact - 1 = (1 - beta . d) / (1 - R(delta) beta . d) - 1
    exactly, per pixel, within the float32 rounding of its g (the test above) and the
    reference's 64 eps; the median |g / g_ref - 1| it predicts here, 1.49e-3, is what the
    harness measures (README: 1.3e-3 on orbit-doppler at 48x27)."""
    s, ref = renders["orbit"]
    fast = fastpath.render(s, "thesis")
    on = (np.asarray(fast.status) == Status.SPHERE) & (np.asarray(ref.status) == Status.SPHERE)
    rel = np.asarray(fast.g, np.float64)[on] / np.asarray(ref.g)[on] - 1.0
    zeta, phi = math.radians(30.0), float(s.observer.phi)  # ORBIT's zeta_deg
    delta = zeta * math.cos(phi) - math.asin(math.sin(zeta) * math.cos(phi))
    c, sn = math.cos(delta), math.sin(delta)
    beta = static_frame_velocity(s.observer)
    turned = np.array([[c, -sn, 0.0], [sn, c, 0.0], [0.0, 0.0, 1.0]]) @ beta
    d = pixel_directions(s.camera)[on]
    pred = (1.0 - d @ beta) / (1.0 - d @ turned) - 1.0
    bound = _thesis_g_rounding(s)[on] + 64 * EPS64
    assert np.all(np.abs(rel - pred) <= bound), float(np.max(np.abs(rel - pred) / bound))
    assert 7.1e-3 < delta < 7.2e-3 and abs(np.median(np.abs(pred)) - 1.49e-3) < 5e-6


def test_shift_none_does_no_spectral_work():
    s0 = _scene(ORBIT, shift="none")
    s1 = _scene(ORBIT)
    for cfg in ("sigma", "thesis"):
        a, b = fastpath.render(s0, cfg), fastpath.render(s1, cfg)
        assert a.g is None and b.g is not None
        # the geometry is the scene's, whatever the sky shows
        assert np.array_equal(np.asarray(a.status), np.asarray(b.status))
        assert np.array_equal(np.asarray(a.landing), np.asarray(b.landing))
    assert reference.render(s0).g is None


# ---- the spectral model -------------------------------------------------------------------


@pytest.mark.shipped
def test_shipped_spectral_data_is_colour_sciences():
    """The shipped arrays are colour-science's: its tabulated data (wavelengths, CMFs, the
    sRGB matrices) to the bit, since they are read, not computed; the basis resampled to
    0.1 nm by its Sprague interpolation within the largest difference two machines'
    evaluations can show (`rounding.sprague_rounding_bound`: BLAS's 6-term dot products and
    NumPy's power take other code paths on another CPU; seen: 76 of 12,003 values one ulp
    apart between AVX-512 and AVX2, 7% of the bound at most)."""
    shipped, live = sh.spectral_data(), sh.spectral_data_from_colour()
    assert set(shipped) == set(live)
    for k in ("wavelengths", "cmfs", "basis_wavelengths", "xyz_to_rgb", "rgb_to_xyz"):
        assert np.array_equal(shipped[k], live[k]), k  # tabulated: no arithmetic
    basis = colour.recovery.MSDS_BASIS_FUNCTIONS_sRGB_MALLETT2019
    fine = live["basis_wavelengths"]
    bound = np.stack(
        [rounding.sprague_rounding_bound(basis.wavelengths, basis.values[:, j], fine)
         for j in range(3)], axis=-1)  # fmt: skip
    ok = rounding.within(shipped["basis"], live["basis"], bound)
    assert ok.all(), (int((~ok).sum()), float(rounding.ulps(shipped["basis"], live["basis"]).max()))


# The spectral model written again from docs/physics.md §16 with colour-science's own pieces,
# not the suite's: Mallett 2019's basis read by colour-science's Sprague interpolator at the
# emitted wavelength g lambda itself (held at its end values beyond 380-780 nm), Planck's law
# by colour-science at g T_w (the model's c2, CODATA 2018), the CIE 1931 2 deg CMFs at 1 nm.
_CMFS = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
_BASIS = colour.recovery.MSDS_BASIS_FUNCTIONS_sRGB_MALLETT2019
_C2_M_K = 1.438776877e-2  # hc/k, m K (CODATA 2018), the model's constant


def _basis_at(x):
    """(n, 3) the basis at wavelengths x (nm) by colour-science's Sprague interpolation."""
    lo, hi = float(_BASIS.wavelengths[0]), float(_BASIS.wavelengths[-1])
    xc = np.clip(x, lo, hi)
    return np.stack([colour.algebra.SpragueInterpolator(_BASIS.wavelengths, _BASIS.values[:, j])(
        xc) for j in range(3)], axis=-1)  # fmt: skip


def _pipeline_matrix(g):
    """The unnormalised A(g) (3, 3): column j is the linear sRGB of primary j seen with ratio
    g, up to a constant, and the per-entry magnitudes of its sums (for bounds)."""
    lam = np.asarray(_CMFS.wavelengths, np.float64)
    B = colour.colorimetry.planck_law(lam * 1e-9, g * sh.WHITE_K, c1=1.0, c2=_C2_M_K)
    S = _basis_at(g * lam)
    xyz = np.einsum("li,l,lj->ij", np.asarray(_CMFS.values), B, S)
    M = np.asarray(colour.RGB_COLOURSPACES["sRGB"].matrix_XYZ_to_RGB)
    return M @ xyz, np.abs(M) @ np.abs(xyz), lam, B


@pytest.mark.parametrize("g", [0.5, 1.0, 1.7, 4.0])
def test_shift_matrices_are_colour_sciences_spectral_model(g):
    """M(g) = A(1)^-1 A(g) against the same model built from colour-science alone
    (`_pipeline_matrix`). The suite reads the basis linearly between 0.1 nm samples of the
    same Sprague interpolant, so at g = 1 (integer wavelengths, on the samples) the two agree
    to rounding, and elsewhere within the linear reading's error, h^2/8 max|S''| (h = 0.1
    nm; S'' from the interpolant's own second differences at 0.01 nm), carried through the
    CMF-and-Planck sums and the normaliser; rounding: the 471-term sums, gamma_471 of their
    magnitudes, and the 3x3 inverse, a few eps times its condition (~1.05)."""
    A1, mag1, *_ = _pipeline_matrix(1.0)
    Ag, magg, lam, B = _pipeline_matrix(g)
    N = np.linalg.inv(A1)
    want = N @ Ag
    got = sc.shift_matrices(np.array(g), np)
    # the linear reading's error per CMF sample: h^2/8 max|S''| around g lambda
    x = g * lam
    fine = np.stack([x - 0.1, x - 0.05, x, x + 0.05, x + 0.1])
    S = _basis_at(fine.ravel()).reshape(5, -1, 3)
    d2 = np.max(np.abs(S[2:] - 2 * S[1:-1] + S[:-2]), axis=0) / 0.05**2  # |S''|, (n, 3)
    dS = np.where((x >= 380.0) & (x <= 780.0), 1.0, 0.0)[:, None] * 0.1**2 / 8 * 2 * d2
    Mabs = np.abs(np.asarray(colour.RGB_COLOURSPACES["sRGB"].matrix_XYZ_to_RGB))
    dA = Mabs @ np.einsum("li,l,lj->ij", np.asarray(_CMFS.values), B, dS)
    rnd = rounding.gamma(471)
    bound = np.abs(N) @ (dA + 2 * rnd * magg) + np.abs(N) @ (2 * rnd * mag1) @ np.abs(want)
    bound += 16 * EPS64 * np.abs(want).max()  # the inverse's rounding (cond ~1.05)
    assert np.all(np.abs(got - want) <= bound), (np.abs(got - want).max(), bound.max())
    if g == 1.0:  # M(1) is I, and the suite's normaliser is colour-science's pipeline's
        assert np.abs(got - np.eye(3)).max() <= bound.max()
        ours = sh._normaliser()  # up to the constant factor of Planck's law (c1, units)
        k = ours[0, 0] / N[0, 0]
        assert np.abs(ours / k - N).max() <= 64 * EPS64 * np.abs(N).max()


@pytest.mark.parametrize("g", [0.25, 0.5, 0.9, 1.1, 2.0, 4.0, 10.0])
def test_white_texel_is_a_blackbody_at_g_times_T(g):
    """A white texel seen with ratio g is a Planck spectrum at g T_w exactly (beaming
    included), checked through colour-science's own blackbody and integration. The basis's
    white is 1 only to delta = max |S_r + S_g + S_b - 1| (1e-5), a relative error of at most
    delta in each XYZ integral; XYZ -> RGB and the normaliser amplify it by at most their
    infinity-norm condition numbers."""
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    shape = colour.SpectralShape(360, 830, 1)
    d = sh.spectral_data()
    N = np.linalg.inv(_pipeline_matrix(1.0)[0])  # colour-science's pipeline's, not the suite's

    def rgb(T):
        bb = colour.sd_blackbody(T, shape, c2=sh.C2_NM_K * 1e-9)
        return d["xyz_to_rgb"] @ colour.sd_to_XYZ(bb, cmfs, method="Integration", k=1.0)

    want = N @ rgb(g * sh.WHITE_K) / (N @ rgb(sh.WHITE_K))  # normalised: white at g = 1 is 1
    got = sc.shift_matrices(np.array(g), np) @ np.ones(3)
    delta = float(np.abs(d["basis"].sum(axis=1) - 1.0).max())
    assert delta < 1e-4  # the basis sums to 1 as Mallett & Yuksel built it

    def cond(A):
        return np.abs(A).sum(1).max() * np.abs(np.linalg.inv(A)).sum(1).max()

    bound = 2 * delta * cond(d["xyz_to_rgb"]) * cond(N) + 1e-12
    assert np.abs(got - want).max() / np.abs(want).max() <= bound


def test_the_basis_reading_is_interps_bit_for_bit():
    """The reference's reading of the basis (`scene._shift._basis_at`: the cell found once by
    arithmetic on the uniform 0.1 nm grid, corrected by one comparison each way) gives
    jnp.interp's numbers per channel, bit for bit, in the same run: on every node, its two
    neighbouring doubles, random emitted wavelengths across the table's range of g, and
    outside the grid (held at the end values)."""
    import jax

    d = sh.spectral_data()
    grid, basis = d["basis_wavelengths"], d["basis"]
    rng = np.random.default_rng(8)
    g = np.exp2(rng.uniform(sh.LOG2_LO, sh.LOG2_HI, 300))
    lam = np.concatenate([(g[:, None] * d["wavelengths"][None, ::5]).ravel(), grid,
                          np.nextafter(grid, 0.0), np.nextafter(grid, np.inf),
                          [0.0, 379.99999, 780.00001, 1e6]])  # fmt: skip
    got = np.stack(jax.jit(lambda x: sh._basis_at(x, grid, basis))(jnp.asarray(lam)), axis=-1)
    want = np.stack([np.asarray(jax.jit(lambda x, j=j: jnp.interp(x, grid, basis[:, j]))(lam))
                     for j in range(3)], axis=-1)  # fmt: skip
    assert np.array_equal(got, want)


@pytest.mark.parametrize("ratio", [0.05, 0.3, 0.9, 1.0, 1.6, 5.0, 40.0])
def test_blackbody_colour_is_a_planck_spectrum(ratio):
    """scene.blackbody_colour (the disk's blackbody, docs/physics.md §19) against colour-science's
    own blackbody and integration: the linear sRGB of a Planck spectrum at ratio T_w, normalised
    per channel by the one at T_w, through colour-science's pipeline normaliser N (a ratio per
    channel does not depend on N's scale; the suite's is N to 64 eps of its entries, test_
    shift_matrices_are_colour_sciences_spectral_model). Rounding: each channel is a 471-term
    sum of positive terms (gamma_471), Planck's law per term (a few eps) and the two
    normalisers' 64 eps, mixed by N's row with signs (amplified by kappa = (|N| |v|) / |N v|
    of each side)."""
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    shape = colour.SpectralShape(360, 830, 1)
    d = sh.spectral_data()
    N = np.linalg.inv(_pipeline_matrix(1.0)[0])  # colour-science's pipeline's, not the suite's

    def v(T):
        bb = colour.sd_blackbody(T, shape, c2=sh.C2_NM_K * 1e-9)
        return d["xyz_to_rgb"] @ colour.sd_to_XYZ(bb, cmfs, method="Integration", k=1.0)

    vg, v1 = v(ratio * sh.WHITE_K), v(sh.WHITE_K)
    want = (N @ vg) / (N @ v1)
    got = sc.blackbody_colour(np.array([ratio]))[0]

    def kappa(w):
        return (np.abs(N) @ (np.abs(d["xyz_to_rgb"]) @ np.abs(np.linalg.solve(d["xyz_to_rgb"], w)))
                / np.abs(N @ w))  # fmt: skip

    bound = (471 + 8 + 64) * EPS64 * (kappa(vg) + kappa(v1))
    assert np.all(np.abs(got - want) <= bound * np.abs(want)), (got, want, bound)


def test_blackbody_colour_rules():
    """0 for ratios <= 0 (a disk at T = 0), white at ratio 1 (to the two sums' rounding), and
    the white texel's colour (exact_colour of ones) to the basis's white, 1e-5."""
    r = np.array([-1.0, 0.0, 1.0, 2.0])
    got = sc.blackbody_colour(r)
    assert np.all(got[:2] == 0.0)
    np.testing.assert_allclose(got[2], 1.0, rtol=1e-13)
    delta = float(np.abs(sh.spectral_data()["basis"].sum(axis=1) - 1.0).max())
    white = sc.exact_colour(r[2:], np.ones((2, 3)))
    assert np.all(np.abs(got[2:] - white) <= 4 * delta * np.abs(white))


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_table_matches_the_exact_matrices(dtype):
    """The table's linear reading in log2 g of log2 s and M/s is within its interpolation
    bound h^2 max|f''| / 8 on each interval (from the nodes' second and third differences),
    the log's error entering as 2^e - 1, plus the dtype's rounding of the reading (below)."""
    rng = np.random.default_rng(3)
    lg = rng.uniform(-3.0, 6.0, 4000)
    g = np.exp2(lg)
    exact = sh.shift_matrices(g, np)
    eye = np.eye(3)
    tab = sc.shift_table(dtype)
    got = np.stack(
        [np.asarray(sc.shift_colour(tab, jnp.asarray(g, dtype), jnp.asarray(np.broadcast_to(
            eye[k], (g.size, 3)), dtype))) for k in range(3)], axis=-1)  # fmt: skip
    log2_s, m = sh._table_nodes()
    i = np.floor((lg - sh.LOG2_LO) * sh.PER_OCTAVE).astype(int)

    def curvature(f):
        # h^2 max |f''| over the interval [i, i + 1]: the second differences of the nodes
        # around it plus the third and fourth (how far f'' moves between nodes)
        d2 = np.abs(np.diff(f, 2, axis=0))
        d3 = np.abs(np.diff(f, 3, axis=0))
        d3[:-1] += np.abs(np.diff(f, 4, axis=0))
        window = np.clip(i[:, None] + np.arange(-2, 2)[None, :], 0, len(d3) - 1)
        return d2[window].max(axis=1) + d3[window].max(axis=1)

    s = sh.white_luminance(exact, np)
    e_log = curvature(log2_s) / 8 * math.log(2)
    m_big = np.maximum(np.abs(m[i]), np.abs(m[i + 1]))  # |M/s| on the interval
    entries = s[:, None] * (m_big * np.expm1(e_log)[:, None] + curvature(m) / 8)
    # The reading's rounding in dtype: the node coordinate x = (log2 g - lo) per_octave is off
    # by dx <= 2 eps per_octave (|log2 g| + |lo| + 1) nodes (g's cast and log2, the
    # subtraction; the power-of-2 scaling is exact), which moves log2 s and M/s by dx times
    # their node differences; the cast nodes (log2 s of size up to 250 absolute, eps/2) and
    # the blend, exp2 and products (6 eps relative).
    eps = float(np.finfo(dtype).eps)
    dx = 2 * eps * sh.PER_OCTAVE * (np.abs(lg) + abs(sh.LOG2_LO) + 1)
    d_ls = np.abs(log2_s[i + 1] - log2_s[i])
    d_m = np.abs(m[i + 1] - m[i])
    log_err = math.log(2) * (eps * np.abs(log2_s[i]) + dx * d_ls)
    rounding = s[:, None] * (m_big * (log_err + 6 * eps)[:, None] + dx[:, None] * d_m)
    bound = (entries + rounding).reshape(-1, 3, 3)
    assert np.all(np.abs(got - exact) <= bound)


def test_table_colour_difference_is_far_below_visible():
    """The fast path's table against the exact matrices in what a viewer sees: CIEDE2000 of
    random colours over 0.25 < g < 16 (measured p99 0.006, max 0.015 with 256 nodes per
    octave). 0.1 is a tenth of a just-noticeable difference."""
    rng = np.random.default_rng(4)
    g = np.exp2(rng.uniform(-2.0, 4.0, 5000))
    rgb = rng.uniform(0.0, 1.0, (g.size, 3))
    exact = np.einsum("nij,nj->ni", sh.shift_matrices(g, np), rgb)
    got = np.asarray(sc.shift_colour(sc.shift_table("float32"), jnp.asarray(g, "float32"),
                                     jnp.asarray(rgb, "float32")))  # fmt: skip
    assert _metrics.delta_e_2000(exact, got).max() < 0.1


def test_table_ends():
    """Below the table the sky is black; above it M grows linearly in g (Rayleigh-Jeans): at
    2^15 within 2e-4 of the exact matrices (hc / (lambda k g T) < 2e-4 there)."""
    tab = sc.shift_table("float64")
    one = jnp.ones((1, 3))
    assert np.all(np.asarray(sc.shift_colour(tab, jnp.asarray([2.0**-7]), one)) == 0)
    g = 2.0**15
    got = np.asarray(sc.shift_colour(tab, jnp.asarray([g]), one))[0]
    want = sh.shift_matrices(np.array(g), np) @ np.ones(3)
    assert np.abs(got / want - 1).max() < 2e-4


# ---- the displayed frame, the files and the harness ---------------------------------------


def test_frame_shift_is_the_tone_mapped_render_of_its_own_sampler():
    """fastpath.display with the shift: its unshifted sampler's sRGB8, decoded, shifted by the
    pipeline's g (float64 here), tone mapped and encoded, to within one 8-bit level (the
    float32 table's and tone map's rounding moves a value across at most one rounding
    boundary)."""
    s = _scene(ORBIT, width=48, height=27)
    s0 = _scene(ORBIT, width=48, height=27, shift="none")
    rgba0 = np.asarray(fastpath.display(s0, "sigma"))
    rgba1 = np.asarray(fastpath.display(s, "sigma"))
    g = np.asarray(fastpath.render(s, "sigma").g, np.float64)
    st = np.asarray(fastpath.render(s0, "sigma").status)
    c8 = np.stack([(rgba0 >> (8 * k)) & 255 for k in range(3)], -1)
    lin = colour.cctf_decoding(c8 / 255.0, function="sRGB")
    on = st == Status.SPHERE
    shifted = np.zeros(lin.shape)
    shifted[on] = np.einsum("nij,nj->ni", sh.shift_matrices(g[on], np), lin[on])
    want = np.round(colour.cctf_encoding(diskio.tone_map(shifted), function="sRGB") * 255)
    got = np.stack([(rgba1 >> (8 * k)) & 255 for k in range(3)], -1)
    assert np.abs(got.astype(int) - want.astype(int)).max() <= 1


class _GRenderer:
    """A plugin that returns the reference's geometry and a g of its own (perturbed by
    `scale`), without colour."""

    name, version = "g-plugin", "1"

    def __init__(self, ref, scale):
        self.ref, self.scale = ref, scale

    def render(self, scene):
        return {"status": self.ref.status, "landing": self.ref.landing,
                "g": np.asarray(self.ref.g) * self.scale}  # fmt: skip


def _encode8_pair(c):
    from fastpath import _shift as fsh

    c = jnp.asarray(np.asarray(c, np.float32))
    return np.asarray(fsh.encode8(c)), np.asarray(fsh._encode_formula_program(c))


def test_encode8_by_table_is_the_power_formulas_code():
    """The 8-bit sRGB code read from its table (`fastpath._shift.encode8`, what the shifted and
    the disk frames encode with) is the power formula's on this machine: every float32 within
    256 ulps of each of the 255 code thresholds and of each bin's lower edge (where a table
    built from another CPU's rounding, or a formula whose code decreased, would show), and
    2^20 values across [-0.5, 1.5]. Against colour-science's float64 encoding (an independent
    definition): the same code wherever its 255 c + 0.5 lies more than 1e-4 from an integer;
    the float32 formula's own error is below that (pow within 2 ulps and three roundings on a
    value <= 255.5: ~5 x 255.5 x 6e-8 = 7.7e-5)."""
    from fastpath import _shift as fsh

    base, threshold = fsh._encode_table()
    steps = threshold[np.isfinite(threshold)]
    assert len(steps) == 255 and np.all(np.diff(steps) > 0)
    edges = (np.arange(fsh.ENCODE_BINS) / fsh.ENCODE_BINS).astype(np.float32)
    around = np.concatenate([steps, edges]).view(np.int32)[:, None] + np.arange(-256, 257)
    around = around[(around >= 0) & (around <= np.float32(1.5).view(np.int32))]
    rng = np.random.default_rng(8)
    values = np.concatenate([around.astype(np.int32).view(np.float32),
                             rng.uniform(-0.5, 1.5, 1 << 20).astype(np.float32),
                             np.float32([0.0, -0.0, 1.0, 1e-30, 2.0, 1e30])])  # fmt: skip
    got, want = _encode8_pair(values)
    assert np.array_equal(got, want), values[got != want][:5]
    c64 = np.clip(values.astype(np.float64), 0.0, 1.0)
    x = colour.cctf_encoding(c64, function="sRGB") * 255.0 + 0.5
    clear = np.abs(x - np.round(x)) > 1e-4
    assert clear.mean() > 0.9  # (the neighbourhoods of the steps are excluded)
    assert np.array_equal(got[clear], np.floor(x[clear]).astype(np.uint32))


@pytest.mark.slow  # ~30 s here: 1.07e9 values in 64 chunks
def test_encode8_by_table_is_the_formulas_code_at_every_float32_in_0_1():
    """Every float32 in [0, 1] (the values the tone map's output takes): the table's code is
    the power formula's (tests/test_shift.py's neighbourhood check, exhaustively)."""
    top = int(np.float32(1.0).view(np.int32)) + 1
    step = 1 << 24
    for start in range(0, top, step):
        got, want = _encode8_pair(np.arange(start, min(start + step, top), dtype=np.int32)
                                  .view(np.float32))  # fmt: skip
        assert np.array_equal(got, want), start


def test_harness_scores_a_plugins_g(renders):
    s, ref = renders["orbit"]
    res, refused, err = renderers.render_frame(_GRenderer(ref, 1.0 + 1e-3), s)
    assert refused is None and err is None
    summary, maps = _metrics.compare(ref, res)
    # g off by exactly 1e-3 everywhere: the statistics say so
    assert abs(summary["g_rel"]["all"]["median"] - 1e-3) < 1e-9
    # without colour the harness shifts the sampled sky by the plugin's own g: 1e-3 off in g
    # moves a colour by |d ln(M(g) c) / d ln g| x 1e-3, at most 9.3e-3 over this orbit's g
    # (0.74 to 1.76: beaming's g^4 times the Planck tail, the white texel's steepest channel),
    # so 2e-2 holds it with a factor 2 for tinted texels
    on = np.asarray(ref.status) == Status.SPHERE
    assert np.allclose(np.asarray(res.colour)[on], np.asarray(ref.colour)[on], rtol=2e-2)
    assert "g_rel" in maps


def test_a_bad_g_is_refused_with_the_pixel(renders):
    s, ref = renders["orbit"]
    res, refused, err = renderers.render_frame(_GRenderer(ref, -1.0), s)
    assert res is None and "'g'" in err and "> 0 where status is SPHERE" in err


@pytest.mark.slow  # 46-62 s; CI's 12-minute aim (docs/testing.md)
def test_compare_says_which_renderers_ignored_the_shift(tmp_path):
    """A renderer that returns no g on a shifted scene is named as such (g_scored False), not
    silently scored on colour alone; the built-ins return g; a refusal is neither."""
    import json

    from benchmarks import _cli

    # Two shifted views from one canonic observer at 16 x 9 (one compiled reference program,
    # radial observer: the orbit's would compile its own uncertainty program, ~15 s): with
    # the sky at infinity, which Bruneton renders (without g), and at 50 R, which it declines
    scenes = []
    for stem, r_sphere in (("static-doppler", "inf"), ("static-doppler-50", "50.0")):
        scene_file = tmp_path / f"{stem}.toml"
        scene_file.write_text(f'[sky]\nr_sphere = {r_sphere}\nshift = "doppler"\n'
                              '[observer]\nkind = "canonic"\nr = 4.0\n')  # fmt: skip
        scenes.append(str(scene_file))
    out = tmp_path / "cmp"
    # (Bruneton's table at test_peers' 128 x 128, dphi 1e-4, shared through its disk cache:
    # what is scored here is whether g came back, not the table; the paper's 512 x 512 table
    # is a 30-90 s precompute on a fresh machine)
    small = [f"bruneton2020.{k}" for k in ("width=128", "height=128", "dphi=1e-4")]
    argv = ["compare", *scenes, "typical", "--size", "16x9",
            "--config", "sigma", "--renderer", "bruneton2020", "--out", str(out),
            "--no-progress", *(a for k in small for a in ("--set", k))]  # fmt: skip
    assert _cli.main(argv) == 0
    with open(out / "compare.json") as f:
        got = {(r["frame"], r["config_name"]): r["g_scored"] for r in json.load(f)["results"]}
    assert got == {
        ("static-doppler", "sigma"): True,
        ("static-doppler", "bruneton2020"): False,
        ("static-doppler-50", "sigma"): True,
        ("static-doppler-50", "bruneton2020"): None,  # declined: its sky is at infinity only
        ("typical", "sigma"): None,  # no shift asked for
        ("typical", "bruneton2020"): None,
    }


# --- The disk's node readings (scene.node_colour, scene.node_blackbody; docs/physics.md §19) ---


def _term_bounds(ratio, per_octave, basis):
    """Per ratio (n,) and wavelength term l: bounds over the reading's cell [x_a, x_b] (x =
    log2 ratio, h = 1 / per_octave) on each term g_lj(x) = phi_l(x) S_j(u_l(x)) of the spectral
    sum (phi_l = Planck at lambda_l and temperature 2^x WHITE_K, u_l = lambda_l 2^x the emitted
    wavelength, S_j the basis read linearly; basis None: S = 1): (G0, G1, TV) = max |g|, max
    |g'| and the total variation of g' over the cell, (n, 471, J).

    phi' = phi ln2 q(y) and phi'' = phi ln2^2 (q^2 - y q'(y)) with y = c2 / (lambda T), q = y /
    (1 - e^-y); phi grows with x, q with y (so falls with x) and 0 < q' < 1 (e^-y > 1 - y), so
    on the cell phi <= phi(x_b), |phi'| <= phi(x_b) ln2 q(y_a), |phi''| <= phi(x_b) ln2^2 (q(y_a)^2
    + y_a). On a piece where S is linear with slope sigma (per nm), g'' = phi'' S + 2 phi'
    sigma u' + phi sigma u'' (u' = u ln2, u'' = u ln2^2); where u crosses a basis node, g' jumps
    by phi u' |Delta sigma| (the ends of the basis, held outside 380-780 nm, are such nodes).
    TV(g') <= h max |g''| + the jumps."""
    d = sh.spectral_data()
    lam = d["wavelengths"][None, :]
    x = np.log2(ratio)[:, None]
    xa = np.floor(x * per_octave) / per_octave
    xb = xa + 1.0 / per_octave
    h = 1.0 / per_octave
    ln2 = math.log(2)
    y_a = sh.C2_NM_K / (lam * 2.0**xa * sh.WHITE_K)
    q_a = y_a / -np.expm1(-y_a)
    phi_b = sh._planck(lam, 2.0**xb, np)
    d0, d1, d2 = phi_b, phi_b * ln2 * q_a, phi_b * ln2**2 * (q_a**2 + y_a)
    if basis is None:
        return d0[..., None], d1[..., None], (h * d2)[..., None]
    grid, vals = d["basis_wavelengths"], d["basis"]
    u_a, u_b = lam * 2.0**xa, lam * 2.0**xb
    # slopes of the reading per cell c = searchsorted(grid, u, "right"): 0 outside the grid
    slope = np.zeros((grid.size + 1, 3))
    slope[1:-1] = np.diff(vals, axis=0) / np.diff(grid)[:, None]
    c_a, c_b = np.searchsorted(grid, u_a, "right"), np.searchsorted(grid, u_b, "right")
    assert np.all(c_b - c_a <= 2)  # the cell spans at most 2 nodes in u: enumerate them
    sig = np.abs(slope[c_a])
    jumps = np.zeros(sig.shape)
    for off in (1, 2):
        inside = (c_a + off <= c_b)[..., None]
        c = np.minimum(c_a + off, grid.size)
        sig = np.maximum(sig, np.where(inside, np.abs(slope[c]), 0.0))
        jumps += np.where(inside, np.abs(slope[c] - slope[c - 1]), 0.0)
    S_ends = np.maximum(
        np.abs(np.stack([np.interp(u_a, grid, vals[:, j]) for j in range(3)], -1)),
        np.abs(np.stack([np.interp(u_b, grid, vals[:, j]) for j in range(3)], -1)),
    )
    S_max = S_ends + sig * (u_b - u_a)[..., None]
    ub = (u_b * ln2)[..., None]
    G0 = d0[..., None] * S_max
    G1 = d1[..., None] * S_max + d0[..., None] * sig * ub
    g2 = d2[..., None] * S_max + 2 * d1[..., None] * sig * ub + d0[..., None] * sig * ub * ln2
    return G0, G1, h * g2 + d0[..., None] * ub * jumps


def _node_reading_bound(ratio, per_octave, W, W_s, basis):
    """The bound on `_node_reading`'s error per ratio and output o, (n, O), for an output
    f_o = sum_lj W[o, l, j] g_lj and white luminance s = sum_lj W_s[l, j] g_lj. Linear
    interpolation on a cell of width h is off by at most h/4 TV(f') (f - L = -int G df', 0 <=
    G <= h/4). The reading interpolates L = log2 s and U = f / s: |L~ - L| <= e_L = h/4 TV(L'),
    |U~ - U| <= e_U = h/4 TV(U'), so |R - f| <= s_max ((2^e_L - 1)(U_max + e_U) + e_U), with
    TV(L') <= (TV(s') / s_min + h (s1 / s_min)^2) / ln2 and TV(U') <= TV(f') / s_min + 2 h f1
    s1 / s_min^2 + f0 TV(s') / s_min^2 + 2 h f0 s1^2 / s_min^3 (d(f'/s) and d(f s'/s^2) term by
    term); s_min, s_max the end values -/+ h s1 / 2."""
    G0, G1, TV = _term_bounds(ratio, per_octave, basis)
    A, A_s = np.abs(W), np.abs(W_s)
    f0, f1, tf = (np.einsum("olj,nlj->no", A, G) for G in (G0, G1, TV))
    s1, ts = (np.einsum("lj,nlj->n", A_s, G)[:, None] for G in (G1, TV))
    h, ln2 = 1.0 / per_octave, math.log(2)
    x = np.log2(ratio)
    ends = np.exp2(np.stack([np.floor(x * per_octave), np.floor(x * per_octave) + 1]) / per_octave)
    s_ends = np.stack([np.einsum("lj,nlj->n", W_s, _terms(e, basis)) for e in ends])
    s_min = (s_ends.min(axis=0) - h * s1[:, 0] / 2)[:, None]
    s_max = (s_ends.max(axis=0) + h * s1[:, 0] / 2)[:, None]
    assert np.all(s_min > 0)
    e_L = h / 4 * (ts / s_min + h * (s1 / s_min) ** 2) / ln2
    e_U = h / 4 * (tf / s_min + 2 * h * f1 * s1 / s_min**2 + f0 * ts / s_min**2
                   + 2 * h * f0 * s1**2 / s_min**3)  # fmt: skip
    return s_max * (np.expm1(e_L * ln2) * (f0 / s_min + e_U) + e_U), f0


def _terms(ratio, basis):
    """g_lj at the ratios (n,): (n, 471, J)."""
    d = sh.spectral_data()
    lam = d["wavelengths"][None, :]
    phi = sh._planck(lam, ratio[:, None], np)
    if basis is None:
        return phi[..., None]
    u = lam * ratio[:, None]
    S = np.stack([np.interp(u, d["basis_wavelengths"], d["basis"][:, j]) for j in range(3)], -1)
    return phi[..., None] * S


def _rounding(f0, extra=0):
    # the exact sums and the nodes' sums: 471 terms each (gamma_471 of the sum of |terms|
    # bounded by f0), the two normalisers' products (64 eps, as in the tests above), and
    # the reading: log2 and exp2 of log2 s (|log2 s| <= 300 here, eps each, times ln2), the
    # blend and products (8 eps)
    return (2 * (471 + 64) + 300 + 8 + extra) * EPS64 * f0


def test_node_colour_is_within_its_derived_bound():
    """scene.node_colour against the exact sum (`shift_matrices`) over 1/8 < g < 8 and at the
    nodes, within the interpolation bound derived above from the spectral sum's own terms
    (`_node_reading_bound`), plus rounding. The bound is checked to be within 30x of the
    worst error it bounds (so it says something), and the worst error measured relative to
    M's largest entry is at most NODE_ERROR, the documented figure."""
    rng = np.random.default_rng(11)
    nodes = np.exp2(np.arange(-3, 4) / sc.NODES_PER_OCTAVE)
    g = np.concatenate([np.exp2(rng.uniform(-3.0, 3.0, 800)), nodes, [1.0, 0.5, 2.0]])
    eye = np.eye(3)
    got = np.stack([sc.node_colour(g, np.broadcast_to(eye[k], (g.size, 3))) for k in range(3)],
                   axis=-1)  # fmt: skip
    exact = sh.shift_matrices(g, np)
    d = sh.spectral_data()
    C = sh._normaliser() @ d["xyz_to_rgb"] @ d["cmfs"].T  # (3, 471): M_ij = sum_l C_il g_lj
    W = np.einsum("il,jk->ijlk", C, eye).reshape(9, C.shape[1], 3)
    W_s = np.broadcast_to((d["rgb_to_xyz"][1] @ C)[:, None], (C.shape[1], 3))
    bound, f0 = _node_reading_bound(g, sc.NODES_PER_OCTAVE, W, W_s, "mallett2019")
    err = np.abs(got - exact).reshape(-1, 9)
    limit = bound + _rounding(f0)
    assert np.all(err <= limit), np.max(err / limit)
    assert np.max(err / limit) > 1 / 30
    scale = np.abs(exact).reshape(-1, 9).max(axis=1)
    assert (bound.max(axis=1) / scale).max() <= 5e-6  # the bound's size, as documented
    assert (err.max(axis=1) / scale).max() <= sc.NODE_ERROR


def test_node_blackbody_is_within_its_derived_bound():
    """scene.node_blackbody against `blackbody_colour` over 1/8 < ratio < 8: the same bound
    with S = 1 (a Planck spectrum has no kinks: the error is the curvature's, ~h^2)."""
    rng = np.random.default_rng(12)
    r = np.exp2(rng.uniform(-3.0, 3.0, 800))
    got, exact = sc.node_blackbody(r), sc.blackbody_colour(r)
    d = sh.spectral_data()
    white = sh._planck_white()
    C = (sh._normaliser() @ d["xyz_to_rgb"] @ d["cmfs"].T) / white[:, None]
    W, W_s = C[..., None], (d["rgb_to_xyz"][1] @ C)[:, None]
    bound, f0 = _node_reading_bound(r, sc.NODES_PER_OCTAVE, W, W_s, None)
    err = np.abs(got - exact)
    limit = bound + _rounding(f0, extra=471)  # (the white's own sum divides each channel)
    assert np.all(err <= limit), np.max(err / limit)
    rel = err.max(axis=1) / np.abs(exact).max(axis=1)
    assert rel.max() <= 6e-9  # the documented figure for ratios in [1/8, 8]


def test_node_readings_depend_on_their_own_ratio_only(monkeypatch):
    """A crossing's colour is the same whatever else is read beside it (the nodes are fixed,
    each computed by the same program in chunks of 1024; the blend runs in chunks, here of
    1024 so that the 3002 readings span several, the last padded): a subset, a permutation
    and a single ratio give the numbers of the whole, bit for bit; 0 for ratios <= 0. Each
    call computes its nodes afresh (nothing kept: what makes keeping them sound is this)."""
    from scene import _nodes

    monkeypatch.setattr(_nodes, "_BLEND", 1024)

    def afresh(read, *args):
        monkeypatch.setattr(_nodes, "_kept", {})
        return read(*args)

    rng = np.random.default_rng(13)
    g = np.concatenate([np.exp2(rng.uniform(-4.0, 4.0, 3000)), [0.0, -1.0]])
    rgb = rng.uniform(0.0, 1.0, (g.size, 3))
    whole = afresh(sc.node_colour, g, rgb)
    perm = rng.permutation(g.size)
    assert np.array_equal(afresh(sc.node_colour, g[perm], rgb[perm]), whole[perm])
    assert np.array_equal(afresh(sc.node_colour, g[17:18], rgb[17:18]), whole[17:18])
    assert np.all(whole[-2:] == 0.0)
    bb = afresh(sc.node_blackbody, g)
    assert np.array_equal(afresh(sc.node_blackbody, g[perm[:500]]), bb[perm[:500]])
    assert np.all(bb[-2:] == 0.0)


def test_kept_nodes_give_the_numbers_computed_afresh(monkeypatch):
    """Each node's value is computed once per process and kept (`scene._nodes._node_values`):
    readings from nodes all kept, half kept and half new, and after the cache starts again
    past its size (`_KEPT`, here 600 nodes; each set of ratios reads ~330) are the numbers of
    a reading with nothing kept, bit for bit, texture and blackbody; the cache stays sorted,
    within its size, one value per node."""
    from scene import _nodes

    rng = np.random.default_rng(31)
    h = 0.02  # octaves: ~330 nodes at 2^14 an octave
    sets = [np.exp2(rng.uniform(lo, lo + h, 500)) for lo in (0.0, h / 2, 5 * h, 0.0, h / 2)]
    rgb = rng.uniform(0.0, 1.0, (500, 3))

    def afresh(read, *args):
        monkeypatch.setattr(_nodes, "_kept", {})
        return read(*args)

    want = [(afresh(sc.node_colour, g, rgb), afresh(sc.node_blackbody, g)) for g in sets]
    monkeypatch.setattr(_nodes, "_kept", {})
    monkeypatch.setattr(_nodes, "_KEPT", 600)
    for g, (tex, bb) in zip(sets, want, strict=True):
        assert np.array_equal(sc.node_colour(g, rgb), tex)
        assert np.array_equal(sc.node_blackbody(g), bb)
        for keys, vals in _nodes._kept.values():
            assert 0 < keys.size <= 600 and np.all(np.diff(keys) > 0)
            assert vals.shape[0] == keys.size


def _blended_numpy(U, a, b, t, s_t, c=None):
    """`scene._nodes._blended`'s sums in numpy (as the node readings took them before
    2026-12-25): the nodes' matrices applied row by row (`_applied`), then the blend."""
    from scene import _nodes

    if c is None:
        Ua, Ub = U[a], U[b]
    else:
        Ua, Ub = _nodes._applied(U, a, c), _nodes._applied(U, b, c)
    return s_t[:, None] * (Ua + t[:, None] * (Ub - Ua))


def test_the_blend_program_against_numpys_products():
    """The blend of the node readings (`scene._nodes._blended`, one XLA program) against the
    same sums in numpy (`_blended_numpy`), on random nodes, colours and weights. Each is
    within 8 u s_t S of the exact value (u = 2^-53;
    S = sum_j |U[a]_ij c_j| + sum_j |U[b]_ij c_j|): the two dot products of three terms
    3 u of their sums, the blend's subtraction, product and sum with 0 <= t < 1 3 u of S,
    the product by s_t u of S, 7 u S in all; so they differ by at most 16 u s_t S. (They
    do differ: XLA fuses a product and a sum into one multiply-add.) The three-channel
    values (the blackbody's) likewise, with S = |U[a]_i| + |U[b]_i|."""
    from scene import _nodes

    rng = np.random.default_rng(29)
    n, N = 5000, 700
    U = rng.uniform(-1.0, 1.0, (N, 3, 3))
    a = rng.integers(0, N - 1, n)
    b = a + 1
    t = rng.uniform(0.0, 1.0, n)
    s_t = np.exp2(rng.uniform(-20.0, 20.0, n))
    c = rng.uniform(0.0, 1.0, (n, 3))
    u = 2.0**-53
    got, want = _nodes._blended(U, a, b, t, s_t, c), _blended_numpy(U, a, b, t, s_t, c)
    S = np.einsum("nij,nj->ni", np.abs(U[a]), c) + np.einsum("nij,nj->ni", np.abs(U[b]), c)
    assert np.all(np.abs(got - want) <= 16.0 * u * s_t[:, None] * S)
    V = U[:, 0, :]
    got, want = _nodes._blended(V, a, b, t, s_t), _blended_numpy(V, a, b, t, s_t)
    S = np.abs(V[a]) + np.abs(V[b])
    assert np.all(np.abs(got - want) <= 16.0 * u * s_t[:, None] * S)


def test_the_spectral_sums_refuse_to_run_without_x64():
    """Without JAX's 64-bit mode the spectral sums' programs would take float32 inputs (JAX
    truncates them) and miss their documented bounds: the sky's exact colour and the disk's
    node colour refuse, with the rule (a process of its own: the mode is global)."""
    import subprocess
    import sys

    for call in ("scene.exact_colour(np.ones(3), np.ones((3, 3)))",
                 "scene.node_colour(np.ones(3), np.ones((3, 3)))"):  # fmt: skip
        p = subprocess.run(
            [sys.executable, "-c", f"import scene, numpy as np; {call}"],
            capture_output=True,
            text=True,
            env={"JAX_ENABLE_X64": "0", "PATH": "/usr/bin"},
        )
        assert p.returncode != 0 and "spectral sums" in p.stderr and "JAX_ENABLE_X64=1" in p.stderr


def test_node_readings_where_the_luminance_underflows():
    """Below g ~ 2^-8 the white luminance of M(g) underflows to 0 at the nodes (Wien's
    exp(-c2 / (lambda g T)) < 1e-308): there the value itself is read linearly between the two
    nodes, so the reading lies between them (no NaN from log2 0) and is 0 where both are."""
    N = sc.NODES_PER_OCTAVE
    g = np.exp2(np.linspace(-9.5, -7.5, 4001))
    got = sc.node_colour(g, np.ones((g.size, 3)))
    k = np.floor(np.log2(g) * N)
    lo = sc.exact_colour(np.exp2(k / N), np.ones((g.size, 3)))
    hi = sc.exact_colour(np.exp2((k + 1) / N), np.ones((g.size, 3)))
    assert np.all(np.isfinite(got))
    y = sh.spectral_data()["rgb_to_xyz"][1]
    s0 = (lo @ y == 0) | (hi @ y == 0)
    assert s0.sum() > 100 and (~s0).sum() > 100  # both readings are exercised
    assert np.all(got[s0] >= np.minimum(lo, hi)[s0]) and np.all(got[s0] <= np.maximum(lo, hi)[s0])
    assert np.all(got[(lo == 0).all(1) & (hi == 0).all(1)] == 0)
