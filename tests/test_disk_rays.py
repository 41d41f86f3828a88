"""`fastpath.radius_at`, the per-ray form of the sigma family's disk table (issue 33: the
crossing set), against `reference.radius_at` (the elliptic solution, certified against mpmath
by tests/test_radius.py) on rays of every radial observer kind, outside and inside the
horizon, the sky sphere near and at infinity; and what it declines."""

import math

import numpy as np
import pytest

import fastpath
import reference

# (r_obs, r_sphere, observer, r_start): outside, near the photon sphere with the sky at
# infinity, inside the horizon, falling from rest
VIEWS = [(10.0, 1000.0, "canonic", None), (6.0, math.inf, "canonic", None),
         (0.5, 100.0, "rain", None), (20.0, 100.0, "fall", 40.0)]  # fmt: skip
DELTA = 1e-3  # rad: rows this close to their ray's end are left out of the end's comparison


def _rays(n=300, seed=33):
    rng = np.random.default_rng(seed)
    alpha = rng.uniform(0.02, math.pi - 0.02, n)
    phi0 = rng.uniform(0.0, math.pi, n)
    k = rng.integers(0, 3, n)
    return alpha, phi0 + k * math.pi, k


# sigma-f64 in make test-all only (55 s here, a quarter of it its 8192-node tables' compile):
# the f64 table is read by the same code as the float32 one, and the f64 disk table itself is
# held to its targets in make test by tests/test_disk.py (the m87 view, every crossing)
@pytest.mark.parametrize("name", [pytest.param("sigma-f64", marks=pytest.mark.slow), "sigma"])
def test_radius_at_reads_the_renders_table_to_its_targets(name):
    """The rays' radii at phi = phi_0 + k pi (the crossings of some plane through the
    observer) to the bounds the disk render is held to (tests/test_disk.py,
    `_sigma_crossings_agree`: the same table read the same way, so the same targets):
    sigma-f64 median |dr|/r <= 1e-9 and <= 1e-7 each where a disk can lie (1.5 R <= r <=
    1000 R: r = 1 / (u_obs + x), so x's error counts as |dx| r, and far out, r = 6,285 R on
    the view with the sky at infinity, it measured 1.9e-7); sigma (float32) per k median <=
    1e-6 e^(pi k), p99 <= 1e-4 e^(pi k) (the pixel's float32 sigma amplified by the photon
    ring's demagnification, e^pi per half winding). Inside the horizon (the rain observer at
    0.5 R) the stencils straddle the nodes without a photon (z = 1/b^2 < 0) beside the rays
    of E near 0, as the render's fall-inside view does: sigma-f64 measured max 8.3e-7 (held to
    the render's 1e-4 there) and median 4.1e-9 (held to 1e-8); float32 misses issue 33's
    targets there (on the 11 rows of k = 0 within 1.5-1000 R: median 1.1e-5, max 2.4e-4), a
    shortfall recorded in docs/performance.md, and is held to the conformance set's "shader"
    tier (1e-3, the published shaders' accuracy). Whether
    the ray has ended before phi: the same as the reference's, except within DELTA of the
    end (the table carries each node's end angle, read linearly between nodes: an error far
    below 1e-3 rad off the critical band, measured 0 mismatches on these rays)."""
    alpha, phi, k = _rays()
    for r_obs, r_sph, kind, rst in VIEWS:
        ref = reference.radius_at(alpha, phi, r_obs, r_sph, observer=kind, r_start=rst)
        got = fastpath.radius_at(alpha, phi, r_obs, r_sph, config=name, observer=kind,
                                 r_start=rst)  # fmt: skip
        kw = {"observer": kind, "r_start": rst}
        lo, hi = (reference.radius_at(alpha, np.maximum(phi + s, 0.0), r_obs, r_sph, **kw)
                  for s in (-DELTA, DELTA))  # fmt: skip
        clear = np.isfinite(lo) == np.isfinite(hi)
        view = (r_obs, r_sph, kind)
        assert np.array_equal(np.isfinite(ref)[clear], np.isfinite(got)[clear]), view
        both = np.isfinite(ref) & np.isfinite(got)
        assert both.sum() >= 20, view
        rel = np.abs(got[both] / ref[both] - 1.0)
        disk = (ref[both] >= 1.5) & (ref[both] <= 1000.0)
        inside = r_obs < 1.0
        if name == "sigma-f64":
            assert np.median(rel) <= (1e-8 if inside else 1e-9), (view, np.median(rel))
            assert rel[disk].max() <= (1e-4 if inside else 1e-7), (view, rel[disk].max())
        elif inside:
            assert rel[disk].max() <= 1e-3, (view, rel[disk].max())
        else:
            for kk in range(3):
                m = disk & (k[both] == kk)
                if m.sum() >= 5:
                    amp = math.exp(math.pi * kk)
                    assert np.median(rel[m]) <= 1e-6 * amp, (view, kk)
                    assert np.percentile(rel[m], 99) <= 1e-4 * amp, (view, kk)


def test_radius_at_declines_with_the_reason():
    with pytest.raises(ValueError, match="psi table holds one number per viewing angle"):
        fastpath.radius_at(1.0, 1.0, 10.0, 1000.0, config="thesis")
    with pytest.raises(ValueError, match="per pixel"):
        fastpath.radius_at(1.0, 1.0, 10.0, 1000.0, config="exact")
    with pytest.raises(ValueError, match=r"phi must lie in \[0, 3 pi\)"):
        fastpath.radius_at(1.0, 3 * math.pi, 10.0, 1000.0, config="sigma")
    with pytest.raises(ValueError, match=r"alpha must lie in \[0, pi\]"):
        fastpath.radius_at(4.0, 1.0, 10.0, 1000.0, config="sigma")


def test_a_call_builds_one_table_per_observer():
    """Rays of one observer and sphere share one table: r_start is NaN for the observers
    without one, and NaN keys are never equal in np.unique (one table per ray before;
    `fastpath._per_ray._observer_groups`)."""
    from fastpath._per_ray import _observer_groups

    ro = np.array([10.0, 10.0, 10.0, 20.0])
    rst = np.array([np.nan, np.nan, np.nan, 40.0])
    uniq, inv = _observer_groups(ro, np.full(4, 100.0), rst)
    assert len(uniq) == 2 and inv.tolist() == [0, 0, 0, 1]
    assert np.isnan(uniq[0, 2]) and uniq[1, 2] == 40.0
