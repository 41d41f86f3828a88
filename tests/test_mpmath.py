"""The arbitrary-precision formulation (`reference.deflection(..., formulation="mpmath")`)
against closed forms to at least 25 digits, and the float64 elliptic formulation against it
where the elliptic one used to fail: rays that start near the photon sphere."""

import math

import mpmath as mp
import numpy as np
import pytest

import reference
from reference import Status
from reference import _multiprecision as M

R = mp.mpf(1)
DPS = 45  # working digits of these tests; each closed form below loses at most a few


def _far(b):
    """(u0, v2) of an observer at r = 1e60 R on the ray of impact parameter b (its share of
    the sweep, ~ b u0 = 1e-60 b, is below every tolerance here)."""
    u0 = mp.mpf("1e-60")
    return u0, 1 / b**2 - u0**2 * (1 - R * u0)


def _full_pass(b):
    """Total swept angle of an inward ray from infinity back to infinity, by the mp path."""
    u0, v2 = _far(b)
    st, d = M.orbit_mp(u0, v2, mp.mpf(0), False, R)
    assert st == Status.SPHERE
    return d


@pytest.mark.parametrize("b", ["2.6", "3", "10", "1000", "1e6"])
def test_full_pass_equals_the_legendre_closed_form(b):
    """2 int_0^u2 du / sqrt(R (u - u1)(u2 - u)(u3 - u)) with the trigonometric roots
    u_k = (1 + 2 cos((t + 2 pi k)/3))/(3R), cos t = 1 - 2 (b_c/b)^2, and u = u2 - (u2 - u1)
    sin^2(theta): 4 F(theta0, -(u2 - u1)/(u3 - u2)) / sqrt(R (u3 - u2)), sin^2(theta0) =
    u2/(u2 - u1). Independent of the mp path (polyroots of the cubic around the observer,
    Carlson's R_F). Both at 45 digits: 30 asserted."""
    with mp.workdps(DPS):
        b = mp.mpf(b)
        bc = 3 * mp.sqrt(3) / 2 * R
        t = mp.acos(1 - 2 * (bc / b) ** 2)
        u1, u2, u3 = sorted((1 + 2 * mp.cos((t + 2 * mp.pi * k) / 3)) / (3 * R) for k in range(3))
        th0 = mp.asin(mp.sqrt(u2 / (u2 - u1)))
        exact = 4 / mp.sqrt(R * (u3 - u2)) * mp.ellipf(th0, -(u2 - u1) / (u3 - u2))
        assert abs(_full_pass(b) - exact) <= mp.mpf("1e-30") * exact


def test_weak_deflection_series_to_30_digits():
    """pi + deflection in m/b (m = R/2; Keeton & Petters 2005) through (m/b)^5 at b = 1e8 R:
    the omitted (m/b)^6 term, ~ 1e3 (m/b)^6 = 2e-47, is far below the 1e-35 asserted."""
    with mp.workdps(DPS):
        b = mp.mpf("1e8")
        e = R / 2 / b
        series = (
            mp.pi
            + 4 * e
            + 15 * mp.pi / 4 * e**2
            + mp.mpf(128) / 3 * e**3
            + 3465 * mp.pi / 64 * e**4
            + mp.mpf(3584) / 5 * e**5
        )
        assert abs(_full_pass(b) - series) < mp.mpf("1e-35")


def test_strong_deflection_limit_to_27_digits():
    """Near b_c the full pass is -ln(b/b_c - 1) + ln(216 (7 - 4 sqrt 3)) + O(eps ln eps)
    (Bozza 2002: a = 1, b = -pi + ln(216 (7 - 4 sqrt 3)) for the deflection); at eps = 1e-30
    the remainder is ~ eps ln eps ~ 7e-29, below the 1e-27 asserted (on a value of ~ 71).
    At 80 digits: the two turning points are sqrt(eps) = 1e-15 apart, so the working
    precision loses 15 digits to b (at 45 it would leave 30 - 15 = 15)."""
    with mp.workdps(80):
        eps = mp.mpf("1e-30")
        bc = 3 * mp.sqrt(3) / 2 * R
        limit = -mp.log(eps) + mp.log(216 * (7 - 4 * mp.sqrt(3)))
        assert abs(_full_pass(bc * (1 + eps)) - limit) < mp.mpf("1e-27")


def test_critical_impact_separates_sphere_from_hole():
    """b_c (1 +- 1e-35): the ray from far away turns back out (SPHERE at infinity) or falls
    through the photon sphere into the hole."""
    with mp.workdps(DPS):
        bc = 3 * mp.sqrt(3) / 2 * R
        for sign, want in ((1, Status.SPHERE), (-1, Status.HOLE)):
            u0, v2 = _far(bc * (1 + sign * mp.mpf("1e-35")))
            assert M.orbit_mp(u0, v2, mp.mpf(0), False, R)[0] == want


@pytest.mark.parametrize(
    "case",
    [
        # (u0, b, u_sphere, outward): complex roots inward to a sphere inside the observer;
        # inner region outward, turning at the apoapsis to a sphere inside; outer region
        # outward; inside the horizon.
        ("0.5", "2.0", "0.8", False),
        ("0.9", "3.0", "0.95", True),
        ("0.1", "4.0", "0.01", True),
        ("1.25", "1.0", "0.02", True),
    ],
)
def test_legs_equal_quadrature(case):
    """Carlson's R_F on each leg against tanh-sinh quadrature (mpmath.quad) of 1/sqrt(P(u)),
    or, on a leg from a turning point u_t, of 2 / sqrt(P(u_t + t^2)/t^2) in t = sqrt(u - u_t)
    (smooth: the endpoint's inverse square root is gone): 30 digits."""
    with mp.workdps(DPS):
        u0, b, u_s = (mp.mpf(v) for v in case[:3])
        outward = case[3]
        v2 = 1 / b**2 - u0**2 * (1 - R * u0)
        st, d = M.orbit_mp(u0, v2, u_s, outward, R)
        assert st == Status.SPHERE

        def P(u):
            return R * u**3 - u**2 + 1 / b**2

        if outward and u_s > u0:  # out to the apoapsis u3, then in to the sphere inside
            rts = mp.polyroots([1 / b**2, 0, -1, R], asc=True, extraprec=400)
            u1, u2, u3 = sorted(mp.re(r) for r in rts)

            def f(t):
                return 2 / mp.sqrt(R * (u3 + t**2 - u1) * (u3 + t**2 - u2))

            want = mp.quad(f, [0, mp.sqrt(u0 - u3)]) + mp.quad(f, [0, mp.sqrt(u_s - u3)])
        else:
            want = mp.quad(lambda u: 1 / mp.sqrt(P(u)), sorted([u0, u_s]))
        assert abs(d - want) <= mp.mpf("1e-30") * want


def test_mpmath_api_matches_the_elliptic_one_on_ordinary_rays():
    """Away from the photon sphere and the critical rays the float64 elliptic formulation is
    good to ~1e-14 rad (its inputs' rounding times a conditioning of order 1-10); statuses
    identical."""
    alpha = np.linspace(0.0, math.pi, 23)
    for observer, r_obs, r_start in (
        ("canonic", 4.0, None),
        ("rain", 0.6, None),
        ("fall", 2.0, 6.0),
    ):
        kw = {"observer": observer, "r_start": r_start}
        st_m, d_m = reference.deflection(alpha, r_obs, 50.0, formulation="mpmath", **kw)
        st_e, d_e = reference.deflection(alpha, r_obs, 50.0, **kw)
        np.testing.assert_array_equal(st_m, st_e)
        ok = st_e == Status.SPHERE
        assert ok.sum() > 5
        np.testing.assert_allclose(d_e[ok], d_m[ok], rtol=0, atol=1e-13)


def test_mpmath_digits_are_checked_and_converge():
    with pytest.raises(ValueError, match="digits must be an integer"):
        reference.deflection(1.0, 4.0, 50.0, formulation="mpmath", digits=8)
    with pytest.raises(ValueError, match="takes no config"):
        reference.deflection(
            1.0, 4.0, 50.0, formulation="mpmath", config=reference.ReferenceConfig()
        )
    a = np.array([math.pi / 2 + 1e-9, 1.0])
    d40 = reference.deflection(a, 1.5, 100.0, formulation="mpmath")[1]
    d80 = reference.deflection(a, 1.5, 100.0, formulation="mpmath", digits=80)[1]
    np.testing.assert_array_equal(d40, d80)  # 40 digits are already exact in float64


PHOTON_SPHERE_D = (1e-3, 1e-5, 1e-6, 1e-7, 1e-8, -1e-6, -1e-8)


def _conditioning(alpha, r_obs, r_sphere):
    """|d dphi / d alpha| * ulp(alpha): how far dphi moves when alpha moves by one ulp, the
    problem's own uncertainty for a float64 input (by a central difference at 60 digits)."""
    with mp.workdps(60):
        h = mp.mpf("1e-25")

        def f(a):
            E_o, u_r = M.observer_mp("canonic", mp.mpf(r_obs), None, R)
            k_r = -(E_o * mp.cos(a) + u_r)
            v0 = -k_r / (r_obs * mp.sin(a))
            return M.orbit_mp(1 / mp.mpf(r_obs), v0 * v0, 1 / mp.mpf(r_sphere), k_r >= 0, R)[1]

        a = mp.mpf(alpha)
        return float(abs(f(a + h) - f(a - h)) / (2 * h)) * math.ulp(alpha)


@pytest.mark.slow  # 33-43 s of mpmath; CI's 12-minute aim (docs/testing.md)
def test_elliptic_is_right_at_the_photon_sphere():
    """Canonic observer at r = 1.5 R, sphere at 100 R, alpha = pi/2 + d (issue 17's table):
    the elliptic formulation within 10x the problem's conditioning or 1e-12 rad, whichever is
    larger, and within its own reported bound (`reference.uncertainty`). (Before its stable
    form it erred by 1.5e-4 at d = 1e-6 and 0.66 rad at 1e-8.)"""
    a = math.pi / 2 + np.array(PHOTON_SPHERE_D)
    st_m, d_m = reference.deflection(a, 1.5, 100.0, formulation="mpmath")
    st_e, d_e = reference.deflection(a, 1.5, 100.0)
    reported = reference.uncertainty(a, 1.5, 100.0)
    np.testing.assert_array_equal(st_e, st_m)
    for i, alpha in enumerate(a):
        if st_m[i] != Status.SPHERE:
            continue
        bound = max(10 * _conditioning(alpha, 1.5, 100.0), 1e-12)  # the criterion
        err = abs(d_e[i] - d_m[i])
        assert err <= bound, (PHOTON_SPHERE_D[i], d_e[i] - d_m[i], bound)
        assert err <= reported[i], (PHOTON_SPHERE_D[i], d_e[i] - d_m[i], reported[i])
