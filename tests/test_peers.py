"""The peers (issue 18): Bruneton 2020's method as written anew in peers/bruneton.py, and the
weak-field example, through the public interface only."""

import dataclasses
import math
import os

import jax.numpy as jnp
import numpy as np
import pytest

import benchmarks
import reference
import scene as sc
from benchmarks import renderers
from peers import bruneton as B
from peers import bruneton_disc as BD
from scene import Status


@pytest.fixture(autouse=True, scope="module")
def _table_cache(tmp_path_factory):
    """Tables are cached on disk (`bruneton.cache_dir`): here in a temporary folder, not in
    the user's ~/.cache."""
    old = os.environ.get("BH_VALIDATION_CACHE")
    os.environ["BH_VALIDATION_CACHE"] = str(tmp_path_factory.mktemp("cache"))
    yield
    if old is None:
        os.environ.pop("BH_VALIDATION_CACHE")
    else:
        os.environ["BH_VALIDATION_CACHE"] = old


# Small tables for the tests (the paper's 512 x 512 at dphi = 1e-5 took 33 s to build here):
SMALL = B.BrunetonConfig(width=128, height=128, dphi=1e-4)


@pytest.mark.parametrize("w, dphi", [(16, 1e-3), (48, 1e-4)])
def test_fast_precompute_is_the_papers_step_by_step_one(w, dphi):
    """`_precompute` (events only where a texel is crossed) against `_precompute_plain` (the
    paper's code, every step): the same table bit for bit."""
    a, ua = B._precompute_plain(jnp.float64(dphi), w, w, int(60 / dphi))
    b, ub = B._precompute(jnp.float64(dphi), w, w, int(60 / dphi))
    assert int(ua) == int(ub) == 0
    np.testing.assert_array_equal(np.asarray(a), np.asarray(b))


def test_texel_mappings_invert():
    e2 = np.concatenate([np.geomspace(1e-6, 0.999, 40) * B.MU, np.geomspace(1.001, 1e4, 40) * B.MU])
    t = B.tex_u_of(jnp.asarray(e2))
    # e^2 -> t -> e^2 loses ~ eps / (dt/de^2), largest near mu (log) and at the ends: 1e-9 rel
    np.testing.assert_allclose(np.asarray(B.e2_of_tex_u(t)), e2, rtol=1e-9)
    v = np.linspace(0.0, 1.0, 33)
    for e in e2[::7]:
        u = B.u_of_tex_v(jnp.float64(e), jnp.asarray(v))
        # u -> v is a square root away from 2/3 and u_a: v to ~1e-8 at worst (sqrt of eps)
        np.testing.assert_allclose(np.asarray(B.tex_v_of(jnp.float64(e), u)), v, atol=1e-7)


def test_the_table_starts_at_zero_and_diverges_at_the_critical_impact():
    tab = B.deflection_table(SMALL.width, SMALL.height, SMALL.dphi)
    assert np.all(tab[:, 0] == 0.0)  # a ray at infinity has swept nothing
    assert np.all(np.isfinite(tab))
    # at the last texel (the apsis, or the horizon for a captured ray) the deflection grows
    # monotonically toward the critical rows at both edges, from the middle (e -> 0, e -> inf)
    end = tab[:, -1].astype(np.float64)
    mid = SMALL.width // 2  # tex_u = 64/127: e^2 = 1291 mu, a nearly radial fall
    assert np.all(np.diff(end[: mid + 1]) < 0) and np.all(np.diff(end[mid:]) > 0)
    # the middle row's fall, in closed form: phi = b + b^3/24 + O(b^5) swept from u = 0 to 1,
    # less atan2(1, 1/b) = b - b^3/3 + O(b^5): D = 3 b^3 / 8 to O(b^5)
    b = 1.0 / math.sqrt(float(B.e2_of_tex_u(jnp.float64(mid / (SMALL.width - 1)))))
    assert abs(end[mid] - 3.0 * b**3 / 8.0) <= b**5
    # row 0 (e^2/mu = 1 - e^-12.5), against the strong-deflection limit (Bozza 2002): half
    # the deflection, (-log(b/b_c - 1) + log(216 (7 - 4 sqrt 3)) - pi) / 2, to O(b/b_c - 1)
    # = 2e-6; the Euler precompute is first order in dphi, so twice its change when dphi
    # halves bounds its own error (row 0 is tex_u = 0 at any width: 4 rows suffice)
    x = math.sqrt(B.MU / float(B.e2_of_tex_u(jnp.float64(0.0)))) - 1.0
    sdl = 0.5 * (-math.log(x) + math.log(216.0 * (7.0 - 4.0 * math.sqrt(3.0))) - math.pi)
    half = B.deflection_table(4, SMALL.height, SMALL.dphi / 2)[0, -1]
    # (+ 1e-5: the limit's own 2e-6 and the float32 texel's 5e-7)
    assert abs(end[0] - sdl) <= 2.0 * abs(end[0] - half) + 1e-5


def test_bruneton_declines_what_the_paper_does_not_render():
    r = renderers.load("bruneton2020")
    assert r.name == "bruneton2020" and r.config.width == 512  # the paper's table, registered
    inside = benchmarks.catalogue("horizon-in-1e-2", size=(8, 4)).frames[0]
    finite = benchmarks.catalogue("typical", size=(8, 4)).frames[0]
    far = benchmarks.catalogue("far-1e4", size=(8, 4)).frames[0]
    assert "outside the horizon" in r.supports(inside)
    assert "at infinity" in r.supports(finite)
    assert r.supports(far) is True
    with pytest.raises(ValueError, match="sky at infinity"):
        r.deflection(1.0, 4.0, 50.0)


def _errors(cfg, radii, seed=5, r_sphere=math.inf):
    """max |dphi - reference| per (observer, r) over 400 random rays far from the shadow's
    edge (|b - b_c| > 0.05 R), statuses compared on the same rays."""
    rng = np.random.default_rng(seed)
    out = {}
    for kind, r_start in (("canonic", None), ("rain", None), ("fall", 2e3)):
        for r in radii:
            a = rng.uniform(0.0, math.pi, 400)
            st_r, d_r = reference.deflection(a, r, r_sphere, observer=kind, r_start=r_start)
            st, d = B.Bruneton(cfg).deflection(a, r, r_sphere, observer=kind, r_start=r_start)
            far = _far_from_edge(a, r, kind, r_start)
            assert np.array_equal(st[far], st_r[far]), (kind, r)
            ok = far & (st_r == Status.SPHERE)
            out[(kind, r)] = float(np.abs(d[ok] - d_r[ok]).max())
    return out


def test_bruneton_against_the_reference_with_a_small_table():
    """Away from the shadow's edge the method's error is the table's: bilinear interpolation
    (error ~ h^2) and Euler's first-order error. The paper's 512 x 512 table at dphi = 1e-5
    gives <= 1.2e-4 rad at r = 2-20 R with exact weights and <= 2.9e-4 with 8-bit ones
    (test_bruneton_with_the_papers_table); 128 texels, 16 x the h^2 term: < 2e-3."""
    for bits in (0, 8):
        cfg = B.BrunetonConfig(width=128, height=128, dphi=1e-4, weight_bits=bits)
        worst = _errors(cfg, (2.0, 4.0, 20.0))
        assert max(worst.values()) < 2e-3, (bits, worst)


def test_the_sphere_extension_keeps_the_papers_accuracy_and_its_answers_at_infinity():
    """bruneton2020-sphere subtracts phi(u_s), one more lookup of the same table: the same
    error budget as at infinity (the h^2 term of two lookups, < 2e-3 at 128 texels), and at
    r_sphere = inf the paper's answers bit for bit."""
    cfg = B.BrunetonConfig(width=128, height=128, dphi=1e-4, sky="sphere")
    worst = _errors(cfg, (2.0, 4.0, 20.0), r_sphere=60.0)
    assert max(worst.values()) < 2e-3, worst
    a = np.linspace(0.01, 3.13, 50)
    paper = B.Bruneton(dataclasses.replace(cfg, sky="infinity")).deflection(a, 4.0, math.inf)
    ext = B.Bruneton(cfg).deflection(a, 4.0, math.inf)
    for p, e in zip(paper, ext, strict=True):
        np.testing.assert_array_equal(p, e)
    assert "outside the observer" in B.sphere.supports(
        benchmarks.catalogue("sphere-inside", size=(8, 4)).frames[0]
    )
    assert B.sphere.supports(benchmarks.catalogue("typical", size=(8, 4)).frames[0]) is True


@pytest.mark.slow
def test_bruneton_with_the_papers_table():
    """The paper's table (33 s to build here, then cached): within the 'shader' tier, 1e-3 rad, at
    r = 2-20 R; and its known limit: the mapping puts e -> 0 (b -> inf) and e -> inf beside
    each other at tex_u = 1/2, so rays with b beyond the last e^2 < mu row (b ~ 370 R at 512
    rows) are interpolated with a captured row and lose up to half their deflection, ~1/b:
    1.3e-3 rad at r = 1000 R."""
    worst = _errors(B.BrunetonConfig(), (2.0, 4.0, 20.0))
    assert max(worst.values()) < 1e-3, worst
    far = _errors(B.BrunetonConfig(), (1e3,))
    assert 5e-4 < max(far.values()) < 2e-3, far


def _far_from_edge(alpha, r, kind, r_start):
    """Rays whose impact parameter is more than 0.05 R from b_c (a radial observer)."""
    h = 1 - 1 / r
    if kind == "canonic":
        E_o, u_r = math.sqrt(h), 0.0
    elif kind == "rain":
        E_o, u_r = 1.0, -math.sqrt(1 / r)
    else:
        E_o, u_r = math.sqrt(1 - 1 / r_start), -math.sqrt(max(1 / r - 1 / r_start, 0.0))
    b = r * np.sin(alpha) / np.abs(E_o + u_r * np.cos(alpha))
    return np.abs(b - 1.5 * math.sqrt(3)) > 0.05


def test_bruneton_renders_through_the_harness():
    """Its frames score through the interface: the render's landings agree with its own
    deflection (the same method per pixel), and with the reference to the table's accuracy."""
    rend = B.Bruneton(SMALL)
    for name in ("far-1e4", "asymptotic"):
        s = benchmarks.catalogue(name, size=(24, 14)).frames[0]
        got = renderers.check_result(s, rend.render(s))
        ref = reference.render(s)
        summary = benchmarks.compare(ref, got, scene=s)
        assert summary["error_rad"]["interior"]["median"] < 1e-3, summary["error_rad"]


# ---- the disc (issue 33): the table U, TraceRay's crossings, functions_test.cc's rays ----

MU = 4.0 / 27.0


def _orbit(u0, ud0, phi_max, events=None):
    """The orbit u'' = 3u^2/2 - u (horizon radius 1) from (u0, ud0) at phi = 0, by scipy at
    rtol 1e-12 (the truth the code's Euler reference approximates), stopped at the horizon
    (u = 1) and at u = 0 (escape)."""
    from scipy.integrate import solve_ivp

    def horizon(phi, y):
        return y[0] - 1.0

    def escape(phi, y):
        return y[0] if phi > 0 else 1.0

    horizon.terminal = escape.terminal = True
    return solve_ivp(lambda p, y: [y[1], 1.5 * y[0] ** 2 - y[0]], (0.0, phi_max), [u0, ud0],
                     rtol=1e-12, atol=1e-14, dense_output=True,
                     events=[horizon, escape, *(events or [])])  # fmt: skip


def test_the_inverse_radius_table_is_the_orbit_at_its_texels():
    """U(e, phi) (ComputeRayInverseRadiusTexture at 32 x 16, dphi = 1e-4) against the orbit
    from infinity (u = 0, u' = e) at each texel's e^2 = (1/tex_u - 1)/6 and phi = v phi_ub(e):
    within 5e-4. The code's Euler steps (u' first, then u: symplectic Euler) have a global
    error ~ (dphi / 2) |u'| <= 5e-5 |u'|, and |u'| <= e stays below 10 on these rows (tex_u >=
    1/31 (rows 1..): e^2 <= 5; row 0 is clamped to tex_u = 0.001, e^2 = 166.5, and is checked
    apart at 5e-3); the texels' linear resampling between steps dphi apart adds
    (dphi^2 / 8) |u''|, below 1e-8."""
    W, H = 32, 16
    tab = BD.inverse_radius_table(W, H, 1e-4)
    assert tab.shape == (W, H) and np.all(tab[:, 0] == 0.0)
    for i in range(W):
        tu = min(max(i / (W - 1), 0.001), 0.999)
        e2 = (1.0 / tu - 1.0) / 6.0
        ub = (1.0 + e2) / (1.0 / 3.0 + 2.0 * e2 * math.sqrt(e2))
        sol = _orbit(0.0, math.sqrt(e2), ub * 1.0001)
        want = sol.sol(np.arange(H) / (H - 1) * ub)[0]
        assert np.abs(tab[i] - want).max() <= (5e-3 if i == 0 else 5e-4), i


def _disc_reference(p_r, delta, alpha, u_ic, u_oc):
    """functions_test.cc's RayDiscIntersectionsReference, exactly instead of by Euler steps:
    the ray from u = 1/p_r with du/dphi = -u cot(delta), its first two crossings of the disc
    line (the swept angle phi where sin(alpha - phi) = 0, i.e. phi = alpha + k pi) with
    u_oc <= u <= u_ic: [(u, phi), ...] (fewer where the ray ends first)."""
    u0 = 1.0 / p_r
    ud0 = -u0 / math.tan(delta)
    out = []
    for k in range(12):
        phi = alpha + k * math.pi
        sol = _orbit(u0, ud0, phi)
        if sol.status == 1 or sol.t[-1] < phi:  # ended before phi (a terminal event)
            break
        u = float(sol.y[0, -1])
        if u_oc <= u <= u_ic:
            out.append((u, phi))
        if len(out) == 2:
            break
    return out


def _get_delta(p_r, e2):
    u = 1.0 / p_r
    return math.pi - math.atan(u / math.sqrt(e2 - u * u * (1.0 - u)))


# functions_test.cc's TestTraceRayIntersections rays (p_r, delta, alpha), its l. 452-470
PI = math.pi
DISC_RAYS = [
    (4.0, 3 * PI / 4, 3 * PI / 4),  # escapes (initial direction inward)
    (20.0, _get_delta(20.0, MU - 1e-4), 3 * PI / 4),
    (20.0, _get_delta(20.0, MU - 1e-4), 0.01),
    (20.0, _get_delta(20.0, MU - 1e-4), PI / 4),
    (20.0, _get_delta(20.0, MU - 0.05), PI / 4),
    (4.0, 7 * PI / 16, PI / 4),  # escapes (initial direction outward)
    (4.0, 13 * PI / 16, PI / 8),  # falls in (inward)
    (1.1, PI - _get_delta(1.1, MU + 0.05), 3 * PI / 4),  # falls in (outward)
    (1.1, 1.26, PI / 4),
    (4.0, _get_delta(4.0, MU - 1e-3), PI / 3),  # other cases
    (4.0, PI / 4, PI / 3),
    (4.0, 3 * PI / 4, PI / 3),
    (4.0, 3 * PI / 4, 2 * PI / 3),
]


@pytest.mark.slow  # the paper's 512 x 512 deflection table: 33 s to build here
def test_trace_ray_reproduces_functions_test_disc_intersections():
    """functions_test.cc's TestTraceRayIntersections: the 13 rays through TraceRay's port
    (`bruneton_disc.trace_disc`) with the code's tables (D 512 x 512, U 64 x 32, dphi = 1e-5; the
    test's double precision and exact bilinear weights), u_ic = 0.5, u_oc = 0: each slot's u
    and its angle phi within the file's 1e-3 (ExpectNear, absolute) of the exact crossings
    (`_disc_reference`), read as the file reads them (a slot off the disc is no crossing; a
    slot 1 alone is the first). The file's own reference, Euler at dphi = 1e-5, printed
    (u0, phi0; u1, phi1) = (0.397462, 2.3562), -, (0.053818, 0.01001; 0.382783, 9.43478),
    (0.316657, 0.7854; 0.148039, 10.21018), (0.262638, 0.7854; 0.143472, 3.927), (0.164718,
    0.7854), (0.384352, 0.3927), (0.259949, 2.3562), (0.157033, 3.927), (0.493459, 1.0472;
    0.153435, 7.33039), -, (0.422185, 1.0472), (0.423215, 2.0944) when run (2026-12-24)."""
    tex_d = jnp.asarray(B.deflection_table(512, 512, 1e-5), jnp.float64)
    tex_u = jnp.asarray(BD.inverse_radius_table(64, 32, 1e-5), jnp.float64)
    p = jnp.asarray([r[0] for r in DISC_RAYS])
    got = BD.trace_disc(tex_d, tex_u, 1.0 / p, jnp.asarray([r[1] for r in DISC_RAYS]),
                       jnp.asarray([r[2] for r in DISC_RAYS]), 0.5, 0.0, 0)  # fmt: skip
    u0, phi0, a0, u1, phi1, a1 = (np.asarray(v) for v in got)
    for i, ray in enumerate(DISC_RAYS):
        slots = [(u0[i], phi0[i]) if a0[i] > 0 else None, (u1[i], phi1[i]) if a1[i] > 0 else None]
        found = [s for s in slots if s is not None]
        want = _disc_reference(*ray, 0.5, 0.0)
        assert len(found) == len(want), (i + 1, found, want)
        for (u, phi), (wu, wphi) in zip(found, want, strict=True):
            assert abs(u - wu) <= 1e-3 and abs(phi - wphi) <= 1e-3, (i + 1, u, wu, phi, wphi)


def test_brunetons_disc_against_the_reference_and_what_it_declines():
    """Its disc's crossings per pixel (a static camera at 10 R, 60 deg from the pole, the
    paper's demo disc 3-12 R, max_order 1: its two slots) against the reference's: on the disc
    |dr|/r <= 1e-2 each and <= 2e-3 at the median. U's linear reading in phi at its texel
    spacing phi_ub / 31 <= 0.1 rad errs by <= (h^2 / 8) |u''| <= 1.25e-3 x 1/3 = 4e-4 in u,
    and as much again across its rows in e; at u >= 1/12 (r <= 12) that is <= 1e-2 of r
    (measured 2026-12-24: median 6.9e-4, max 1.7e-3; the D table's size moves neither). g
    per crossing within |d ln g / d ln r| (<= 16, as for the sigma family) times that, plus
    float32's 1e-5. Crossings one finds and the other does not: under 2 % of the direct
    image's (the code's side test's 1e-3 slack, rays ending at a crossing; 6 measured). It
    declines a third crossing, a camera in the disc's plane and views from inside the horizon,
    with the reasons."""
    s = sc.from_dict({"observer": {"kind": "canonic", "r": 10.0, "theta_deg": 30.0},
                      "sky": {"r_sphere": 2000.0, "texture_width": 64},
                      "camera": {"width": 48, "height": 27, "fov_deg": 70.0},
                      "disk": {"r_inner": 3.0, "r_outer": 12.0, "max_order": 1}},
                     name="disc")  # fmt: skip
    rend = B.BrunetonSphere(dataclasses.replace(SMALL, sky="sphere"))
    assert rend.supports(s) is True
    ref, out = reference.render(s), rend.render(s)
    rr, rf = np.asarray(ref.disk_radius), np.asarray(out["disk_radius"], np.float64)
    hr, hf = np.asarray(ref.disk_hit), np.asarray(out["disk_hit"])
    assert rf.shape == rr.shape == (27, 48, 2)
    on = hr & hf & np.isfinite(rr) & np.isfinite(rf)
    rel = np.abs(rf - rr)[on] / rr[on]
    assert on[..., 0].sum() > 500 and on[..., 1].sum() > 5
    assert rel.max() <= 1e-2 and np.median(rel) <= 2e-3, (rel.max(), np.median(rel))
    g, gr = np.asarray(out["disk_g"], np.float64)[on], np.asarray(ref.disk_g)[on]
    assert np.all(np.abs(g / gr - 1.0) <= 16.0 * rel + 1e-5)
    miss = np.isfinite(rr[..., 0]) != np.isfinite(rf[..., 0])
    assert miss.sum() <= 0.02 * np.isfinite(rr[..., 0]).sum()
    three = dataclasses.replace(s, disk=dataclasses.replace(s.disk, max_order=2))
    assert "at most two crossings" in rend.supports(three)
    inside = sc.from_dict({"observer": {"kind": "fall", "r": 0.5, "r_start": 4.0},
                           "sky": {"r_sphere": 2000.0},
                           "disk": {"r_inner": 3.0, "r_outer": 12.0, "max_order": 1}},
                          name="inside")  # fmt: skip
    assert "outside the horizon" in rend.supports(inside)
    edge = sc.from_dict({"observer": {"kind": "canonic", "r": 30.0, "theta_deg": 0.0},
                         "sky": {"r_sphere": 2000.0},
                         "disk": {"r_inner": 3.0, "r_outer": 12.0, "max_order": 1}},
                        name="edge")  # fmt: skip
    assert "in the disc's plane" in rend.supports(edge)


def test_brunetons_radius_along_a_ray_is_its_discs_crossing():
    """`Bruneton.radius_at` (the disc's per-ray form, for `conformance --rays disk-v1`) is
    the per-pixel disc's method: at the swept angle of each crossing its render puts on the
    disc (from the crossing's azimuth in the pixel's ray plane, modulo 2 pi: a second crossing
    is tried one winding on as well), both read the same texels, so the radii differ by
    float32 rounding only (exact filter weights here: with 8-bit weights a rounding flips a
    weight by 1/256). Its bound: the crossing's angle passes through float32 cos, sin and the
    camera's per-pixel arithmetic (<= 1e-6 rad) and the ray's e^2 through other float32
    operations (a few ulps, ~2e-7); the first image's rays here have |d ln r / d phi| < 10
    (measured 2026-12-24: max 1.3e-6): <= 1e-5. The second image lies near the critical
    ray, where |d ln r / d ln b| reaches 1e2-1e3: <= 1e-3 each (measured 8.1e-5), its median
    within the first's 1e-5 (measured 2.0e-6). It declines views from inside the horizon
    and phi < 0, naming the rule."""
    s = sc.from_dict({"observer": {"kind": "canonic", "r": 10.0, "theta_deg": 30.0},
                      "sky": {"r_sphere": 2000.0, "texture_width": 64},
                      "camera": {"width": 48, "height": 27, "fov_deg": 70.0},
                      "disk": {"r_inner": 3.0, "r_outer": 12.0, "max_order": 1}},
                     name="disc")  # fmt: skip
    rend = B.BrunetonSphere(dataclasses.replace(SMALL, sky="sphere", weight_bits=0))
    out = rend.render(s)
    rf = np.asarray(out["disk_radius"], np.float64)
    az = np.asarray(out["disk_phi"], np.float64)
    hit = np.asarray(out["disk_hit"])
    # the pixels' backward rays as the shader builds them, in float64: alpha from the
    # static observer's k_r = -sqrt(h) cos(alpha), k_perp = sin(alpha)
    tet = np.asarray(sc.tetrad(s.observer), np.float64)
    dr, du, df = (np.asarray(v) for v in sc.pixel_direction_components(s.camera, jnp.float64))
    k = np.stack([dr * tet[1, i] + du * tet[2, i] + df * tet[3, i] - tet[0, i]
                  for i in (1, 2, 3)], -1)  # fmt: skip
    x = np.asarray(s.observer.position(), np.float64)
    r0 = float(np.linalg.norm(x))
    rh = x / r0
    k_r = k @ rh
    perp = k - k_r[..., None] * rh
    k_perp = np.linalg.norm(perp, axis=-1)
    ey = perp / k_perp[..., None]
    alpha = np.arctan2(k_perp, -k_r / math.sqrt(1.0 - 1.0 / r0))
    for order, windings, worst in ((0, 1, 1e-5), (1, 2, 1e-3)):
        m = hit[..., order]
        assert m.sum() > (500 if order == 0 else 10)
        p = np.stack([np.cos(az[..., order]), np.sin(az[..., order])], -1)[m]
        swept = np.mod(np.arctan2(np.sum(p * ey[m][:, :2], -1), p @ rh[:2]), 2 * np.pi)
        got = np.stack([rend.radius_at(alpha[m], swept + 2 * np.pi * n, r0, 2000.0)
                        for n in range(windings)], -1)  # fmt: skip
        rel = np.nanmin(np.abs(got / rf[..., order][m][:, None] - 1.0), -1)
        assert np.all(rel <= worst), (order, np.nanmax(rel))
        assert np.median(rel) <= 1e-5, (order, np.median(rel))
    with pytest.raises(renderers.Declined, match="outside the horizon"):
        rend.radius_at(0.5, 1.0, 0.9, 2000.0, observer="rain")
    with pytest.raises(renderers.Declined, match="phi must be >= 0"):
        rend.radius_at(0.5, -1.0, 10.0, 2000.0)
