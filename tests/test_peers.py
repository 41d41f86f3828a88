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
from benchmarks import renderers
from peers import bruneton as B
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
