"""Certification of the reference's per-ray error bound (issue 17): on >= 10^4 rays across every
regime a scene can put an observer in, the elliptic formulation's dphi against the mpmath
formulation (40 digits: exact in float64 here), with `reference.uncertainty` covering the
actual error on every ray, and informative. `make stress` runs five times as many rays."""

import math
import os

import numpy as np
import pytest

import reference
from reference import Status

BC = 1.5 * math.sqrt(3.0)
SCALE = 5 if os.environ.get("HYPOTHESIS_PROFILE") == "stress" else 1


def _observer(kind, r, r_start):
    """(E_o, u_r) of the radial observer (docs/physics.md §2)."""
    h = 1 - 1 / r
    if kind == "canonic":
        return (math.sqrt(h), 0.0) if h > 0 else (0.0, -math.sqrt(-h))
    if kind == "rain":
        return 1.0, -math.sqrt(1 / r)
    return math.sqrt(1 - 1 / r_start), -math.sqrt(max(1 / r - 1 / r_start, 0.0))


def _bisect(g, lo, hi):
    """A root of g in [lo, hi] (g(lo), g(hi) of opposite signs or zero), to float64's ulp."""
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if (g(mid) > 0) == (g(lo) > 0):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _critical_alphas(kind, r, r_start):
    """The directions alpha in [0, pi] of the shadow's edge (b = b_c) seen by a radial observer
    at r, from g(alpha) = r sin(alpha) - b_c |E_o + u_r cos(alpha)| = 0 (b = r sin(alpha) / |E|,
    E = E_o + u_r cos(alpha)). Outside the horizon b is largest, r / sqrt(h) >= b_c, at the
    tangent direction cos(alpha_t) = -u_r / E_o (k_r = 0), so there is one edge on each side
    of it, merging into alpha_t at r = 1.5 R (the circular orbit: b = b_c - O(d^2) there);
    inside, the sign changes of g on a grid, refined."""
    E_o, u_r = _observer(kind, r, r_start)

    def g(a):
        return r * math.sin(a) - BC * abs(E_o + u_r * math.cos(a))

    if r > 1 and abs(u_r) < E_o:
        a_t = math.acos(-u_r / E_o)
        if g(a_t) <= 0:  # r = 1.5 R (to rounding): the edges merge into the tangent
            return [a_t]
        return [_bisect(g, 0.0, a_t), _bisect(g, a_t, math.pi)]
    grid = np.linspace(0.0, math.pi, 2001)
    vals = np.array([g(a) for a in grid])
    idx = np.flatnonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))
    return [_bisect(g, grid[i], grid[i + 1]) for i in idx]


def _rays(rng, n):
    """[(regime, observer, r_start, r_obs, r_sphere, alpha array)], about n rays in all."""
    out = []

    def near(kind, r, r_start, count):
        """count rays 1e-1 ... 1e-12 either side of the shadow's edges, and count/3 anywhere."""
        edges = _critical_alphas(kind, r, r_start)
        assert edges or r < 1, (kind, r)  # outside the horizon an edge always exists
        if not edges:
            return rng.uniform(0, math.pi, count)
        a_c = rng.choice(edges, count)
        off = 10.0 ** -rng.uniform(1, 12, count) * rng.choice([-1, 1], count)
        return np.clip(np.concatenate([a_c + off, rng.uniform(0, math.pi, count // 3)]), 0, math.pi)

    k = max(1, n // 10_000)
    for r in (1e2, 1e3, 1e4, 1e5, 1e6, 1e7):  # far observers, spheres at infinity and inside
        for rs in (math.inf, r / 2):
            out.append(("far", "canonic", None, r, rs, near("canonic", r, None, 90 * k)))
    ps = [1.5] + [1.5 * (1 + s * 10.0**-j) for j in range(1, 13) for s in (1, -1)]
    for kind, r_start in (("canonic", None), ("rain", None), ("fall", 10.0)):
        for r in ps:  # the photon sphere, exactly and 1e-1 ... 1e-12 either side
            out.append(("photon sphere", kind, r_start, r, 100.0, near(kind, r, r_start, 24 * k)))
    hz = [1 + s * 10.0**-j for j in range(1, 13) for s in (1, -1)]
    for kind, r_start, radii in (("canonic", None, hz), ("rain", None, hz + [1.0])):
        for r in radii:  # both sides of the horizon, to 1e-12
            out.append(("horizon", kind, r_start, r, 50.0, near(kind, r, r_start, 27 * k)))
    for r in [1 + 10.0**-j for j in range(1, 13)] + [1.0] + [1 - 10.0**-j for j in (1, 6, 12)]:
        out.append(("horizon", "fall", 3.0, r, 50.0, near("fall", r, 3.0, 27 * k)))
    for kind, r_start in (("canonic", None), ("rain", None), ("fall", 2.0)):
        for r in (0.9, 0.5, 0.1, 0.01, 1e-3):  # the interior, to 1e-3 R: every fate
            out.append(("interior", kind, r_start, r, 50.0, rng.uniform(0, math.pi, 60 * k)))
    for kind in ("canonic", "rain"):
        for r in (2.0, 3.0, 4.0, 6.0, 10.0, 100.0):  # grazing the shadow's edge, to 1e-12
            a_c = np.resize(_critical_alphas(kind, r, None), 40 * k)
            off = 10.0 ** -np.linspace(3, 12, 40 * k) * np.resize([1, 1, -1, -1], 40 * k)
            out.append(("grazing", kind, None, r, 50.0, np.clip(a_c + off, 0, math.pi)))
    for kind, r_start in (("canonic", None), ("rain", None), ("fall", 2e3)):
        for r in (1.2, 2.0, 4.0, 10.0, 1e3):  # rays that start at their turning point (k_r = 0)
            E_o, u_r = _observer(kind, r, r_start)
            a_t = math.acos(-u_r / E_o)  # k_r = -(E_o cos(alpha) + u_r) = 0
            off = 10.0 ** -np.linspace(2, 15, 13 * k) * np.resize([1, -1], 13 * k)
            alpha = np.clip(np.concatenate([[a_t], a_t + off]), 0, math.pi)
            out.append(("turning point", kind, r_start, r, 50.0, alpha))
    for j in range(40):  # ordinary rays anywhere, spheres inside and outside the observer
        r = 10.0 ** rng.uniform(-3, 7)
        rs = float(rng.choice([math.inf, 1.0 + 10.0 ** rng.uniform(-2, 7)]))
        if abs(rs - r) < 1e-3 * r:
            rs = math.inf
        kind = ["canonic", "rain", "fall"][j % 3]
        if kind == "canonic" and r == 1.0:
            r = 1.01
        r_start = max(2.0 * r, 1.5) if kind == "fall" else None
        out.append(("ordinary", kind, r_start, r, rs, rng.uniform(0, math.pi, 75 * k)))
    return out


@pytest.fixture(scope="module")
def certified(stress_log):
    rng = np.random.default_rng(17)
    groups = _rays(rng, 10_000 * SCALE)
    rows = []
    # One call per observer kind (r_obs, r_sphere and r_start broadcast per ray): one compile.
    for kind in ("canonic", "rain", "fall"):
        mine = [g for g in groups if g[1] == kind]
        alpha = np.concatenate([g[5] for g in mine])
        r = np.concatenate([np.full(len(g[5]), g[3]) for g in mine])
        rs = np.concatenate([np.full(len(g[5]), g[4]) for g in mine])
        r_start = (
            np.concatenate([np.full(len(g[5]), g[2]) for g in mine]) if kind == "fall" else None
        )
        kw = {"observer": kind, "r_start": r_start}
        st_e, d_e = reference.deflection(alpha, r, rs, **kw)
        bound = reference.uncertainty(alpha, r, rs, **kw)
        st_m, d_m = reference.deflection(alpha, r, rs, formulation="mpmath", **kw)
        regime = np.concatenate([[g[0]] * len(g[5]) for g in mine])
        rows.append((regime, alpha, st_e, d_e, bound, st_m, d_m))
    regime, st_e, d_e, bound, st_m, d_m = (
        np.concatenate([g[i] for g in rows]) for i in (0, 2, 3, 4, 5, 6)
    )
    regimes = sorted(set(regime.tolist()))
    ok = (st_e == Status.SPHERE) & (st_m == Status.SPHERE)
    err = np.abs(d_e - d_m)
    # The smallest error float64 can show: half an ulp of the exact dphi, rounded once.
    resolvable = np.maximum(np.maximum(err, 0.5 * np.spacing(np.abs(d_m))), 1e-300)
    ratio = bound[ok] / resolvable[ok]
    summary = {
        "rays": int(st_e.size),
        "regimes": {g: int(np.sum(regime == g)) for g in regimes},
        "sphere_rays": int(ok.sum()),
        "fates": {s.name: int(np.sum(st_m == s)) for s in Status},
        "status_mismatches": int(np.sum(st_e != st_m)),
        "worst_error_over_bound": float(np.max(err[ok] / np.maximum(bound[ok], 1e-300))),
        "median_bound_over_error": float(np.median(ratio)),
        "max_error_rad": float(err[ok].max()),
        "max_bound_below_4pi_rad": float(bound[ok & (np.abs(d_m) < 4 * math.pi)].max()),
    }
    stress_log.append(("certification of reference.uncertainty", summary))
    return summary, ok, err, bound, d_m, st_e, st_m


def test_certification_covers_every_regime(certified):
    summary, *_ = certified
    assert summary["rays"] >= 10_000 * SCALE
    assert set(summary["regimes"]) == {
        "far", "photon sphere", "horizon", "interior", "grazing", "turning point", "ordinary"
    }  # fmt: skip
    for fate in ("SPHERE", "HOLE", "OTHER_UNIVERSE", "ESCAPE"):
        assert summary["fates"][fate] > 0, fate


def test_elliptic_statuses_equal_the_exact_ones(certified):
    summary, *_ = certified
    assert summary["status_mismatches"] == 0, summary


def test_bound_covers_the_actual_error_on_every_ray(certified):
    summary, ok, err, bound, *_ = certified
    assert np.all(err[ok] <= bound[ok]), summary


def test_bound_is_informative(certified):
    """Within 100x of the actual error in median (the actual error counted at no less than
    what float64 can show, half an ulp of dphi), and below 1e-9 rad wherever dphi < 4 pi."""
    summary, ok, err, bound, d_m, *_ = certified
    assert summary["median_bound_over_error"] <= 100.0, summary
    assert summary["max_bound_below_4pi_rad"] < 1e-9, summary
