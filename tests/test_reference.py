"""The reference against analytic results, and its three formulations against each other."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.special as sps
from hypothesis import given
from hypothesis import strategies as st

import analytic
import reference
import scene as sc
from reference import ReferenceConfig, Status

BC = 1.5 * math.sqrt(3.0)  # critical impact parameter for R = 1
ODE = ("kerr_schild", "binet")


def test_rf_matches_scipy():
    rng = np.random.default_rng(0)
    z = rng.uniform(0.01, 10, (3, 200)) * np.exp(1j * rng.uniform(-2.5, 2.5, (3, 200)))
    x = rng.uniform(1e-8, 1e8, (3, 200))
    for args in (z, x):
        ours = np.asarray(analytic.rf(*(jnp.asarray(a) for a in args)))
        # 30 duplication steps of a few flops each: rounding ~ 30 * 4 eps = 3e-14 relative.
        np.testing.assert_allclose(ours, sps.elliprf(*args), rtol=3e-14)


def _rf_pair_cases(rng, n=400):
    """rf_pair's argument sets: conjugate pairs (anywhere off the negative real axis, up to
    1e-3 rad from it) with real z, and real triples spread over 1e-40 .. 1e40 with zeros."""
    x = rng.uniform(1e-3, 1e3, n) * np.exp(1j * rng.uniform(-np.pi + 1e-3, np.pi - 1e-3, n))
    z = np.concatenate([rng.uniform(0.0, 1e3, n - 1), [0.0]])
    triples = np.exp(rng.uniform(-40, 40, (3, n)))
    triples[0, :5] = 0.0
    return [(x, np.conj(x), z + 0j), tuple(triples + 0j)]


def test_rf_pair_matches_scipy():
    """The real form for the orbit integrals' arguments: conjugate pairs (arguments anywhere
    off the negative real axis, up to 1e-3 rad from it), real triples spread over 1e-40 ..
    1e40, and zeros (R_F(0, y, z) is finite)."""
    from analytic import rf_pair

    for args in _rf_pair_cases(np.random.default_rng(1)):
        ours = np.asarray(rf_pair(*(jnp.asarray(a) for a in args)))
        want = sps.elliprf(*(np.asarray(a) for a in args)).real
        # As rf (30 steps of a few flops: 3e-14), plus one complex step near the negative
        # axis: |x| + Re x loses nothing there because sqrt(x) is taken in complex form.
        np.testing.assert_allclose(ours, want, rtol=3e-14)


def test_rf_pair_adaptive_matches_scipy():
    """rf_pair stopped at Carlson's criterion (each element after the steps it needs, at
    most the fixed 29) on the cases above, plus the arguments that need the most steps:
    two nearly vanishing (the log-singular legs of near-critical rays, R_F(d, d, 1) with d
    down to 1e-300) and a vanishing conjugate pair. Tolerance: the fixed count's (3e-14: the
    steps taken are a subset of its, each rounding alike), the truncation below eps/4 by
    the criterion itself."""
    from analytic import rf_pair

    rng = np.random.default_rng(1)
    n = 400
    cases = _rf_pair_cases(rng, n)
    d = 10.0 ** -rng.uniform(0, 300, n)
    w = d * np.exp(1j * rng.uniform(-3.0, 3.0, n))
    cases += [(d + 0j, d + 0j, np.ones(n) + 0j), (w, np.conj(w), np.ones(n) + 0j)]
    adaptive = jax.jit(lambda a, b, c: rf_pair(a, b, c, adaptive=True))
    for args in cases:
        ours = np.asarray(adaptive(*(jnp.asarray(a) for a in args)))
        want = sps.elliprf(*(np.asarray(a) for a in args)).real
        np.testing.assert_allclose(ours, want, rtol=3e-14)


@pytest.mark.parametrize("b", [0.01, 1.0, 2.5, BC * (1 - 1e-9), BC * (1 + 1e-9), 3.0, 50.0, 1e7])
def test_roots_solve_the_cubic(b):
    (u1, u2, u3), real = analytic.roots(jnp.asarray(b), 1.0)
    for u in (u1, u2, u3):
        u = complex(u)
        P = u**3 - u * u + 1 / b**2
        # Terms of P are <= max(|u|^3, |u|^2, 1/b^2); rounding ~ 1e-15 of the largest.
        assert abs(P) <= 1e-13 * max(abs(u) ** 3, abs(u) ** 2, 1 / b**2)
    assert bool(real) == (b > BC)


def _full_pass(b):
    """Swept angle of a ray from infinity to infinity (elliptic), via an observer at u ~ 0."""
    st_, d = analytic.swept_angle(
        jnp.asarray(1e-300), jnp.asarray(0.0), jnp.asarray(b), jnp.asarray(False), 1.0
    )
    assert int(st_) == Status.SPHERE
    return float(d)


@pytest.mark.parametrize("b", [1e3, 1e4])
def test_weak_deflection_series(b):
    """Swept angle pi + deflection, series in m/b (m = R/2; Keeton & Petters 2005) through
    (m/b)^5; the omitted (m/b)^6 term is below 1e-17 at b >= 1e3."""
    e = 0.5 / b
    series = (
        math.pi
        + 4 * e
        + 15 * math.pi / 4 * e**2
        + 128 / 3 * e**3
        + 3465 * math.pi / 64 * e**4
        + 3584 / 5 * e**5
    )
    # float64 resolves pi to 4.4e-16; the elliptic evaluation rounds at ~1e-15: 4e-15 allowed.
    assert _full_pass(b) == pytest.approx(series, abs=4e-15)


@pytest.mark.parametrize("r0", [1.6, 2.0, 3.0, 10.0, 1e3])
def test_darwin_exact_deflection(r0):
    """Darwin (1959): swept angle 4 sqrt(r0/Q) (K(k) - F(zeta, k)), Q^2 = (r0 - R)(r0 + 3R),
    k^2 = (Q - r0 + 3R)/(2Q), sin^2 zeta = (Q - r0 + R)/(Q - r0 + 3R), periapsis r0."""
    Q = math.sqrt((r0 - 1) * (r0 + 3))
    k2 = (Q - r0 + 3) / (2 * Q)
    zeta = math.asin(math.sqrt((Q - r0 + 1) / (Q - r0 + 3)))
    darwin = 4 * math.sqrt(r0 / Q) * (sps.ellipk(k2) - sps.ellipkinc(zeta, k2))
    b = r0 / math.sqrt(1 - 1 / r0)
    # Both sides are elliptic-function evaluations rounding at ~1e-15 relative; the
    # b -> roots map loses up to 1/(b - b_c) near the photon sphere (r0 = 1.6: factor ~30).
    assert _full_pass(b) == pytest.approx(darwin, rel=1e-13)


@pytest.mark.parametrize("formulation", ("elliptic",) + ODE)
@pytest.mark.parametrize("r_obs", [10.0, 1.2])
def test_synge_shadow_angle(formulation, r_obs):
    """Static observer: shadow half-angle sin(a) = (b_c / r) sqrt(h) (Synge 1966), the
    obtuse branch inside the photon sphere. 1e-7 either side separates HOLE from SPHERE: the
    windings near the edge grow only like -ln(1e-7) ~ 16 rad."""
    s = BC * math.sqrt(1 - 1 / r_obs) / r_obs
    a_sh = math.asin(s) if r_obs >= 1.5 else math.pi - math.asin(s)
    alpha = np.array([a_sh * (1 - 1e-7), a_sh * (1 + 1e-7)])
    status, _ = reference.deflection(alpha, r_obs, 1e4, formulation=formulation)
    assert status.tolist() == [Status.HOLE, Status.SPHERE]


@pytest.mark.parametrize("formulation", ("elliptic",) + ODE)
def test_critical_impact_separates_sphere_from_hole(formulation):
    """Canonic observer far out: sin(alpha) = b sqrt(h) / r gives b = b_c (1 -+ 1e-6)."""
    r = 1e3
    b = BC * np.array([1 - 1e-6, 1 + 1e-6])
    alpha = np.arcsin(b * math.sqrt(1 - 1 / r) / r)
    status, dphi = reference.deflection(alpha, r, np.inf, formulation=formulation)
    assert status.tolist() == [Status.HOLE, Status.SPHERE]
    # Just outside b_c the ray winds: pi + deflection with the log divergence ~ -ln(1e-6).
    assert dphi[1] > 3 * math.pi


@pytest.mark.parametrize("formulation", ODE)
def test_conservation_drift(formulation):
    """Ordinary rays (r = 10, sphere at 1e3) at rtol = atol = 1e-12: null norm and |L| drift
    <= 1e-11 (drift ~ steps x rtol with ~100-300 steps, a few 1e-11 at worst in practice on
    the root-found end point; asserted at the issue's bound)."""
    cam = sc.Camera(16, 9, 90.0)
    s = sc.Scene(sc.Schwarzschild(1.0), sc.canonic(10.0), sc.Sky(1e3, np.zeros((2, 2, 3))), cam)
    res = reference.render(s, ReferenceConfig(formulation=formulation))
    ok = np.asarray(res.status) == Status.SPHERE
    assert ok.sum() > 100
    assert np.max(np.asarray(res.null_residual)[ok]) <= 1e-11
    assert np.max(np.asarray(res.ang_mom_residual)[ok]) <= 1e-11


def _tolerance(dphi, kappa):
    """Agreement bound of an ODE formulation with the elliptic solution, in rad.

    1e-10 on rays with under one winding. Near the photon sphere a perturbation grows like
    e^{phi} (linearising u'' + u = 3u^2/2 about u = 2/3 gives d'' = d), so an integrator error
    made early is amplified by up to e^{dphi - 2 pi} on rays that wind more. A grazing hit on
    the sphere (near a turning point) turns a relative event-radius error e into a landing
    error e * kappa, kappa = u_s / sqrt(P(u_s)) (docs/physics.md §7); e, the dense-output error
    at the root-found event, measured <= 2.4e-12 at these tolerances, is budgeted at 1e-11."""
    return 1e-10 * np.maximum(1.0, np.exp(dphi - 2 * math.pi)) + 1e-11 * kappa


def _kappa(impact, r_sphere):
    """Grazing-incidence condition number u_s / sqrt(P(u_s)) (0 for r_sphere = inf)."""
    us = np.where(np.isfinite(r_sphere), 1.0 / r_sphere, 0.0)
    P = us**3 - us**2 + 1.0 / np.asarray(impact) ** 2
    return us / np.sqrt(np.maximum(P, 1e-300))


def _impacts(alpha, r_obs, observer, r_start):
    o = sc.radial_observer(observer, r_obs, r_start)
    F, x = sc.tetrad(o), o.position()
    d = jnp.stack([jnp.sin(alpha), jnp.zeros_like(alpha), jnp.cos(alpha)], axis=-1)
    return np.asarray(jax.vmap(lambda v: reference.photon(F, x, 1.0, v).impact)(d))


observers = st.sampled_from(["canonic", "fall", "rain"])
# Interior radii from 0.1 R: below it the ODE formulations' error constant grows with the
# curvature ~ R/r^3 (measured 2.4e-10 rad at r = 0.05 R, Kerr-Schild at 1e-14); the deep
# interior is the stress suite's domain (issue 6). The elliptic solution has no such limit.
PHOTON_SPHERE_RADII = [1.5] + [1.5 * (1 + s * 10.0**-k) for k in range(1, 13) for s in (1, -1)]
radii = st.one_of(
    st.floats(0.1, 0.99),
    st.floats(1.01, 1e4),
    st.sampled_from([1 - 1e-6, 1 + 1e-6]),
    st.sampled_from(PHOTON_SPHERE_RADII),
)
spheres = st.one_of(st.just(math.inf), st.floats(1.05, 1e5))


@given(observer=observers, r_obs=radii, r_sphere=spheres, seed=st.integers(0, 2**31))
def test_three_formulations_agree(observer, r_obs, r_sphere, seed):
    if abs(r_sphere - r_obs) < 1e-3 * r_obs:
        r_sphere = 3.0 * r_obs
    r_start = max(r_obs, 1.0) * 2.0 if observer == "fall" else None
    alpha = np.random.default_rng(seed).uniform(0, math.pi, 32)
    # Solver tolerances per formulation. The Binet form's error constant is ~10-30x the
    # Kerr-Schild one on rays near the horizon and in the deep interior (measured: r = 0.0625
    # canonic, 4.9e-10 at 1e-13, 6.8e-11 at 1e-14; r = 1.01 fall, sphere 1.05, 1.3e-10 at
    # 1e-14, 1.3e-11 at 1e-15), so it runs at 1e-15 to stay inside 1e-10 rad.
    cfgs = {"kerr_schild": 1e-14, "binet": 1e-15}
    st_e, d_e = reference.deflection(alpha, r_obs, r_sphere, observer=observer, r_start=r_start)
    for f in ODE:
        st_o, d_o = reference.deflection(
            alpha,
            r_obs,
            r_sphere,
            observer=observer,
            r_start=r_start,
            config=ReferenceConfig(formulation=f, rtol=cfgs[f], atol=cfgs[f]),
        )
        np.testing.assert_array_equal(st_o, st_e, err_msg=f)
        ok = st_e == Status.SPHERE
        err = np.abs(d_o - d_e)[ok]
        kappa = _kappa(_impacts(jnp.asarray(alpha), r_obs, observer, r_start), r_sphere)[ok]
        assert np.all(err <= _tolerance(d_e[ok], kappa)), (f, err.max())


@pytest.mark.parametrize("r_obs", PHOTON_SPHERE_RADII[::4] + PHOTON_SPHERE_RADII[-3:])
def test_three_formulations_agree_at_the_photon_sphere(r_obs):
    """Canonic observers at 1.5 R (1 +- 10^-k) and exactly, looking 1e-4 and 1e-7 rad either
    side of the critical direction (sin alpha_c = b_c sqrt(h)/r) and at a few random angles:
    statuses equal, and the ODE formulations within their documented bound `_tolerance` of the
    elliptic one (whose own error there is the problem's conditioning, tests/test_mpmath.py).
    Their inputs are as stable as the elliptic one's: dr/(r dphi) from the photon's momentum."""
    crit = math.asin(min(1.0, BC * math.sqrt(1 - 1 / r_obs) / r_obs))
    crit = math.pi - crit if r_obs < 1.5 else crit  # the critical ray looks outward inside
    alpha = np.concatenate(
        [
            crit + np.array([-1e-4, -1e-7, 1e-7, 1e-4]),
            np.random.default_rng(0).uniform(0, math.pi, 4),
        ]
    )
    alpha = np.clip(alpha, 0.0, math.pi)
    st_e, d_e = reference.deflection(alpha, r_obs, 100.0)
    for f in ODE:
        tol = {"kerr_schild": 1e-14, "binet": 1e-15}[f]  # as in test_three_formulations_agree
        st_o, d_o = reference.deflection(
            alpha, r_obs, 100.0, config=ReferenceConfig(formulation=f, rtol=tol, atol=tol)
        )
        np.testing.assert_array_equal(st_o, st_e, err_msg=f)
        ok = st_e == Status.SPHERE
        kappa = _kappa(_impacts(jnp.asarray(alpha), r_obs, "canonic", None), 100.0)[ok]
        err = np.abs(d_o - d_e)[ok]
        assert np.all(err <= _tolerance(d_e[ok], kappa)), (f, err, _tolerance(d_e[ok], kappa))


@pytest.mark.parametrize(
    "observer",
    [
        sc.orbit(6.0, 0.7, 0.4, 8.0, 2.0),
        sc.orbit(0.6, 2.0, 1.0, 3.0, 1.0),
        sc.fall(1.0, 4.0, 0.3, -0.5),
        sc.canonic(1 - 1e-6, -0.2, 0.1),
    ],
)
def test_landing_directions_agree_in_3d(observer):
    """Full 3-D landing directions (non-equatorial, rolled camera, orbiting observers)."""
    cam = sc.Camera(12, 8, 120.0, yaw_deg=30.0, pitch_deg=-20.0, roll_deg=40.0)
    s = sc.Scene(sc.Schwarzschild(1.0), observer, sc.Sky(40.0, np.zeros((2, 2, 3))), cam)
    e = reference.render(s)
    for f in ODE:
        tol = {"kerr_schild": 1e-14, "binet": 1e-15}[f]  # as in test_three_formulations_agree
        o = reference.render(s, ReferenceConfig(formulation=f, rtol=tol, atol=tol))
        np.testing.assert_array_equal(o.status, e.status)
        ok = np.asarray(e.status) == Status.SPHERE
        err = sc.angle_between(np.asarray(o.landing)[ok], np.asarray(e.landing)[ok])
        kappa = _kappa(np.asarray(e.impact)[ok], 40.0)
        assert np.all(err <= _tolerance(np.asarray(e.dphi)[ok], kappa)), (f, err.max())


def test_radial_rays_do_not_bend():
    status, dphi = reference.deflection(np.array([0.0, math.pi]), 5.0, 100.0)
    # sin(pi) rounds to 1.2e-16 in float64, so b ~ 6e-16 R and dphi ~ b |du| < 1e-15.
    assert status.tolist() == [Status.HOLE, Status.SPHERE] and abs(dphi[1]) < 1e-15


def test_interior_sees_other_universe_toward_the_centre():
    """Inside, photons seen toward C_can have E < 0 (thesis §3-§4); away from it, E > 0."""
    status, _ = reference.deflection(np.array([0.0, math.pi]), 0.5, 50.0)
    assert status.tolist() == [Status.OTHER_UNIVERSE, Status.SPHERE]


def test_sphere_inside_observer_radius_escape():
    status, _ = reference.deflection(np.array([0.0, math.pi / 2, math.pi]), 100.0, 10.0)
    assert status.tolist() == [Status.SPHERE, Status.ESCAPE, Status.ESCAPE]


def test_a_rays_answer_does_not_depend_on_the_call_it_came_in():
    """deflection and uncertainty pad a call's rays to a power of two (at least 64) within a
    chunk (`reference._deflection._bucketed`): each ray's answer is bit for bit the one it gets
    in any other call (rays are independent; the padding repeats a valid ray), and calls of 1
    to 64 rays run one compiled program. (uncertainty's padding is held by the certification,
    tests/test_certify.py: its bound must cover each of 1e4 rays' own error.)"""
    from reference import _image as _render

    rng = np.random.default_rng(0)
    a, ro = rng.uniform(0.0, math.pi, 100), rng.uniform(1.6, 30.0, 100)
    st, dphi = reference.deflection(a, ro, 50.0)
    before = _render._plan_chunk_observers._cache_size()
    for n in (1, 5, 64):
        s_n, d_n = reference.deflection(a[:n], ro[:n], 50.0)
        assert np.array_equal(s_n, st[:n]) and np.array_equal(d_n, dphi[:n]), n
    assert _render._plan_chunk_observers._cache_size() - before <= 1
    s_n, d_n = reference.deflection(a[-65:], ro[-65:], 50.0)  # 128 rays, as the 100's call
    assert np.array_equal(s_n, st[-65:]) and np.array_equal(d_n, dphi[-65:])


@pytest.mark.parametrize(
    "kw, message",
    [
        ({"alpha": -0.1}, "alpha must lie in"),
        ({"r_obs": 0.0}, "r_obs must be finite and > 0"),
        ({"r_sphere": 0.5}, "r_sphere must be > R"),
        ({"r_obs": 1.0}, "exactly on the horizon"),
        ({"observer": "fall"}, "needs r_start"),
        ({"observer": "warp"}, "observer must be one of"),
    ],
)
def test_deflection_rejects_bad_input(kw, message):
    args = {"alpha": 0.3, "r_obs": 3.0, "r_sphere": 50.0}
    args.update(kw)
    extra = {k: args.pop(k) for k in ("observer",) if k in args}
    with pytest.raises(ValueError, match=message):
        reference.deflection(args["alpha"], args["r_obs"], args["r_sphere"], **extra)


def test_require_x64_message():
    import subprocess
    import sys

    code = "import reference, numpy as np; reference.deflection(0.1, 3.0, 10.0)"
    p = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env={"JAX_ENABLE_X64": "0", "PATH": "/usr/bin"},
    )
    assert p.returncode != 0 and "reference/ needs float64" in p.stderr
