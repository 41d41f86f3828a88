"""Luminet 1979's isoradials (A&A 75, 228): where a far observer at inclination theta_0 sees the
circle r of a thin equatorial disk, in its direct image (n = 0) and its secondary image
(n = 1), drawn by the reference (`reference.radius_at`) beside Luminet's own closed form.
docs/physics.md §19. G = c = 1; lengths here in units of M (R = 2M).

Luminet's form (his eq. 13, with his P, Q, k and zeta_inf): a ray from infinity with
periastron P (b^2 = P^3 / (P - 2M)) has, after sweeping gamma from infinity,

    1/r = -(Q - P + 2M)/(4MP) + (Q - P + 6M)/(4MP) sn^2(gamma/2 sqrt(Q/P) + F(zeta_inf, k), k),

Q^2 = (P - 2M)(P + 6M), k^2 = (Q - P + 6M)/(2Q), sin^2 zeta_inf = (Q - P + 2M)/(Q - P + 6M):
the Jacobi form about the negative root u_1 (here from scipy's ellipkinc and ellipj, nothing
of the suite's `analytic`). It needs a periastron, b > b_c = 3 sqrt 3 M: the parts of the
direct images in front of the shadow (b < b_c, rays that cross the disk and fall in) are the
reference's alone.

The image plane: polar angle alpha measured as Luminet does, from the image's bottom (the
projected near side of the disk's axis), radius b. The ray at alpha lies in the plane of the
line of sight and the image direction; it meets z = 0 after sweeping gamma_0 from infinity,
cos gamma_0 = cos alpha / sqrt(cos^2 alpha + cot^2 theta_0) (Luminet's eq. 10; gamma_0 in
(0, pi)), and again at gamma_0 + pi (the secondary image: Luminet's 2 pi - gamma of the ray
on the other side, alpha + pi). The reference's observer is a static one at r_obs = 1e9 M,
where its swept angle from the observer is gamma - arcsin(b / r_obs) (the incoming leg from
infinity, exact to (b / r_obs)^3) and its direction sin alpha_obs = b sqrt(1 - 2M/r_obs) /
r_obs."""

import math

import numpy as np
from scipy.optimize import brentq
from scipy.special import ellipj, ellipkinc

from ._radius import radius_at

R_OBS_M = 1e9  # the reference's far observer (units of M)
B_C = 3.0 * math.sqrt(3.0)  # in M


def periastron(b, M=1.0):
    """Luminet's P for impact parameter b > b_c: the largest root of P^3 - b^2 (P - 2M) = 0
    (P in (3M, b])."""
    return brentq(lambda P: P**3 - b * b * (P - 2.0 * M), 3.0 * M, b, xtol=1e-15 * b,
                  rtol=8.9e-16, maxiter=200)  # fmt: skip


def luminet_inverse_radius(b, gamma, M=1.0):
    """1/r (float) of the ray with impact parameter b > b_c after sweeping gamma from infinity,
    by Luminet's eq. 13 (module docstring)."""
    if not b > B_C * M:
        raise ValueError(f"Luminet's form needs a periastron, b > 3 sqrt 3 M = {B_C * M}; "
                         f"got b = {b}.")  # fmt: skip
    P = periastron(b, M)
    Q = math.sqrt((P - 2.0 * M) * (P + 6.0 * M))
    m = (Q - P + 6.0 * M) / (2.0 * Q)
    zeta = math.asin(math.sqrt((Q - P + 2.0 * M) / (Q - P + 6.0 * M)))
    sn = ellipj(0.5 * gamma * math.sqrt(Q / P) + ellipkinc(zeta, m), m)[0]
    return (-(Q - P + 2.0 * M) + (Q - P + 6.0 * M) * sn * sn) / (4.0 * M * P)


def crossing_angle(alpha, inclination):
    """gamma_0 in (0, pi): the swept angle from infinity at which the ray seen at image angle
    alpha (from the bottom, rad) meets the disk's plane, for an observer at `inclination` (rad,
    from the disk's axis; Luminet's eq. 10)."""
    c = np.cos(alpha)
    return np.arccos(c / np.sqrt(c * c + 1.0 / np.tan(inclination) ** 2))


def _radius_ours(b, gamma):
    """r (M) of the reference's ray with impact parameter b (M) after sweeping gamma from
    infinity (NaN where it has ended first): radius_at from the static observer at R_OBS_M."""
    R, r_obs = 2.0, R_OBS_M  # radius_at with R = 2 (= 2M): its lengths are in M
    alpha_obs = np.arcsin(b * math.sqrt(1.0 - R / r_obs) / r_obs)
    phi = gamma - np.arcsin(b / r_obs)
    return radius_at(alpha_obs, np.maximum(phi, 0.0), r_obs, np.inf, R=R)


def isoradials(radii=(6.0, 10.0, 20.0, 30.0), inclination_deg=80.0, n_alpha=181,
               b_max=60.0, n_b=1200, bisections=50) -> dict:  # fmt: skip
    """The isoradials of the circles `radii` (M) for a far observer at inclination_deg, in the
    direct (n = 0) and secondary (n = 1) images: per n and r, the image radius b (M) at each of
    n_alpha image angles alpha in [0, 2 pi] by the reference (the outermost b in (0, b_max]
    where its ray's crossing n lies at r: a scan of n_b impact parameters, then bisection to
    float64's resolution in b) and by Luminet's eq. 13 where b > b_c (Brent's method in the
    same bracket; NaN elsewhere), and their largest difference. Returns {"alpha", "curves":
    [{"n", "r", "b_ours", "b_luminet"}], "max_abs_db", "inclination_deg"}."""
    inc = math.radians(inclination_deg)
    alpha = np.linspace(0.0, 2.0 * math.pi, n_alpha)
    gamma0 = crossing_angle(alpha, inc)
    # impact parameters scanned: dense about b_c, where the secondary images live
    bs = np.unique(np.concatenate([np.linspace(0.05, b_max, n_b),
                                   B_C + np.geomspace(1e-9, 3.0, n_b // 2),
                                   B_C - np.geomspace(1e-9, 3.0, n_b // 2)]))  # fmt: skip
    # brackets of every curve's b at every angle, from the scan; then one bisection for all
    keys, lo, hi, gam = [], [], [], []
    for n in (0, 1):
        g_n = gamma0 + n * math.pi
        G, B = np.meshgrid(g_n, bs, indexing="ij")
        rr = _radius_ours(B.ravel(), G.ravel()).reshape(G.shape)
        for r in radii:
            f = np.where(np.isfinite(rr), rr - r, -1.0)  # ended first: inside the circle
            for i in range(n_alpha):
                s = np.flatnonzero((f[i, :-1] < 0) & (f[i, 1:] >= 0))
                if s.size:  # the outermost crossing of the circle in b
                    keys.append((n, float(r), i))
                    lo.append(bs[s[-1]])
                    hi.append(bs[s[-1] + 1])
                    gam.append(g_n[i])
    a, c, gam = np.array(lo), np.array(hi), np.array(gam)
    target = np.array([k[1] for k in keys])
    for _ in range(bisections):
        mid = 0.5 * (a + c)
        inside = ~(_radius_ours(mid, gam) >= target)  # NaN (ended) counts as inside
        a, c = np.where(inside, mid, a), np.where(inside, c, mid)
    found = {k: (0.5 * (a[m] + c[m]), lo[m], hi[m], gam[m]) for m, k in enumerate(keys)}
    curves = []
    worst = 0.0
    for n in (0, 1):
        for r in radii:
            b_ours = np.full(n_alpha, np.nan)
            b_lum = np.full(n_alpha, np.nan)
            for i in range(n_alpha):
                if (n, float(r), i) not in found:
                    continue
                b_ours[i], lo_i, hi_i, g_i = found[(n, float(r), i)]
                lo_i = max(lo_i, B_C * (1.0 + 1e-12))
                if hi_i <= lo_i:
                    continue

                def h(b, g_i=g_i, r=r):
                    return 1.0 / luminet_inverse_radius(b, g_i) - r

                if h(lo_i) < 0 <= h(hi_i):
                    b_lum[i] = brentq(h, lo_i, hi_i, xtol=1e-14, rtol=8.9e-16, maxiter=200)
            both = np.isfinite(b_ours) & np.isfinite(b_lum)
            if both.any():
                worst = max(worst, float(np.max(np.abs(b_ours[both] - b_lum[both]))))
            curves.append({"n": n, "r": float(r), "b_ours": b_ours, "b_luminet": b_lum})
    return {"alpha": alpha, "curves": curves, "max_abs_db": worst,
            "inclination_deg": float(inclination_deg)}  # fmt: skip
