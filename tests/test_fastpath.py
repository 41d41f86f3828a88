"""The thesis's table and pipeline against the reference, with bounds from step and spacing."""

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import fastpath
import reference
import scene as sc
from reference import Status

BC = 1.5 * math.sqrt(3.0)


def _ordinary(table, r_obs, margin=0.1):
    """Table rows on SPHERE rays with under half a turn, away from b_c by `margin` b_c."""
    psi = np.asarray(table.psi)
    h = 1 - 1 / r_obs
    b = r_obs * np.sin(psi) / math.sqrt(h)
    st, d = reference.deflection(psi, r_obs, float(table.r_sphere))
    ok = (st == Status.SPHERE) & (np.asarray(table.status) == Status.SPHERE)
    ok &= (np.abs(b - BC) > margin * BC) & (d < math.pi) & (np.sin(psi) > 0)
    return ok, d


def _err(name, r_obs=4.0, r_sphere=50.0, **over):
    cfg = dataclasses.replace(fastpath.configurations()[name], **over)
    t = fastpath.build_table(r_obs, r_sphere, 1.0, cfg)
    ok, d = _ordinary(t, r_obs)
    return (np.asarray(t.dphi) - d)[ok]


def test_rk4_table_converges_at_fourth_order():
    """RK4's global error is C h^4: halving the step divides the node errors by 2^4 = 16.
    The Newton crossing, redone with the same RK4 step, adds error of the same order. Order
    3.5-4.5 (ratio 11-23) is accepted for the maximum over ordinary rays."""
    e1 = np.max(np.abs(_err("thesis")))
    e2 = np.max(np.abs(_err("thesis", step=math.pi / 200)))
    assert 11 < e1 / e2 < 23, (e1, e2)
    # Absolute bound at the thesis step h = pi/100: global error <= (phi/h) h^5 |u^(5)|/120
    # with phi < pi and |u^(5)| <~ |u| (1 + 3 R u)^(5/2) <= 0.25 * 1.75^2.5 = 1.0 at u <= 1/4
    # (r >= 4), so |du| <= pi h^4/120 = 2.5e-8; converted to an angle by 1/|u'| at the
    # sphere, |u'| >= sqrt(1/b^2 - u_s^2) >= 0.02 on these rays: |dphi| <= 1.3e-6.
    assert e1 <= 1.3e-6


def test_newton_crossing_is_unbiased_where_linear_is_not():
    """Linear interpolation of a convex u(phi) is biased to one side (thesis Fig. 4.3);
    Newton's redone step is not: its mean error is dominated by the RK4 error, 100x smaller."""
    lin, newton = _err("thesis-linear"), _err("thesis")
    assert abs(np.mean(lin)) > 100 * abs(np.mean(newton))
    # The chord of a convex arc errs to one side: >90 % of the linear errors share a sign.
    assert abs(np.mean(np.sign(lin))) > 0.9


def test_configurations_differing_per_pixel_share_one_table_program():
    """The thesis's table reads only `TABLE_FIELDS`: the configurations that differ per pixel
    (dtype, storage, arithmetic, filtering, addressing) build it with one compiled program and
    get the same table bit for bit (one run, one machine); another step compiles another."""
    from fastpath import _psi_table

    names = ["thesis", "thesis-f16", "thesis-f64", "thesis-gpu", "thesis-gpu-f16"]
    cfgs = [fastpath.configurations()[n] for n in names]
    assert len({dataclasses.astuple(c) for c in cfgs}) == len(names)  # they do differ
    before = _psi_table._build._cache_size()
    tables = [fastpath.build_table(7.0, 40.0, 1.0, c) for c in cfgs]
    n1 = _psi_table._build._cache_size()
    assert n1 - before <= 1
    for t in tables[1:]:
        for a, b in zip(jax.tree.leaves(tables[0]), jax.tree.leaves(t), strict=True):
            assert np.array_equal(np.asarray(a), np.asarray(b), equal_nan=True)
    other = dataclasses.replace(cfgs[0], step=math.pi / 50)
    fastpath.build_table(7.0, 40.0, 1.0, other)
    assert _psi_table._build._cache_size() == n1 + 1


@pytest.mark.parametrize("name", ["thesis", "thesis-rk2", "thesis-verlet"])
def test_table_crossing_is_the_schemes_own_crossing(name):
    """Every SPHERE row's dphi is where the scheme's own discrete orbit crosses u_sphere:
    the first step k whose ends bracket u_s, then the root of U(s) = u_s for one step of
    size s from (u_k, u'_k), here by 60 bisections (to h/2^60). What is left is the
    table's Newton: 5 iterations with the scheme's u'(s) as derivative contract by
    |1 - (dU/ds)/u'(s)| = O(h^2) (1e-4 measured on a near-critical RK2 row) per iteration,
    to below 1e-15 from an initial error <= h; and rounding of the same float64 steps taken
    in a different order (XLA may fuse them differently): ~1e-16 per step in u over at most
    n_steps = 1200 steps, divided by |u'| >= 1e-3 at a crossing, <= 1e-10. The radial rows
    psi = 0, pi have dphi = 0 exactly (psi = pi was integrated from sin(pi) = 1.2e-16 and
    RK2/Verlet put it a whole step late)."""
    import jax

    from fastpath._psi_table import initial_data, scheme_step

    cfg = fastpath.configurations()[name]
    r_obs, r_s = 10.0, 50.0
    t = fastpath.build_table(r_obs, r_s, 1.0, cfg)
    psi, st, dphi = (np.asarray(a) for a in (t.psi, t.status, t.dphi))
    assert dphi[0] == 0.0 and dphi[-1] == 0.0
    sph = (st == Status.SPHERE) & (psi > 0) & (psi < math.pi)
    _, v0, _, _ = initial_data(jnp.asarray(psi[sph]), r_obs, 1.0, False)
    h, us = cfg.step, 1.0 / r_s

    def body(c, _):
        u1, v1 = scheme_step(c[0], c[1], h, 1.0, cfg.scheme)
        return (u1, v1), c

    _, (u, v) = jax.lax.scan(body, (jnp.full_like(v0, 1.0 / r_obs), v0), None, cfg.n_steps)
    u, v = np.asarray(u), np.asarray(v)
    with np.errstate(over="ignore", invalid="ignore"):  # orbits run on past their crossing
        br = ((u[:-1] - us) * (u[1:] - us) <= 0) & (u[1:] != u[:-1])
    k = np.argmax(br, axis=0)
    assert br.any(axis=0).all()
    cols = np.arange(u.shape[1])
    uk, vk = jnp.asarray(u[k, cols]), jnp.asarray(v[k, cols])
    lo, hi = np.zeros(len(k)), np.full(len(k), h)
    g_lo = np.asarray(scheme_step(uk, vk, jnp.asarray(lo), 1.0, cfg.scheme)[0]) - us
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        g = np.asarray(scheme_step(uk, vk, jnp.asarray(mid), 1.0, cfg.scheme)[0]) - us
        left = np.sign(g) == np.sign(g_lo)
        lo, hi = np.where(left, mid, lo), np.where(left, hi, mid)
    want = k * h + 0.5 * (lo + hi)
    assert np.max(np.abs(dphi[sph] - want)) <= 1e-10


@pytest.mark.parametrize(
    "r_obs, r_sphere",
    [(4.0, 50.0), (1.2, 50.0), (0.5, 50.0), (30.0, 10.0), (1 + 1e-6, 20.0), (1 - 1e-6, 20.0)],
)
def test_exclusion_rules_match_the_capture_criterion(r_obs, r_sphere):
    """Table statuses against the reference's analytic fates at the nodes: identical. The
    table's one legitimate difference, MAX_STEPS for a ray winding beyond max_phi = 12 pi,
    needs a node within ~e^(-12 pi) = 4e-17 (relative) of b_c, which none of these radii
    has (node spacing 1.6e-3 rad). An earlier allowance of two MAX_STEPS rows hid the
    psi = pi row, which the table integrated from sin(pi) = 1.2e-16 and never saw cross."""
    t = fastpath.build_table(r_obs, r_sphere, 1.0, fastpath.configurations()["thesis"])
    st, _ = reference.deflection(np.asarray(t.psi), r_obs, r_sphere)
    np.testing.assert_array_equal(np.asarray(t.status), np.asarray(st))


@pytest.mark.parametrize(
    "observer", [sc.fall(3.0, 10.0), sc.rain(0.5), sc.rain(1 + 1e-3), sc.fall(0.9, 1.5)]
)
def test_aberration_matches_the_tetrad_construction(observer):
    """The canonic viewing direction of each photon, from the reference's tetrads:
    K = d - u_moving, E_can = <K, O_can>, d_can_j = <K, e_j^can> / E_can."""
    rng = np.random.default_rng(1)
    d = rng.normal(size=(64, 3))
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    r = float(observer.r)
    T = np.asarray(sc.tetrad(observer))
    C = np.asarray(sc.tetrad(sc.canonic(r, float(observer.theta), float(observer.phi))))
    g, _ = reference.ks_metric(jnp.asarray(observer.position()), 1.0)
    g = np.asarray(g)
    K = d @ T[1:] - T[0]
    E = K @ g @ C[0]
    want = (K @ g @ C[1:].T) / E[:, None]
    got = np.asarray(
        fastpath.aberrate(
            jnp.asarray(d), fastpath.relative_velocity(observer.r, observer.u, observer.R)
        )
    )
    # Rounding grows with the boost gamma ~ 1/sqrt|h| (the thesis's horizon instability).
    gamma = 1 / math.sqrt(abs(1 - 1 / r))
    np.testing.assert_allclose(got, want, atol=1e-13 * gamma**2)


@pytest.mark.parametrize(
    "observer",
    [
        sc.canonic(4.0),
        sc.canonic(0.3),
        sc.fall(3.0, 10.0),
        sc.rain(1 + 1e-6),
        sc.rain(1 - 1e-6),
        sc.canonic(1 + 1e-6),
        sc.canonic(1 - 1e-6),
        sc.rain(0.2),
    ],
)
@pytest.mark.parametrize("config", ["thesis", "thesis-f16"])
def test_renders_are_finite(observer, config):
    s = sc.Scene(
        sc.Schwarzschild(1.0),
        observer,
        sc.Sky(30.0, sc.procedural_texture(64, 32)),
        sc.Camera(24, 16, 100.0, yaw_deg=15.0),
    )
    res = fastpath.render(s, config)
    for f in ("landing", "colour", "dphi"):
        assert np.all(np.isfinite(np.asarray(getattr(res, f), float))), f
    assert res.status.shape == (16, 24)


def test_default_scene_agrees_with_the_reference():
    """Typical scene: most pixels within the table's error (median <= 1e-5 rad); the
    misclassified pixels lie within a table spacing of the shadow edge, a few hundred."""
    s = sc.default()
    s = dataclasses.replace(s, camera=dataclasses.replace(s.camera, width=160, height=90))
    ref, fp = reference.render(s), fastpath.render(s)
    ok = (np.asarray(ref.status) == 0) & (np.asarray(fp.status) == 0)
    a, b = np.asarray(ref.landing)[ok], np.asarray(fp.landing, float)[ok]
    ang = sc.angle_between(a, b)
    # float32 pipeline: directions carry ~6e-8 rounding; the table's linear interpolation
    # error is dpsi^2/8 |f''| ~ 1e-7 |f''| away from the edge.
    assert np.median(ang) <= 1e-5
    # dpsi = pi/1999 = 0.09 deg is below the 1 deg pixel, so misclassified pixels lie on the
    # shadow's edge ring: 2 pi * 34 deg / 1 deg ~ 215 pixels, 1.5 % of 160 x 90; allow 2 %.
    assert np.sum(np.asarray(ref.status) != np.asarray(fp.status)) <= 0.02 * ref.status.size


def test_fastpath_deflection_mirrors_the_reference():
    alpha = np.linspace(0.05, 3.0, 40)
    st_f, d_f = fastpath.deflection(alpha, 4.0, 50.0)
    st_r, d_r = reference.deflection(alpha, 4.0, 50.0)
    ok = (st_f == st_r) & (st_r == Status.SPHERE)
    assert ok.sum() >= 30
    assert np.median(np.abs(d_f - d_r)[ok]) <= 1e-5
    assert "thesis" in fastpath.configurations()


def test_fastpath_refuses_singular_observers_and_unknown_configs():
    s = sc.default()
    with pytest.raises(ValueError, match="undefined at r = R"):
        fastpath.render(dataclasses.replace(s, observer=sc.rain(1.0)))
    with pytest.raises(ValueError, match="unknown fast-path configuration"):
        fastpath.render(s, "nope")


def test_fall_verlet_against_the_cycloid():
    """Velocity Verlet is second order: r errors scale as dtau^2, so halving dtau divides them
    by 4 (3-5 accepted). Over the first 90 % of the fall (r >= 0.35 r0 here) the global error
    is of order tau dtau^2 max|r'''|, r''' = R r'/r^3 <= 0.01: 60 * 1e-4 * 0.01 = 6e-5 at
    dtau = 0.01 (measured 3.5e-7); asserted at 1e-4 r0 = 1e-3."""
    r0 = 10.0
    crunch = math.pi * math.sqrt(r0**3 / 4)
    errs = []
    for dtau in (0.02, 0.01):
        n = int(0.9 * crunch / dtau)
        r, _ = fastpath.fall_verlet(r0, dtau, n)
        exact = fastpath.fall_exact(r0, dtau * np.arange(len(r)))
        errs.append(np.max(np.abs(r - exact)))
    assert 3 < errs[0] / errs[1] < 5, errs
    assert errs[1] < 1e-4 * r0
    # The exact solution itself: r(0) = r0 and r = 0 at the crunch.
    assert fastpath.fall_exact(r0, 0.0) == pytest.approx(r0)
    assert fastpath.fall_exact(r0, crunch) == pytest.approx(0.0, abs=1e-9)


def test_former_names_are_the_renamed_functions():
    """Issue 32 renamed what "frame" meant besides an image of a sequence; the former public
    names stay, as the same objects (issue 33 and outside scripts call `fastpath.frame`)."""
    assert fastpath.frame is fastpath.display
    assert fastpath.has_frame is fastpath.has_display
    assert fastpath.thesis_frame is fastpath.thesis_basis
    thesis = fastpath.configurations()["thesis"]
    assert fastpath.FastConfig(frame="thesis") == fastpath.configurations()["thesis-frame"]
    assert thesis.replace(frame="thesis") == fastpath.configurations()["thesis-frame"]
