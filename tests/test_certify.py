"""Certification of the reference's per-ray error bound (issue 17): on >= 10^4 rays across every
regime a scene can put an observer in (`benchmarks._rayset.rays_v2`: static observers near the
hole with the sky at infinity and rays within 4 ulps of the shadow's edge among them), the
elliptic formulation's dphi against the mpmath formulation (40 digits: exact in float64
here), with `reference.uncertainty` covering the actual error on every ray, saying inf on
every ray whose fate float64 decided otherwise than the exact solution, and informative.
`make stress` runs five times as many rays; `make test` (CI) a fifth (FRACTION below)."""

import math
import os

import numpy as np
import pytest

import reference
from benchmarks._rayset import rays_v2
from reference import Status

SCALE = 5 if os.environ.get("HYPOTHESIS_PROFILE") == "stress" else 1
# `make test` (CI) certifies a fifth of the set, every group of every regime still present
# (the edge-ulps regime whole): CERTIFY_FRACTION=0.2, 2,875 rays, to keep CI near its
# 12-minute aim; `make test-all` runs the >= 10^4 rays issue 17 asks for and `make stress`
# five times as many (docs/testing.md).
FRACTION = float(os.environ.get("CERTIFY_FRACTION", "1"))


@pytest.fixture(scope="module")
def certified(stress_log):
    rng = np.random.default_rng(17)
    groups = rays_v2(rng, 10_000 * SCALE, FRACTION)
    rows = []
    # One call per observer kind (r_obs, r_sphere and r_start broadcast per ray): one compile.
    for kind in ("canonic", "rain", "fall"):
        mine = [g for g in groups if g[1] == kind]
        alpha = np.concatenate([g[5] for g in mine])
        r = np.concatenate([np.full(len(g[5]), g[3]) for g in mine])
        r_sph = np.concatenate([np.full(len(g[5]), g[4]) for g in mine])
        r_start = (
            np.concatenate([np.full(len(g[5]), g[2]) for g in mine]) if kind == "fall" else None
        )
        kw = {"observer": kind, "r_start": r_start}
        st_e, d_e = reference.deflection(alpha, r, r_sph, **kw)
        bound = reference.uncertainty(alpha, r, r_sph, **kw)
        st_m, d_m = reference.deflection(alpha, r, r_sph, formulation="mpmath", **kw)
        regime = np.concatenate([[g[0]] * len(g[5]) for g in mine])
        rows.append((regime, alpha, st_e, d_e, bound, st_m, d_m))
    regime, st_e, d_e, bound, st_m, d_m = (
        np.concatenate([g[i] for g in rows]) for i in (0, 2, 3, 4, 5, 6)
    )
    regimes = sorted(set(regime.tolist()))
    unsure = ~np.isfinite(bound)  # the fate itself not certain (reference.uncertainty)
    ok = (st_e == Status.SPHERE) & (st_m == Status.SPHERE) & ~unsure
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
        "status_mismatches_certain": int(np.sum((st_e != st_m) & ~unsure)),
        "fate_uncertain": {g: int(np.sum(unsure & (regime == g))) for g in regimes},
        "worst_error_over_bound": float(np.max(err[ok] / np.maximum(bound[ok], 1e-300))),
        "median_bound_over_error": float(np.median(ratio)),
        "max_error_rad": float(err[ok].max()),
        "max_bound_below_4pi_rad": float(bound[ok & (np.abs(d_m) < 4 * math.pi)].max()),
    }
    stress_log.append(("certification of reference.uncertainty", summary))
    return summary, ok, err, bound, d_m, st_e, st_m, regime


def test_certification_covers_every_regime(certified):
    summary, *_ = certified
    assert summary["rays"] >= 10_000 * SCALE * FRACTION
    assert set(summary["regimes"]) == {
        "far", "photon sphere", "horizon", "interior", "grazing", "turning point", "ordinary",
        "static, sky at inf", "edge ulps",
    }  # fmt: skip
    for fate in ("SPHERE", "HOLE", "OTHER_UNIVERSE", "ESCAPE"):
        assert summary["fates"][fate] > 0, fate


def test_elliptic_statuses_equal_the_exact_ones_where_the_bound_says_certain(certified):
    """Every status the elliptic path gets wrong is one whose bound is inf (its fate decided
    by rounding, `reference.uncertainty`); the rays 4 ulps from the edge do make it choose
    wrongly (issue 30: a canonic observer at 1.2 R, alpha the double nearest the critical
    angle, HOLE where mpmath says SPHERE), and the flag is informative: it is raised only in
    the "edge ulps" regime, whose rays lie within 4 ulps of the critical direction (the others
    come no closer than 1e-12 rad, 10^4 ulps of b)."""
    summary, *_ = certified
    assert summary["status_mismatches_certain"] == 0, summary
    assert summary["status_mismatches"] > 0, summary  # the regime does probe the edge
    flagged = {g: n for g, n in summary["fate_uncertain"].items() if n}
    assert set(flagged) == {"edge ulps"}, flagged


def test_bound_covers_the_actual_error_on_every_ray(certified):
    summary, ok, err, bound, *_ = certified
    assert np.all(err[ok] <= bound[ok]), summary


def test_bound_is_informative(certified):
    """Within 100x of the actual error in median (the actual error counted at no less than
    what float64 can show, half an ulp of dphi), and below 1e-9 rad wherever dphi < 4 pi."""
    summary, ok, err, bound, d_m, *_ = certified
    assert summary["median_bound_over_error"] <= 100.0, summary
    assert summary["max_bound_below_4pi_rad"] < 1e-9, summary


@pytest.mark.slow
def test_radius_bound_certified_on_every_regime(stress_log):
    """`reference.radius_uncertainty` covers |radius_at - mpmath| on >= 10^4 rays (make
    stress: 5x) of canonic, rain and fall observers across every regime of `rays_v2` (the
    photon sphere, within 1e-12 and 4 ulps of the critical ray, both sides of the horizon,
    far observers, spheres inside and outside), each at one swept angle: within its landing
    ray's dphi (and 2 % beyond, where the answer is NaN), anywhere in [0, 2 pi] for captured
    and escaping rays. Flagged (inf) rays are counted, never compared; every other ray must
    lie within its bound."""
    rng = np.random.default_rng(31)
    summary = {}
    every = rays_v2(rng, 10_000 * SCALE)
    assert sum(len(g[5]) for g in every) >= 10_000 * SCALE
    for kind in ("canonic", "rain", "fall"):
        groups = [g for g in every if g[1] == kind]
        alpha = np.concatenate([g[5] for g in groups])
        r = np.concatenate([np.full(len(g[5]), g[3]) for g in groups])
        r_sph = np.concatenate([np.full(len(g[5]), g[4]) for g in groups])
        r_start = (
            np.concatenate([np.full(len(g[5]), g[2]) for g in groups]) if kind == "fall" else None
        )
        regime = np.concatenate([[g[0]] * len(g[5]) for g in groups])
        kw = {"observer": kind, "r_start": r_start}
        st, dphi = reference.deflection(alpha, r, r_sph, **kw)
        frac = rng.uniform(0.0, 1.02, st.size)
        phi = np.where(st == Status.SPHERE, frac * dphi, rng.uniform(0.0, 2 * math.pi, st.size))
        r_e = reference.radius_at(alpha, phi, r, r_sph, **kw)
        bound = reference.radius_uncertainty(alpha, phi, r, r_sph, **kw)
        r_m = reference.radius_at(alpha, phi, r, r_sph, formulation="mpmath", **kw)
        flagged = np.isinf(bound)
        nan_mismatch = (np.isnan(r_e) != np.isnan(r_m)) & ~flagged
        ok = np.isfinite(r_e) & np.isfinite(r_m) & np.isfinite(bound) & (phi > 0)
        err = np.maximum(np.abs(r_e - r_m) - 0.5 * np.spacing(np.abs(r_m)), 0.0)
        ratio = err[ok] / bound[ok]
        summary[kind] = {
            "rays": int(st.size),
            "regimes": {g: int(np.sum(regime == g)) for g in sorted(set(regime.tolist()))},
            "compared": int(ok.sum()),
            "flagged": {
                g: int(np.sum(flagged & (regime == g)))
                for g in sorted(set(regime[flagged].tolist()))
            },  # fmt: skip
            "nan_mismatch_unflagged": int(nan_mismatch.sum()),
            "worst_error_over_bound": float(ratio.max()),
            "median_bound_over_r": float(np.median(bound[ok] / np.abs(r_m[ok]))),
            "max_relative_error": float(np.max(np.abs(r_e - r_m)[ok] / np.abs(r_m[ok]))),
        }
        assert nan_mismatch.sum() == 0, kind
        assert ratio.max() <= 1.0, (kind, ratio.max())
    stress_log.append(("certification of reference.radius_uncertainty", summary))
