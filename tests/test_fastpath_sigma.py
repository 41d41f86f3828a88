"""Beyond the thesis: the observer-frame sigma table, the per-pixel analytic variant, the
real-time shader, the thesis's tilt for orbiting observers and the §6.3-6.4 trajectories."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import analytic
import fastpath
import reference
import scene as sc
from fastpath._interp import interpolate, interpolate_columns, node_columns
from fastpath._sigma_table import node_offset
from fastpath._texture import _blend_rows
from scene import Status

F32_EPS = 2.0**-24  # float32 unit roundoff


def _scene(observer, w=96, h=54, r_sphere=50.0, **cam):
    s = sc.default()
    camera = sc.Camera(
        width=w,
        height=h,
        fov_deg=cam.get("fov", 90.0),
        yaw_deg=cam.get("yaw", 20.0),
        pitch_deg=cam.get("pitch", 5.0),
    )
    sky = sc.Sky(r_sphere=r_sphere, texture=s.sky.texture)
    return dataclasses.replace(s, observer=observer, camera=camera, sky=sky)


def _errors(scene_, config):
    ref = reference.render(scene_)
    fp = fastpath.render(scene_, config)
    st_r, st_f = np.asarray(ref.status), np.asarray(fp.status)
    both = (st_r == Status.SPHERE) & (st_f == Status.SPHERE)
    e = sc.angle_between(np.asarray(fp.landing)[both], np.asarray(ref.landing)[both])
    assert np.all(np.isfinite(np.asarray(fp.landing)))
    return e, int(np.sum(st_r != st_f)), int(both.sum())


CASES = {
    "canonic outside": sc.canonic(4.0),
    "fall through r = R exactly": sc.fall(1.0, 4.0),
    "rain at R(1 + 1e-6)": sc.rain(1.0 + 1e-6),
    "rain at R(1 - 1e-6)": sc.rain(1.0 - 1e-6),
    "canonic inside": sc.canonic(0.5),
    "orbit, inclined": sc.orbit(4.0, 0.7, 0.5, 6.0, 1.5),
    "orbit inside the photon sphere": sc.orbit(1.2, 0.3, 1.0, 6.0, 1.5),
}


@pytest.mark.parametrize("name", list(CASES))
def test_sigma_matches_the_reference_everywhere_even_at_the_horizon(name):
    """Status: decided exactly per pixel, so only pixels whose float32 sigma lies within
    rounding (~1e-7) of a threshold can differ: none expected among 5184 pixels spaced ~2e-2
    in sigma; allow 1. Angles: float32 sigma carries ~F32_EPS error, amplified by
    |d dphi/d sigma| <~ 1/|sigma - sigma*| (the log singularity), ~1e3 for pixels a
    thousandth away (99 % of them are further): 6e-5, plus linear interpolation on the graded
    nodes (~1e-6 measured); p99 <= 1e-4 rad. The median pixel sees F32_EPS times O(10):
    <= 1e-5."""
    e, mis, n = _errors(_scene(CASES[name], fov=120.0 if "inside" in name else 90.0), "sigma")
    assert mis <= 1, mis
    if n:
        assert np.quantile(e, 0.99) <= 1e-4
        assert np.median(e) <= 1e-5


def test_thesis_artifact_at_the_horizon_vanishes_with_sigma():
    """The thesis's detour through the canonic observer (§5.2) fails near r = R: a rain
    observer at R(1 + 1e-6) gets errors of order 1 rad there, while sigma stays at float32
    level (the previous test). This is the artefact the issue asks to remove by construction."""
    s = _scene(sc.rain(1.0 + 1e-6))
    e_t, mis_t, _ = _errors(s, "thesis")
    e_s, mis_s, _ = _errors(s, "sigma")
    assert np.median(e_t) > 1e3 * np.median(e_s)
    assert mis_t > 10 * max(mis_s, 1)


def test_exact_variant_agrees_with_the_reference_to_rounding():
    """Same elliptic solution, same momenta, float64: the difference is rounding in the
    momenta (1e-16 relative) amplified by the windings (e^(dphi - 2 pi) <~ 1e4 at the ring
    pixels): 1e-10 rad max (docs/physics.md §7)."""
    e, mis, _ = _errors(_scene(sc.orbit(4.0, 0.7, 0.5, 6.0, 1.5)), "exact")
    assert mis == 0
    assert e.max() <= 1e-9


def _swept_at(sig, r_obs, r_sphere):
    """(z, status, dphi) at coordinates sig from the analytic solution, with z = 1/b^2 =
    u0^2 (1/(1 - sigma^2) - R u0) written out here independently of fastpath (R = 1)."""
    u0 = 1.0 / r_obs
    z = u0 * u0 * (1.0 / (1.0 - sig * sig) - u0)
    b = jnp.asarray(1.0 / np.sqrt(np.maximum(z, 1e-300)))
    st, d = analytic.swept_angle(u0, 1.0 / r_sphere, b, jnp.asarray(sig <= 0), 1.0)
    return z, np.asarray(st), np.asarray(d)


def _interp_case(r_obs, r_sphere, interp):
    tab = fastpath.build_sigma_table(r_obs, r_sphere, 1.0, table_size=512, grading=4)
    n = tab.A.shape[0]
    x = np.linspace(5.5, n - 6.5, 997)  # off-node points, away from the clamped ends
    A = np.asarray(interpolate(tab.A, jnp.asarray(x), interp))
    # Exact values at those points: the node map inverted, then the elliptic solution.
    sig = float(tab.s_star) + np.asarray(node_offset(tab, x))
    z, st, d = _swept_at(sig, r_obs, r_sphere)
    i = np.floor(x).astype(int)
    node_ok = np.asarray(tab.node_status)
    ok = (
        (st == Status.SPHERE)
        & (node_ok[i - 1] == 0)
        & (node_ok[i + 2] == 0)
        & (node_ok[i] == 0)
        & (node_ok[i + 1] == 0)
    )
    # Interpolation error bounds from the table's own differences: linear h^2 max|f2|/8
    # (f2: second derivative), estimated by |second difference|/8 of the neighbouring nodes.
    # Catmull-Rom reproduces quadratics; its error is t(1-t)(1-2t)/6 |third difference|
    # <= 0.016 |third difference|; the largest of the three neighbouring third differences,
    # over 8, is used. A 2x margin covers the variation of the derivative across a cell.
    Av = np.asarray(tab.A)
    d2 = np.abs(Av[i + 1] - 2 * Av[i] + Av[i - 1])
    d2b = np.abs(Av[i + 2] - 2 * Av[i + 1] + Av[i])

    def d3(j):
        return np.abs(Av[j + 2] - 3 * Av[j + 1] + 3 * Av[j] - Av[j - 1])

    j0, j1 = np.maximum(i - 1, 1), np.minimum(i + 1, len(Av) - 3)
    d3m = np.maximum(np.maximum(d3(i), d3(j0)), d3(j1))
    bound = np.maximum(d2, d2b) / 8 if interp == "linear" else d3m / 8
    # The difference estimates hold where the Taylor expansion converges over the stencil:
    # cells where A changes by well under 1 across it (|second difference| < 1e-2). The few
    # cells nearest sigma* (within ~(5 dw)^4 of it), where dphi winds once per cell, are
    # unresolved by any table; the render tests cover the pixels that fall there.
    ok &= (np.maximum(d2, d2b) < 1e-2) & (z > 0)
    err = np.abs(A - np.cos(d))
    return err[ok], 2 * bound[ok] + 1e-13


@pytest.mark.parametrize("interp", ["linear", "cubic"])
@pytest.mark.parametrize(
    "r_obs, r_sphere", [(4.0, 50.0), (1.2, 50.0), (0.5, 50.0), (8.0, 3.0), (400.0, 1e4)]
)
def test_sigma_table_interpolation_within_the_derived_bound(interp, r_obs, r_sphere):
    """(400 R: the split node map of far observers.)"""
    err, bound = _interp_case(r_obs, r_sphere, interp)
    assert err.size > 100
    assert np.all(err <= bound), (err / bound).max()


@pytest.mark.parametrize("r_obs", [4.0, 0.5, 400.0, 1e6])
def test_node_map_round_trip(r_obs):
    """offset_coordinate inverts node_offset (float64), with and without the far split
    (r_obs > ~260 R). Rounding of s (relative 1e-16) moves x by 1e-16 |s dx/ds|. Near map:
    |s dx/ds| = (N/p)/(|w| inv_dw^-1) <= N^2 ~ 4e6 (|w| >= one spacing). Far map, graded
    toward the junction s = -c: v = ((|s| - c)/(|s_lo| - c))^(1/4), |s dx/ds| = n_far v
    |s| / (4 (|s| - c)); at node k = 2 from the junction v = 2/n_far and |s| - c =
    (2/n_far)^4 (|s_lo| - c), so for c up to 1 and |s_lo| = 2 it is 0.5 * 4.3e9 = 2.1e9:
    x within 2e-7 (measured 6e-8 at 400 R, where c = 0.42); asserted 5e-7."""
    from fastpath._sigma_table import offset_coordinate, split_scale

    tab = fastpath.build_sigma_table(r_obs, np.inf, 1.0, table_size=2048)
    assert (tab.n_far > 0) == (split_scale(r_obs, 1.0) is not None) == (r_obs > 260)
    x = np.arange(2048.0)
    if tab.n_far:
        x = x[np.abs(x - tab.n_far) >= 2]
    back = np.asarray(offset_coordinate(node_offset(tab, x), tab))
    np.testing.assert_allclose(back, x, rtol=0, atol=5e-7)


def _leaves_equal(a, b):
    """Every leaf of two pytrees equal bit for bit (NaN where NaN), shapes and dtypes too."""
    la, lb = jax.tree.leaves(a), jax.tree.leaves(b)
    assert len(la) == len(lb)
    for x, y in zip(la, lb, strict=True):
        x, y = np.asarray(x), np.asarray(y)
        assert x.shape == y.shape and x.dtype == y.dtype
        assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f")


@pytest.mark.parametrize("r_obs,r_sphere", [(0.5, 30.0), (10.0, 1e3), (1e4, np.inf)])
def test_a_tables_nodes_do_not_depend_on_the_batch_they_are_computed_in(r_obs, r_sphere):
    """The per-node program runs at the node count's bucket (`node_bucket`: 64 nodes run at
    512, the rest repeating the last node); at exactly 64 nodes (another compiled program)
    the table is the same bit for bit (numbers of one run on one machine: each node's
    arithmetic is its own whatever the batch). Inside the horizon, outside the photon sphere,
    and with the far split (1e4 R)."""
    from fastpath._sigma_table import _build, node_bucket, split_scale

    n = 64
    n_far = n // 4 if split_scale(r_obs, 1.0) is not None else 0
    assert node_bucket(n) == 512 and (n_far > 0) == (r_obs > 260)
    args = tuple(np.asarray(v, np.float64) for v in (r_obs, r_sphere, 1.0))
    _leaves_equal(_build(*args, n, 4, n_far), _build(*args, n, 4, n_far, bucket=n))


def _far_errors(n_far):
    """dphi of the 1e6 R table (2048 nodes, float64, linear) against the elliptic solution
    on inward rays with omega = t omega*, t in [1.1, 64] (a field of 8 shadow radii), and
    the derived bound; n_far = 0 forces the map without the split."""
    from fastpath._sigma_table import _build, offset_coordinate

    r_obs, u0 = 1e6, 1e-6
    f = jnp.asarray
    tab = _build(f(r_obs), f(np.inf), f(1.0), 2048, 4, n_far)
    om = np.linspace(1.1, 64.0, 2000) * float(tab.om_c)
    sig = np.sqrt(1.0 - om)
    s = fastpath._sigma_table.sigma_offset(f(sig), f(om), tab.s_star, tab.om_c)
    dphi = np.asarray(interpolate(tab.dphi, offset_coordinate(s, tab), "linear"))
    b = 1.0 / np.sqrt(u0 * u0 * (1.0 / om - u0))
    st, want = analytic.swept_angle(u0, 0.0, f(b), f(False), 1.0)
    assert np.all(np.asarray(st) == Status.SPHERE)
    # Near the critical ray dphi = -ln|s| + C + O(s): in the near map's w = (|s|/c)^(1/4)
    # that is -4 ln|w| + C', second derivative 4/w^2, so linear interpolation errs by at
    # most dw^2/8 * 4/w^2 = dw^2/(2 w^2); a factor 2 covers the O(s) terms up to t = 64.
    c = float(tab.c) if n_far else 1.0
    w = (np.abs(np.asarray(s)) / c) ** 0.25
    return np.abs(dphi - np.asarray(want)), (1.0 / float(tab.inv_dw)) ** 2 / w**2


def test_far_observer_resolves_the_shadow():
    """At 1e6 R the field around the shadow spans |s| <~ 32 omega*: the split map puts ~450
    of 2048 nodes there, the unsplit one 9 (docs/physics.md §9); measured here: median
    dphi error 1.1e-6 rad against 2.7e-3 unsplit, max 9.4e-5 against 0.40."""
    err, bound = _far_errors(512)
    assert np.all(err <= bound), (err / bound).max()
    err0, _ = _far_errors(0)
    assert np.median(err) < 1e-3 * np.median(err0)


@pytest.mark.parametrize(
    "r_obs, r_sphere", [(4.0, 50.0), (1.3, 50.0), (0.4, 50.0), (8.0, 3.0), (2.0, 1.2)]
)
def test_sigma_status_equals_the_analytic_capture_criterion(r_obs, r_sphere):
    """Per-pixel status from sigma^2 thresholds against swept_angle's case analysis with b."""
    sig = np.linspace(-0.999, 0.999, 4001)
    if r_obs < 1.0:  # inside, |sigma| >= sqrt(1 - r/R): z = 1/b^2 >= 0 for real photons
        sig = sig[np.abs(sig) > np.sqrt(1.0 - r_obs) + 1e-9]
    tab = fastpath.build_sigma_table(r_obs, r_sphere, 1.0, table_size=64)
    e_pos = jnp.ones(sig.shape, bool)
    ours = np.asarray(fastpath.sigma_status(jnp.asarray(sig), e_pos, tab))
    _, theirs, _ = _swept_at(sig, r_obs, r_sphere)
    if r_obs < 1.0:
        ours_neg = np.asarray(fastpath.sigma_status(jnp.asarray(sig), ~e_pos, tab))
        assert np.all(ours_neg == Status.OTHER_UNIVERSE)
    assert np.array_equal(ours, theirs), np.flatnonzero(ours != theirs)[:5]


def test_atan2_poly_error_bound():
    """Fit error 8.7e-8 (float64); float32 evaluation rounds the result near pi, whose ulp
    is 2.4e-7, plus a few ulp of t: bound 5e-7 rad, 2e-4 texel of a 2048-wide texture."""
    t = np.linspace(-np.pi, np.pi, 20001)
    for rad in (1e-3, 1.0, 1e3):
        x, y = (rad * np.cos(t)).astype(np.float32), (rad * np.sin(t)).astype(np.float32)
        ours = np.asarray(fastpath.atan2_poly(jnp.asarray(y), jnp.asarray(x)))
        d = np.angle(np.exp(1j * (ours - np.arctan2(y.astype(float), x.astype(float)))))
        assert np.abs(d).max() <= 5e-7


def test_srgb_encoding_is_colour_sciences():
    colour = pytest.importorskip("colour")  # dev extra; fastpath itself runs without it
    v = np.linspace(0.0, 1.0, 1001)
    assert np.allclose(
        fastpath.srgb_encode(v), colour.cctf_encoding(v, function="sRGB"), atol=1e-12
    )


@pytest.mark.parametrize(
    "config", ["sigma", "sigma-cubic", "sigma-f64", "thesis", "thesis-f16", "thesis-f64"]
)
def test_frame_equals_the_render_it_displays(config):
    """frame() on a smooth LDR texture against render()'s linear colour encoded to sRGB8.
    Budget per channel, in 8-bit levels: texel quantisation 0.5, output rounding 0.5, the
    8-bit bilinear weights 1/256 of a neighbour difference (<= 2 levels on this texture: <0.01),
    filtering in sRGB rather than linear space (second order in the texel difference, < 0.1),
    landing-point differences (1e-5 rad ~ 0.003 texel): 1.2 levels; asserted <= 2."""
    colour = pytest.importorskip("colour")
    th, tw = 256, 512
    lon = (np.arange(tw) + 0.5) / tw * 2 * np.pi
    lat = (np.arange(th) + 0.5) / th * np.pi
    tex = np.stack(
        [
            0.5 + 0.4 * np.sin(lon)[None, :] * np.sin(lat)[:, None],
            0.5 + 0.4 * np.cos(lat)[:, None] * np.ones((1, tw)),
            0.5 + 0.4 * np.cos(lon)[None, :] * np.sin(lat)[:, None],
        ],
        axis=-1,
    ).astype(np.float32)
    s = _scene(sc.fall(2.0, 6.0), w=80, h=45)
    s = dataclasses.replace(s, sky=sc.Sky(r_sphere=50.0, texture=tex))
    fb = fastpath.rgba8(fastpath.display(s, config))
    ref = fastpath.render(s, config)
    want = np.round(
        colour.cctf_encoding(np.clip(np.asarray(ref.colour), 0, 1), function="sRGB") * 255
    )
    ok = np.asarray(ref.status) == Status.SPHERE
    assert ok.sum() > 1000
    assert np.abs(fb[..., :3].astype(float) - want)[ok].max() <= 2
    assert np.all(fb[~ok][:, :3] == 0) and np.all(fb[..., 3] == 255)


@pytest.mark.parametrize("interp", ["linear", "cubic"])
@pytest.mark.parametrize("dtype", [jnp.float32, jnp.float64])
def test_interpolation_columns_equal_interpolate_bit_for_bit(interp, dtype):
    """The shader's precomputed per-interval columns do the same operations in the same
    dtype as `interpolate`, so the results must be identical (no tolerance), over the whole
    node range including both clamped ends and exact nodes."""
    tab = fastpath.make_table(4.0, 50.0, 1.0, fastpath.FastConfig(table="sigma"))
    n = tab.A.shape[0]
    x = np.concatenate([np.linspace(0.0, n - 1.0, 10007), np.arange(n, dtype=float)])
    x = jnp.asarray(x, dtype)
    for values in (tab.A, tab.Q, tab.dphi):
        want = np.asarray(interpolate(values, x, interp))
        got = np.asarray(interpolate_columns(node_columns(values, interp, dtype), x, interp))
        assert got.dtype == want.dtype and np.array_equal(got, want)


def test_integer_blend_equals_the_float_bilinear_form_exactly():
    """`_blend_rows` (integers) against the float form it replaced, c00 + (c01 - c00) tx/256
    per row, then between rows, + 1/2, truncated, evaluated here in float64, for all 257 x 257
    weight pairs on random texels. Every intermediate of that form has at most 8 + 16 bits
    (denominator 2^16, value < 256), so it is exact in float64 and float32 alike and the bytes
    must agree exactly."""
    rng = np.random.default_rng(7)
    tx, ty = (a.ravel() for a in np.meshgrid(np.arange(257), np.arange(257)))
    n = tx.size
    c = rng.integers(0, 256, size=(4, 3, n)).astype(np.uint64)  # c00, c01, c10, c11; RGB
    c[:, :, :3] = [[[0], [0], [0]], [[255], [255], [255]], [[255], [0], [128]], [[0], [255], [1]]]
    word = lambda a: a[0] | (a[1] << np.uint64(8)) | (a[2] << np.uint64(16))
    pa = word(c[0]) | (word(c[1]) << np.uint64(32))
    pb = word(c[2]) | (word(c[3]) << np.uint64(32))
    on = rng.integers(0, 2, n)
    w = (tx | (ty << 9) | (on << 18)).astype(np.int32)
    got = fastpath.rgba8(_blend_rows(jnp.asarray(pa), jnp.asarray(pb), jnp.asarray(w)))
    f = c.astype(np.float64)
    top = f[0] + (f[1] - f[0]) * (tx / 256.0)
    bot = f[2] + (f[3] - f[2]) * (tx / 256.0)
    want = np.floor(top + (bot - top) * (ty / 256.0) + 0.5).T
    want = np.where(on[:, None] == 1, want, 0.0)
    assert np.array_equal(got[:, :3], want.astype(np.uint8))
    assert np.all(got[:, 3] == 255)


def test_frame_is_only_for_table_configs_and_configs_validate():
    s = _scene(sc.canonic(4.0), w=8, h=4)
    with pytest.raises(ValueError, match="real-time shader of table configurations"):
        fastpath.display(s, "exact")
    # The thesis's frame refuses what its render refuses (the canonic observer at r = R).
    with pytest.raises(ValueError, match="undefined at r = R"):
        fastpath.display(_scene(sc.rain(1.0), w=8, h=4), "thesis")
    with pytest.raises(ValueError, match="interp must be"):
        fastpath.FastConfig(table="sigma", interp="quintic")
    with pytest.raises(ValueError, match="grading must be"):
        fastpath.FastConfig(table="sigma", grading=3)
    with pytest.raises(ValueError, match="applies to sigma tables"):
        fastpath.FastConfig(interp="cubic")
    with pytest.raises(ValueError, match="tilt must be"):
        fastpath.FastConfig(tilt="none")


def test_thesis_tilt_is_measurable_and_vanishes_for_equatorial_orbits():
    """gamma = zeta cos(phi) against sin(gamma) = sin(zeta) cos(phi): equal at zeta = 0, and
    off by zeta - asin(sin zeta) ~ zeta^3/6 at the node, 0.021 rad at zeta = 0.5; the exact
    tilt gives the sigma-level agreement with the reference of the radial observers
    (median <= 1e-5, the thesis table's RK4 node error), the thesis's is visibly off."""
    eq = _scene(sc.orbit(4.0, 0.7, 0.0, 6.0, 1.5))
    a = fastpath.render(eq, "thesis").landing
    b = fastpath.render(eq, "thesis-tilt-exact").landing
    assert np.array_equal(np.asarray(a), np.asarray(b))
    inc = _scene(sc.orbit(4.0, 0.7, 0.5, 6.0, 1.5))
    e_t, _, _ = _errors(inc, "thesis")
    e_x, _, _ = _errors(inc, "thesis-tilt-exact")
    assert np.median(e_x) <= 1e-5
    assert np.median(e_t) > 30 * np.median(e_x)


def test_orbit_rk4_converges_at_second_order_to_the_exact_worldline():
    """The Euler/trapezoid time step is second order in dtau (trapezoid), RK4 in phi being
    higher: halving dtau divides the r error by ~4 (3-5 accepted). Cases: a bound orbit from
    periapsis (L = 3 at r = 8) and a plunge from apoapsis (L = 1.5 from r = 6, radial
    acceleration -0.006 there), stopped at tau = 15 before the crunch."""
    for r0, L, T in ((8.0, 3.0, 150.0), (6.0, 1.5, 15.0)):
        errs = []
        for dtau in (0.1, 0.05):
            r, ph, vr = fastpath.orbit_rk4(r0, L, dtau, int(T / dtau))
            tau = dtau * np.arange(len(r))
            re, pe, _ = reference.orbit_exact(r0, L, tau)
            errs.append(np.abs(r - re).max())
        assert 3 < errs[0] / errs[1] < 5, errs
    o = fastpath.orbit_observer(r[5], ph[5], vr[5], 1.5, 0.4)
    u = np.asarray(o.u)
    hr = 1 - 1 / float(o.r)
    norm = -hr * u[0] ** 2 + 2 * u[0] * u[1] + u[2] ** 2 + u[3] ** 2
    assert norm == pytest.approx(-1.0, abs=1e-12)
    fastpath.render(_scene(o, w=16, h=9), "sigma")  # both renderers accept it
    reference.render(_scene(o, w=16, h=9))


def test_controlled_fall_is_canonic_above_the_start_and_continuous_there():
    obs = fastpath.controlled_fall([12.0, 10.0, 9.999999, 1.0, 0.5], 10.0)
    assert [o.kind for o in obs] == ["canonic", "canonic", "fall", "fall", "fall"]
    # At r_start both observers are at rest: their 4-velocities agree to O(sqrt(dr)).
    assert np.allclose(np.asarray(obs[1].u), np.asarray(obs[2].u), atol=1e-3)


@pytest.mark.parametrize("config", ["sigma", "exact"])
@pytest.mark.parametrize(
    "observer, r_obs, r_start", [("canonic", 4.0, None), ("fall", 1.0, 4.0), ("rain", 0.5, None)]
)
def test_deflection_api_for_sigma_and_exact_configs(config, observer, r_obs, r_start):
    """Same per-ray contract as the reference. Statuses: exact thresholds in both, so equal
    away from rounding (none of these 60 angles sits within 1e-7 of an edge). dphi: float32
    sigma rounding (6e-8) times |d dphi/d sigma| plus the graded table's interpolation
    error, both growing like e^dphi toward the critical ray (measured up to 8e-4 rad at
    dphi ~ 5 for sigma): the median ray is asserted at 1e-5 for sigma; exact is float64
    rounding, <= 1e-10 for every ray."""
    alpha = np.linspace(0.05, 3.05, 60)
    st_f, d_f = fastpath.deflection(
        alpha, r_obs, 50.0, config=config, observer=observer, r_start=r_start
    )
    st_r, d_r = reference.deflection(alpha, r_obs, 50.0, observer=observer, r_start=r_start)
    assert np.array_equal(st_f, st_r)
    ok = st_r == Status.SPHERE
    assert ok.sum() >= 10
    err = np.abs(d_f - d_r)[ok]
    if config == "exact":
        assert err.max() <= 1e-10
    else:  # the median ray: float32 sigma rounding times O(10), as in the render tests
        assert np.median(err) <= 1e-5, err
