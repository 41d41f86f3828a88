"""The radius along a backward ray (issue 31, part 2): `reference.radius_at`, the inverse of the
swept angle, against the mpmath formulation (40 digits: exact in float64 here) with its bound
`reference.radius_uncertainty` covering the actual error, against the orbit equation itself
(u'' + u = 3 R u^2 / 2 and its first integral, by finite differences: nothing of the code's
closed forms), against Luminet 1979's own form of the orbit, at the ends of the ray, and on
bad input; analytic.ellipj against mpmath. The certification on >= 10^4 rays per observer
kind is in tests/test_certify.py (make stress: 5x)."""

import math

import numpy as np
import pytest

import reference
from benchmarks._rayset import rays_v2
from reference import Status

EPS = float(np.finfo(np.float64).eps)


def _phis(rng, st, dphi):
    """Swept angles to ask for: within the landing rays' own dphi (and 2% beyond it, where the
    answer is NaN), anywhere in [0, 2 pi] for the others (their ends are the horizon or
    infinity)."""
    frac = rng.uniform(0.0, 1.02, st.size)
    return np.where(st == Status.SPHERE, frac * dphi, rng.uniform(0.0, 2 * math.pi, st.size))


def test_ellipj_against_mpmath_within_its_bound():
    """analytic.ellipj (Bulirsch's ascent, `analytic._jacobi`) against mpmath's Jacobi
    functions for k'^2 from 1e-300 to 1, |z| <= 60 and z down to 1e-200: sn, cn and dn within
    the ascent's own first-order bound (`analytic._jacobi.sncndn`, error=True) everywhere.

    mpmath at 80 digits: its theta-function route loses digits as m -> 1 (at 30 digits its cn
    at m = 1 - 6e-27, z = -58 was off by 7e6 eps absolute, where the ascent is within 1 eps of
    the 80-digit value). And the bound is informative for k'^2 >= 1e-4: 128 eps (1 + |z|) is
    a third above its largest value measured there (96 eps (1 + |z|), cn, on 2e5 random
    k'^2 in [1e-4, 1] and |z| <= 3, where the terms that do not grow with |z| weigh most; 26
    on this test's own sample). It is not a derived ceiling: the first-order terms added at
    their largest (two level roundings of up to (0.5 + 0.75 * 16) eps per level where the mean
    keeps differing by an ulp and counts all 16 levels, 2 eps per level of the ascent's own)
    reach ~2x more. The errors are at most 1 eps (1 + |z|) everywhere measured. At k'^2 = 1
    (m = 0) the functions are sin, cos and 1: the mean is exact from level 0, and the ascent
    is the identity."""
    import jax
    import jax.numpy as jnp
    import mpmath

    import analytic
    from analytic._jacobi import agm, sncndn

    rng = np.random.default_rng(5)
    m1 = np.concatenate([[0.0, 1e-300, 1e-100, 1e-30, 1e-16, 1e-10, 1e-4, 0.3, 0.9, 1.0],
                         rng.uniform(0, 1, 100), 10 ** rng.uniform(-300, 0, 150)])  # fmt: skip
    z = rng.uniform(-60, 60, m1.size)
    z[-20:] = 10 ** rng.uniform(-200, 0, 20) * rng.choice([-1.0, 1.0], 20)
    out = jax.jit(lambda z, m: sncndn(z, agm(m), True))(z, m1)
    ours, bound = [np.asarray(v) for v in out[:3]], [np.asarray(v) for v in out[3]]
    scale = EPS * (1 + np.abs(z))
    for b in bound:
        assert np.all(np.isfinite(b)) and np.all(b[m1 >= 1e-4] <= 128 * scale[m1 >= 1e-4])
    mpmath.mp.dps = 80
    for i in range(m1.size):
        m = mpmath.mpf(1) - mpmath.mpf(float(m1[i]))
        for j, name in enumerate(("sn", "cn", "dn")):
            want = mpmath.ellipfun(name, mpmath.mpf(float(z[i])), m=m)
            assert abs(float(ours[j][i] - want)) <= bound[j][i], (name, z[i], m1[i])
    one = [np.asarray(v) for v in jax.jit(analytic.ellipj)(z, jnp.ones_like(z))]
    # sin's and cos's ulp, then the ascent's final normalisation 1 / sqrt(1 + c^2) and c sn
    assert np.all(np.abs(one[0] - np.sin(z)) <= 4 * EPS)
    assert np.all(np.abs(one[1] - np.cos(z)) <= 4 * EPS)
    assert np.all(one[2] == 1.0)


def test_radius_at_is_one_programs_numbers():
    """reference.radius_at runs the orbit as four programs, rays last (`reference._orbit`: XLA
    CPU runs them faster apart); each step is elementwise over the rays, so the numbers are
    those of the one vmapped program of `radius_on`, bit for bit, in the same run."""
    import jax
    import jax.numpy as jnp

    from reference._deflection import _per_ray
    from reference._initial import photon
    from reference._orbit import photon_orbit, radius_on
    from reference._radius import _radius_chunk

    rng = np.random.default_rng(12)
    n = 512
    alpha = rng.uniform(0.0, math.pi, n)
    phi = rng.uniform(0.0, 3.0, n)  # (most rays sweep ~pi or more before they end)
    r_obs = np.where(rng.uniform(size=n) < 0.5, rng.uniform(1.1, 40.0, n), 1000.0)
    r_sph = np.full(n, np.inf)

    @jax.jit
    def one_program(tetrads, xs, dirs, R, r_spheres, energies, phis):
        def one(T, x, d, r_s, en, p):
            ph = photon(T, x, R, d, energies=en)
            ro = jnp.sqrt(jnp.sum(x * x))
            return radius_on(photon_orbit(ph, ro, r_s, R), ro, p, R)

        return jax.vmap(one)(tetrads, xs, dirs, r_spheres, energies, phis)

    chain, whole = (
        np.asarray(
            _per_ray(f, alpha, r_obs, r_sph, None, "canonic", 1.0, 4096, extra=(phi,))
        )  # fmt: skip
        for f in (_radius_chunk, one_program)
    )
    assert np.isfinite(chain).sum() > n // 4
    assert np.array_equal(chain, whole, equal_nan=True)


@pytest.fixture(scope="module")
def canonic_set():
    """Canonic observers in every regime of `rays_v2` (inside the horizon, the photon sphere,
    far, near-critical rays, spheres inside and outside), ~450 rays, one swept angle each."""
    rng = np.random.default_rng(31)
    groups = [g for g in rays_v2(rng, 1500) if g[1] == "canonic"]
    # every group (regime x radius x sphere), at most 4 rays of each: ~450 rays
    groups = [(*g[:5], g[5][:: max(1, len(g[5]) // 4)][:4]) for g in groups]
    alpha = np.concatenate([g[5] for g in groups])
    r = np.concatenate([np.full(len(g[5]), g[3]) for g in groups])
    r_sph = np.concatenate([np.full(len(g[5]), g[4]) for g in groups])
    regime = np.concatenate([[g[0]] * len(g[5]) for g in groups])
    st, dphi = reference.deflection(alpha, r, r_sph)
    phi = _phis(rng, st, dphi)
    phi[::10] = np.where(st[::10] == Status.SPHERE, dphi[::10], phi[::10])  # the ends exactly
    r_e = reference.radius_at(alpha, phi, r, r_sph)
    r_m = reference.radius_at(alpha, phi, r, r_sph, formulation="mpmath")
    bound = reference.radius_uncertainty(alpha, phi, r, r_sph)
    return regime, alpha, r, r_sph, phi, st, dphi, r_e, r_m, bound


def test_radius_at_is_mpmaths_within_its_bound(canonic_set):
    """On every ray where the bound is finite the elliptic radius lies within it of mpmath's
    (the bound is first order in the rounding; the error it must cover is the exact answer's
    distance, resolvable to half an ulp of it); NaN exactly where mpmath says the ray has
    ended (outside the flagged rays: inf where the fate or the end is within rounding)."""
    regime, alpha, r, r_sph, phi, st, dphi, r_e, r_m, bound = canonic_set
    assert r_e.size >= 400 and len(set(regime.tolist())) >= 8
    flagged = np.isinf(bound)
    assert np.all(flagged[np.isnan(r_e) != np.isnan(r_m)])
    assert np.all(np.isnan(bound) == (np.isnan(r_e) & ~flagged))
    ok = np.isfinite(r_e) & np.isfinite(r_m) & np.isfinite(bound)
    assert ok.sum() >= 250
    err = np.abs(r_e - r_m)
    resolvable = np.maximum(err - 0.5 * np.spacing(np.abs(r_m)), 0.0)
    ok &= phi > 0  # (phi = 0: r_obs itself, exact in both, bound 0)
    assert np.all(r_e[phi == 0] == r_m[phi == 0])
    worst = np.max(resolvable[ok] / bound[ok])
    assert worst <= 1.0, f"error beyond the bound: worst error/bound {worst}"
    # informative: the bound is not a blanket; its median is below 1e-12 relative (the
    # swept angle's own rounding, ~1e-14 r, over the ray's conditioning)
    assert np.median(bound[ok] / r_m[ok]) < 1e-12
    # and flagged (inf) only where it must be: the rays within 4 ulps of the shadow's edge
    # (their fate is rounding's to decide) and the rays asked for at their end angle exactly
    # (the end's own rounding decides whether the exact ray has ended)
    at_end = (st == Status.SPHERE) & (phi == dphi) & (phi > 0)
    assert at_end.sum() >= 20 and np.all(flagged[at_end])
    assert set(regime[flagged & ~at_end].tolist()) <= {"edge ulps"}
    fin = at_end & np.isfinite(r_sph)
    np.testing.assert_allclose(r_e[fin], r_sph[fin], rtol=1e-12)
    # (the sky at infinity: dr/dphi = r^2 sqrt(P) -> r^2 / b there, so a dphi 1e-15 short of
    # the end is at r ~ b / 1e-15)
    assert np.all(r_e[at_end & ~np.isfinite(r_sph)] > 1e12)


def test_radius_at_satisfies_the_orbit_equation():
    """u(phi) = 1/radius_at satisfies the orbit equation of the thesis (4.1), u'' + u = 3 R u^2/2,
    and its first integral (du/dphi)^2 = 1/b^2 - u^2 + R u^3 with b = r sin(alpha)/sqrt(h) (the
    canonic observer's impact parameter), by central differences at step s = 1e-3 on rays of
    every kind of orbit (outer region inward and outward, inner region, captured and
    escaping). Tolerances: the truncation s^2/12 |u''''| and s^2/6 |u'''| (u'''' and u''' from
    the equation itself, bounded here by 10 (1 + u)^3 on these rays with u <= 1.2) plus the
    rounding 4 eps u / s^2 and eps u / s of the differences."""
    s = 1e-3
    cases = [  # (r_obs, alpha, r_sphere): outer inward and outward, near critical, inner, capture
        (10.0, 0.6, 50.0), (10.0, 2.5, 50.0), (4.0, 1.2, 50.0), (1.3, 1.4, 50.0),
        (1.3, 2.0, 50.0), (30.0, 0.1, math.inf), (0.6, 2.0, 50.0), (3.0, 0.3, 2.0),
    ]  # fmt: skip
    for r_obs, alpha, r_sph in cases:
        h = 1.0 - 1.0 / r_obs
        st, dphi = reference.deflection(alpha, r_obs, r_sph)
        end = float(dphi) if st == Status.SPHERE else 1.5
        phi0 = np.linspace(2 * s, max(end - 2 * s, 3 * s), 150)  # 450 rays: the fixture's bucket
        grid = np.concatenate([phi0 - s, phi0, phi0 + s])
        r = reference.radius_at(np.full(grid.shape, alpha), grid, r_obs, r_sph)
        u = 1.0 / r
        um, u0, up = u[:150], u[150:300], u[300:]
        keep = np.isfinite(um) & np.isfinite(up)
        assert keep.sum() >= 110, (r_obs, alpha, r_sph)
        um, u0, up = um[keep], u0[keep], up[keep]
        big = 10.0 * (1.0 + np.abs(u0)) ** 3
        d2 = (up - 2 * u0 + um) / s**2
        tol2 = s**2 / 12 * big + 4 * EPS * np.abs(u0) / s**2 * 4
        assert np.all(np.abs(d2 + u0 - 1.5 * u0**2) <= tol2), (r_obs, alpha, r_sph)
        if h > 0:
            b = r_obs * math.sin(alpha) / math.sqrt(h)
            d1 = (up - um) / (2 * s)
            tol1 = 2 * np.abs(d1) * (s**2 / 6 * big) + (s**2 / 6 * big) ** 2 + 2 * EPS / s
            assert np.all(np.abs(d1**2 - (1 / b**2 - u0**2 + u0**3)) <= tol1), (r_obs, alpha)


def test_the_rays_ends():
    """phi = 0 is the observer; at the landing ray's dphi (deflection's) the radius is the
    sphere's; a captured ray ends at the horizon (r -> R as phi reaches its end)
    and a ray that escapes past a sphere inside it goes to infinity; beyond its end, NaN; a
    radial ray sweeps no angle."""
    alpha = np.array([0.7, 1.9, 2.9])
    st, dphi = reference.deflection(alpha, 4.0, 50.0)
    assert np.all(st == Status.SPHERE)
    assert np.all(reference.radius_at(alpha, 0.0, 4.0, 50.0) == 4.0)
    r_end = reference.radius_at(alpha, dphi, 4.0, 50.0)
    # (the sphere's radius to the swept angle's conditioning there: dr/r = r sqrt(P) ddphi,
    # ddphi ~ 1e-15 the elliptic dphi's own error, r sqrt(P) <= r / b ~ 20)
    np.testing.assert_allclose(r_end, 50.0, rtol=1e-12)
    assert np.all(np.isnan(reference.radius_at(alpha, dphi * (1 + 1e-9), 4.0, 50.0)))
    # captured: alpha = 0.1 from 4 R looks into the shadow (HOLE); its radius falls to R
    st, _ = reference.deflection(0.1, 4.0, 50.0)
    assert st == Status.HOLE
    phis = np.linspace(0.0, 0.5, 501)  # (501 and 400 rays: one compiled bucket, 512)
    rr = reference.radius_at(np.full(phis.shape, 0.1), phis, 4.0, 50.0)
    last = np.flatnonzero(np.isfinite(rr))[-1]
    assert 1.0 <= rr[last] < 1.0 + 0.05 and np.all(np.diff(rr[: last + 1]) < 0)
    # escape: from 30 R outward past a sphere at 2 R, r grows without bound
    st, _ = reference.deflection(2.5, 30.0, 2.0)
    assert st == Status.ESCAPE
    rr = reference.radius_at(np.full(400, 2.5), np.linspace(0, 0.7, 400), 30.0, 2.0)
    fin = rr[np.isfinite(rr)]
    assert fin[-1] > 1e3 and np.all(np.diff(fin) > 0)
    # radial
    assert reference.radius_at(0.0, 0.0, 4.0, 50.0) == 4.0
    assert np.isnan(reference.radius_at(0.0, 0.1, 4.0, 50.0))


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"phi": -0.1}, "phi must be finite and >= 0"),
        ({"phi": math.nan}, "phi must be finite and >= 0"),
        ({"alpha": 4.0}, "alpha must lie in"),
        ({"formulation": "rk4"}, "formulation must be 'elliptic' or 'mpmath'"),
        ({"digits": 8, "formulation": "mpmath"}, "digits must be an integer"),
    ],
)
def test_bad_input_names_the_value_and_the_rule(kw, match):
    args = {"alpha": 1.0, "phi": 0.5, "r_obs": 4.0, "r_sphere": 50.0}
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        reference.radius_at(**args)


def test_luminets_form_is_the_reference_radius():
    """Luminet 1979's eq. 13 (`reference._luminet.luminet_inverse_radius`: his Jacobi form about
    the negative root, by scipy's ellipkinc and ellipj, nothing of the suite's `analytic`)
    against `reference.radius_at` from a static observer at 1e9 M (its swept angle gamma -
    arcsin(b / r_obs) from infinity, exact to (b / r_obs)^3 ~ 1e-25), at 300 (b, gamma) with b
    in (1.02 b_c, 24 M), r <= 40 M: |r_L - r| within radius_uncertainty's bound plus Luminet's
    own rounding, 1/r = u1 + (u2 - u1) sn^2 with sn to 2 eps (1 + |z|) (scipy's, measured
    against mpmath) and each term to 4 eps: (u2 - u1) 4 eps (1 + |z|) + 4 eps (|u1| + u2 -
    u1), relative to 1/r."""
    from reference._luminet import luminet_inverse_radius, periastron

    eps = float(np.finfo(float).eps)
    rng = np.random.default_rng(79)
    bc = 3.0 * math.sqrt(3.0)
    b = rng.uniform(1.02 * bc, 24.0, 300)
    g = rng.uniform(0.05, 2 * math.pi, 300)
    u_l = np.array([luminet_inverse_radius(bi, gi) for bi, gi in zip(b, g, strict=True)])
    r_obs = 1e9
    alpha = np.arcsin(b * math.sqrt(1 - 2.0 / r_obs) / r_obs)
    phi = g - np.arcsin(b / r_obs)
    r = reference.radius_at(alpha, phi, r_obs, math.inf, R=2.0)
    ok = (u_l > 1 / 40) & np.isfinite(r)
    assert ok.sum() >= 100
    # (all 300 rays: the bound's program is then the 512-ray one of `canonic_set`, compiled
    # once in this file's process)
    bound = reference.radius_uncertainty(alpha, phi, r_obs, math.inf, R=2.0)[ok]
    P = np.array([periastron(bi) for bi in b[ok]])
    Q = np.sqrt((P - 2) * (P + 6))
    u1, du = -(Q - P + 2) / (4 * P), (Q - P + 6) / (4 * P)
    z = 0.5 * g[ok] * np.sqrt(Q / P) + 3.0  # + F(zeta, k) <= K(k) < 3 for these P
    e_l = du * 4 * eps * (1 + z) + 4 * eps * (np.abs(u1) + du)
    r_l = 1 / u_l[ok]
    err = np.abs(r_l - r[ok])
    assert np.all(err <= bound + e_l * r_l * r_l), np.max(err / (bound + e_l * r_l * r_l))
