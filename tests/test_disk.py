"""The thin disk (issue 31, parts 1 and 3): the [disk] table's rules, the Page-Thorne flux
against values derived independently (mpmath quadrature of Page & Thorne's conservation-law
integral, not the closed form), the frequency ratio of a face-on observer's direct image
against its closed form, the number of crossings a face-on far observer's rays make against
GHW 2019's published bands, compositing, and a sky-only scene untouched."""

import dataclasses
import math

import numpy as np
import pytest

import fastpath
import reference
import scene as sc
from scene._disk import flux_peak, page_thorne_flux

EPS64 = float(np.finfo(np.float64).eps)

# Page & Thorne's F(r) for r_in = 6 M, M = 1, Mdot = 1, by quadrature of
# -(Mdot/4 pi)(1/r) Omega_r/(E - Omega L)^2 int (E - Omega L) L_r dr (an independent check)
PT_ISCO = {6.5: 2.363057610175e-6, 7.0: 6.115010273522e-6, 8.0: 1.144749107485e-5,
           10.0: 1.356875463805e-5, 15.0: 8.337362093286e-6, 20.0: 4.725144065755e-6,
           50.0: 5.068679512476e-7, 100.0: 7.785853592038e-8}  # fmt: skip
PT_PEAK_ISCO = (9.550928077944, 1.367811081983e-5)
PT_PEAK_4M = (14.4606365308, 4.887315906043e-6)  # r_in = 4 M: F < 0 out to 10.58 M
PT_4M_AT_5 = -2.754319158294e-4


def _disk_scene(theta_deg, r, disk, *, size=(48, 27), fov=40.0, r_sphere=2000.0, **obs):
    data = {
        "observer": {"kind": "canonic", "r": r, "theta_deg": theta_deg, **obs},
        "sky": {"r_sphere": r_sphere, "texture_width": 64},
        "camera": {"width": size[0], "height": size[1], "fov_deg": fov},
        "disk": disk,
    }
    return sc.from_dict(data, name="disk")


def test_page_thorne_flux_is_the_quadratures():
    """At R = 2 (M = 1), 3 Mdot/(8 pi) times `page_thorne_flux` is Page & Thorne's F to the
    quadrature's 12 digits (the closed form is exact; float64's rounding of its bracket,
    x - x0 - ..., loses at most ~1e-13 near r_in where the bracket is small); the peak's
    radius to the golden-section search's sqrt(eps)-level resolution (1e-8 relative) and
    its value to 1e-12; inside the ISCO the flux is negative near the edge, as derived."""
    c = 3.0 / (8.0 * math.pi)
    for r, v in PT_ISCO.items():
        assert abs(c * page_thorne_flux(np.float64(r), 6.0, 2.0, np) / v - 1) < 1e-11, r
    disk = sc.Disk(6.0, 40.0, 6504.0, 2.0)
    r_pk, f_pk = flux_peak(disk)
    assert abs(r_pk / PT_PEAK_ISCO[0] - 1) < 1e-8 and abs(c * f_pk / PT_PEAK_ISCO[1] - 1) < 1e-12
    disk4 = sc.Disk(4.0, 40.0, 6504.0, 2.0)
    r_pk, f_pk = flux_peak(disk4)
    assert abs(r_pk / PT_PEAK_4M[0] - 1) < 1e-8 and abs(c * f_pk / PT_PEAK_4M[1] - 1) < 1e-12
    assert abs(c * page_thorne_flux(np.float64(5.0), 4.0, 2.0, np) / PT_4M_AT_5 - 1) < 1e-11
    # the temperature: the maximum at the peak, 0 where F <= 0
    T = sc.page_thorne_temperature(np.array([PT_PEAK_4M[0], 5.0]), disk4, np)
    # (at the independent peak F is flat: the peaks' 1e-8 apart moves F by ~1e-16 relative)
    assert abs(T[0] / 6504.0 - 1) < 1e-12 and T[1] == 0.0


@pytest.mark.parametrize(
    "disk, obs, match",
    [
        ({"r_inner": 1.4, "r_outer": 20.0}, {}, r"disk.r_inner must be finite and > 1.5 R"),
        ({"r_outer": 2.5}, {}, r"disk.r_outer must be finite and > disk.r_inner = 3.0"),
        ({"r_outer": 3000.0}, {}, r"disk.r_outer = 3000.0 must be < sky.r_sphere"),
        ({"r_outer": 20.0, "opacity": "foggy"}, {}, r"disk.opacity must be one of"),
        ({"r_outer": 20.0, "max_order": 9}, {}, r"disk.max_order must be an integer in \[0, 8\]"),
        ({"r_outer": 20.0, "temperature": 1e4}, {}, r"disk.temperature applies only to"),
        ({}, {}, r"disk.r_outer is required"),
        ({"r_outer": 20.0, "colour": 1}, {}, r"unknown field\(s\) \['disk.colour'\]"),
        ({"r_outer": 20.0}, {"theta_deg": 0.0, "r": 10.0}, r"sits in the disk's plane"),
    ],
)
def test_disk_table_rules(disk, obs, match):
    """Each rule the [disk] table breaks is named, with the value and the rule."""
    kw = {"theta_deg": 60.0, "r": 30.0, **obs}
    with pytest.raises(ValueError, match=match):
        _disk_scene(kw.pop("theta_deg"), kw.pop("r"), disk)


def test_an_observer_in_the_plane_outside_the_disk_and_inner_orbits_are_accepted():
    """Outside [r_inner, r_outer] the plane is free; r_inner in (1.5 R, 3 R) (unstable orbits)
    is accepted."""
    s = _disk_scene(0.0, 40.0, {"r_inner": 2.0, "r_outer": 20.0})
    assert float(s.disk.r_inner) == 2.0 and s.disk.max_order == 2


# 52-78 s, a view no other CI test compiles; CI's 12-minute aim (docs/testing.md)
@pytest.mark.slow
def test_an_observer_in_the_plane_sees_its_middle_row_edge_on():
    """Edge-on from the plane (latitude 0) with an odd height: the middle row's rays lie in
    the disk's plane (Y = 0 and the camera looks along it), so by the documented rule
    (`analytic.line_of_nodes`) none of their crossings is counted, in the reference (whose
    tangent is exactly in the plane there) and in the fast path, whose momenta leave a
    rounding of (k_perp)_z that must not become a crossing at pi (`_sigma_disk.plane_tol`);
    every other row's rays tilt by >= one row's angle and cross (k = 0) wherever they reach
    phi_0 = pi, which the rays beside the shadow do (deflected by > 0, they run on past pi
    to the sky sphere)."""
    # (the file's default camera and max_order: its programs are the other tests' programs)
    s = _disk_scene(0.0, 1000.0, {"r_inner": 3.0, "r_outer": 20.0}, fov=2.6, r_sphere=math.inf)
    mid = s.camera.height // 2
    assert s.camera.height % 2 == 1
    ref = np.asarray(reference.render(s).disk_radius)[..., 0]
    assert np.all(np.isnan(ref[mid])) and np.isfinite(np.delete(ref, mid, axis=0)).sum() > 20
    for name in ("exact", "sigma"):
        fast = np.asarray(fastpath.render(s, name).disk_radius)[..., 0]
        assert np.array_equal(np.isnan(fast), np.isnan(ref)), name


def test_face_on_direct_image_g_and_crossing_counts():
    """A canonic observer on the pole (latitude 90 deg) at 1000 R: every ray has L_z = 0 (its
    plane contains the axis), so a crossing at r has g = sqrt(1 - 3R/2r) / sqrt(h(r_obs))
    (the disk's u^t against the observer's energy sqrt h), to rounding (1e-12: E and r each
    to ~1e-15, L_z ~ 1e-16 |L| from cos(pi/2)); and the crossings a ray makes (radii where it
    has not ended) follow GHW 2019's published bands in b (M = R/2): one crossing for b <
    5.015 M or b > 6.168 M (n < 3/4), two within, three or more in 5.188-5.228 M (n > 5/4),
    none inside the lensed horizon's edge 2.848 M (n < 1/4) - away from each edge by 0.01 M,
    which the observer's finite distance (phi_total short by ~2 b / r_obs = 1e-2 rad, the sky
    sphere at 2000 R) cannot cross (|dn/db| >= 0.1 / M)."""
    r_obs = 1000.0
    s = _disk_scene(90.0, r_obs, {"r_inner": 1.6, "r_outer": 30.0, "max_order": 4},
                    size=(81, 81), fov=1.0)  # fmt: skip
    res = reference.render(s)
    r = np.asarray(res.disk_radius)
    hit = np.asarray(res.disk_hit)
    g = np.asarray(res.disk_g)
    want = np.sqrt(1.0 - 1.5 / r[hit]) / math.sqrt(1.0 - 1.0 / r_obs)
    np.testing.assert_allclose(g[hit], want, rtol=1e-12)
    b_m = 2.0 * np.asarray(res.impact)  # in M
    count = np.sum(np.isfinite(r), axis=-1)
    edges = [2.847696331395062, 5.015135494198335, 5.187808174876075, 5.227938608533837,
             6.167566764768006]  # fmt: skip
    clear = np.all(np.abs(b_m[..., None] - np.asarray(edges)) > 0.01, axis=-1)
    expect = np.select(
        [b_m < edges[0], b_m < edges[1], b_m < edges[2], b_m < edges[3], b_m < edges[4]],
        [0, 1, 2, 3, 2],
        1,
    )
    got = np.where(count >= 3, 3, count)
    assert clear.sum() > 5000
    assert np.array_equal(got[clear], expect[clear]), np.unique(
        np.stack([got[clear], expect[clear]]), axis=1, return_counts=True
    )
    # each band present in the frame (the photon ring's few pixels included)
    assert {0, 1, 2, 3} <= set(np.unique(got[clear]).tolist())


def test_opaque_and_thin_composite():
    """Thin sums every crossing on the disk and the sky; opaque shows the first crossing on the
    disk, else the sky: with max_order 0 the two differ only where the sky is added behind
    the direct image; thin >= opaque wherever the disk is hit (light only adds)."""
    base = {"r_inner": 3.0, "r_outer": 12.0, "shift": "none"}
    op = reference.render(_disk_scene(80.0, 30.0, {**base, "opacity": "opaque"}))
    th = reference.render(_disk_scene(80.0, 30.0, {**base, "opacity": "thin"}))
    hit = np.asarray(op.disk_hit).any(axis=-1)
    assert hit.sum() > 50 and (~hit).sum() > 50
    c_op, c_th = np.asarray(op.colour), np.asarray(th.colour)
    assert np.array_equal(c_op[~hit], c_th[~hit])  # no crossing on the disk: the sky in both
    assert np.all(c_th[hit] >= c_op[hit] - 1e-7)
    assert np.array_equal(np.asarray(op.disk_radius), np.asarray(th.disk_radius), equal_nan=True)
    # no crossing, no azimuth
    assert np.array_equal(np.isnan(np.asarray(op.disk_phi)), np.isnan(np.asarray(op.disk_radius)))


@pytest.mark.parametrize("emission", ["texture", "blackbody"])
@pytest.mark.parametrize("opacity", ["opaque", "thin"])
def test_the_composite_in_passes_is_the_composite_in_one(monkeypatch, emission, opacity):
    """`scene.composite_disk` colours the pixels in passes of `_EMIT` (and `disk_emission`
    its crossings), so that no temporary spans the frame: each pixel's colour is its own, so
    passes of 7 (the last one short) give one pass's numbers bit for bit, on random
    crossings, some pixels on the disk at several orders, some at none."""
    from scene import _disk_colour

    disk = {"r_inner": 3.0, "r_outer": 12.0, "shift": "doppler", "emission": emission,
            "opacity": opacity}  # fmt: skip
    s = _disk_scene(80.0, 30.0, disk)
    rng = np.random.default_rng(37)
    n, K = 1000, 3
    r = rng.uniform(2.0, 13.0, (n, K))
    hit = (r >= 3.0) & (r <= 12.0) & (rng.uniform(size=(n, K)) < 0.6)
    az = rng.uniform(-math.pi, math.pi, (n, K))
    g = np.where(hit, rng.uniform(0.5, 1.5, (n, K)), 0.0)
    sky = rng.uniform(0.0, 1.0, (n, 3)).astype(np.float32)
    whole = sc.composite_disk(s, sky, r, az, hit, g)
    monkeypatch.setattr(_disk_colour, "_EMIT", 7)
    assert hit.any(axis=1).sum() > 100 and (hit.sum(axis=1) > 1).sum() > 50
    assert np.array_equal(sc.composite_disk(s, sky, r, az, hit, g), whole)
    assert np.array_equal(whole[~hit.any(axis=1)], sky[~hit.any(axis=1)])


def test_each_device_gathers_its_own_rays():
    """With several devices a chunk's gathered work (the shadow's anchor angles, the sparse
    Newton steps, the later crossings) runs on each device's own rays (`reference._local`):
    on two XLA CPU devices (a process of its own: the count is fixed at start) the m87 view
    at 96x54 takes all three paths, and its frame is the single programs' bit for bit
    (tests/local_worker.py; the same elementwise arithmetic on the same rays)."""
    import ast
    import os
    import subprocess
    import sys

    here = os.path.dirname(os.path.abspath(__file__))
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=2")
    worker = [sys.executable, os.path.join(here, "local_worker.py"), "m87"]
    p = subprocess.run(worker, capture_output=True, text=True, env=env, cwd=os.path.dirname(here))
    assert p.returncode == 0, p.stderr[-3000:]
    calls = ast.literal_eval(p.stdout.strip().splitlines()[-1])
    assert set(calls) == {"_sky_disk_chunk", "_newton", "_crossings"}, calls


def test_the_newton_step_is_skipped_only_where_it_changes_nothing():
    """The disk's crossings take the Newton step on the exact swept angle only where the bound
    on the closed form's rounding (`analytic.closed_error`) exceeds 8 eps |u|
    (`reference._disk._disk_gate`). Where they skip it, taking it would move x = u - u_obs by
    at most that bound plus the step's own rounding: |dx/dpsi| times Psi's and |psi|'s (16
    eps of their magnitudes: R_F's 8 and the leg's sites, `analytic._elliptic._leg`), plus
    2 eps |x|. Three views: far (the step skipped at ~99 % of crossings), near (~40 %), and
    inside the horizon."""
    import jax.numpy as jnp

    from analytic import x_clamp, x_ends, x_newton
    from analytic._radius import slope
    from reference._disk import _disk_gate, _disk_newton, _disk_newton_where, _disk_plan
    from reference._orbit import batch_angles, batch_closed

    for th, r, fov, kind in [(73.0, 1000.0, 2.6, "canonic"), (80.0, 10.0, 60.0, "canonic"),
                             (80.0, 0.7, 120.0, "rain")]:  # fmt: skip
        s = _disk_scene(th, r, {"r_outer": 20.0, "max_order": 2}, size=(64, 36), fov=fov,
                        r_sphere=np.inf if kind == "canonic" else 1000.0, kind=kind)  # fmt: skip
        dirs = jnp.asarray(sc.pixel_directions(s.camera, jnp.float64).reshape(-1, 3))
        x = s.observer.position()
        plan, phis, *_ = _disk_plan(sc.tetrad(s.observer), x, s.R, s.r_sphere,
                                    sc.tetrad_energies(s.observer), dirs, 3)  # fmt: skip
        orb, xk, apsi, err = batch_closed(plan, batch_angles(plan, s.R), phis, True)
        xc, need = (np.asarray(v) for v in _disk_gate(x, orb, xk, err))
        xn = np.asarray(x_newton(orb, jnp.asarray(xc), apsi, s.R))
        on = np.isfinite(np.asarray(x_ends(orb, phis, jnp.asarray(xc))))
        skip = on & ~need
        assert skip.sum() >= 50 and (on & need).sum() >= 1, (r, skip.sum())
        step = (
            np.abs(np.asarray(slope(orb, jnp.asarray(xc), s.R)))
            * 16
            * EPS64
            * (np.asarray(apsi) + np.abs(np.asarray(orb.psi_obs)))
        )
        allowed = np.asarray(err) + step + 2 * EPS64 * np.abs(xc)
        assert np.all(np.abs(xn - xc)[skip] <= allowed[skip]), r
        assert np.array_equal(np.asarray(x_clamp(orb, jnp.asarray(xc))), xc)
        # the step gathered (few crossings) and everywhere (most) give the same numbers
        j = jnp.asarray(np.flatnonzero(need)[:512], jnp.int32)
        got = np.asarray(_disk_newton(s.R, orb, jnp.asarray(xc), apsi, j))
        every = np.asarray(_disk_newton_where(s.R, orb, jnp.asarray(xc), apsi, jnp.asarray(need)))
        assert np.array_equal(got, every.reshape(-1)[np.asarray(j)])


def test_first_crossing_errors_keep_the_gates_promise():
    """`reference.first_crossing_errors` (what `benchmarks.bench.disk_gate` reports): where the
    bound is within the gate's 8 eps |u|, so that a render skips the Newton step, the actual
    error is within 8 eps |u| too (the gate's promise, `reference._disk._disk_gate`; measured
    up to 2.9 on the disk catalogue at 480x270). A far view and a near one; a scene without a
    disk is refused."""
    for th, r, fov in [(73.0, 1000.0, 2.6), (80.0, 10.0, 60.0)]:
        s = _disk_scene(th, r, {"r_outer": 20.0}, size=(32, 18), fov=fov, r_sphere=np.inf)
        actual, bound = reference.first_crossing_errors(s)
        assert actual.shape == bound.shape and actual.size >= 100, (r, actual.size)
        assert np.all(np.isfinite(actual)) and np.all(bound > 0)
        skip = bound <= 8.0
        assert skip.sum() >= 50 and np.all(actual[skip] <= 8.0), r
    with pytest.raises(ValueError, match="needs a scene with a disk"):
        reference.first_crossing_errors(dataclasses.replace(s, disk=None))


def test_a_disk_render_shares_the_sky_programs_and_changes_no_number():
    """A disk scene's render runs the disk's first crossing beside the sky's programs
    (`reference._disk.sky_and_disk`): its sky (status, landing, dphi, impact, colour off the
    disk) is the same scene's without the disk, and its crossings are the disk's own programs'
    (`disk_crossings`), bit for bit, both made here in one run. One view at 8 R that holds
    both kinds of ray: those whose anchor angles are the sky's legs (`shared_legs`: inward,
    turning at the periapsis) and those computed apart (the shadow, the outward rays)."""
    import dataclasses

    import jax.numpy as jnp

    from reference._disk import (
        _DENSE,
        _angles_where,
        _fill_angles,
        _sky_disk_plan,
        _sky_finish_legs,  # fmt: skip
        disk_crossings,
    )

    s = _disk_scene(75.0, 8.0, {"r_outer": 20.0, "max_order": 2}, size=(48, 27), fov=60.0)
    a, b = reference.render(s), reference.render(dataclasses.replace(s, disk=None))
    for f in ("status", "landing", "dphi", "impact"):
        assert np.array_equal(np.asarray(getattr(a, f)), np.asarray(getattr(b, f))), f
    off = ~np.asarray(a.disk_hit).any(axis=-1)
    c_a, c_b = np.asarray(a.colour), np.asarray(b.colour)
    assert off.sum() > 100 and np.array_equal(c_a[off], c_b[off])
    dirs = jnp.asarray(sc.pixel_directions(s.camera, jnp.float64).reshape(-1, 3))
    x, te, en = s.observer.position(), sc.tetrad(s.observer), sc.tetrad_energies(s.observer)
    own = disk_crossings(s, dirs, te, x, en)
    for got, want in zip((a.disk_radius, a.disk_phi, a.disk_hit, a.disk_g), own, strict=True):
        assert np.array_equal(np.asarray(got).reshape(want.shape), want, equal_nan=True)
    ep, (plan, *_), share = _sky_disk_plan(te, x, s.R, s.r_sphere, en, dirs)
    share = np.asarray(share)
    assert 50 <= (~share).sum() <= _DENSE * share.size and 50 <= share.sum(), share.mean()
    # the anchor angles computed apart, gathered (few rays) or everywhere (most): the same
    legs = _sky_finish_legs(ep, s.R)[1]
    j = jnp.asarray(np.flatnonzero(~share), jnp.int32)
    dense = np.asarray(_angles_where(plan, legs, jnp.asarray(share), s.R))
    assert np.array_equal(np.asarray(_fill_angles(plan, legs, j, s.R)), dense)
    assert np.isfinite(own[0][:, 1]).sum() >= 20  # later crossings too


def test_sky_only_scene_has_no_disk_fields():
    s = sc.from_dict({"observer": {"r": 10.0}, "camera": {"width": 8, "height": 6},
                      "sky": {"texture_width": 64}})  # fmt: skip
    res = reference.render(s)
    assert res.disk_radius is None and res.disk_hit is None and s.disk is None


# ~25 s (the Kerr-Schild program's compile and K solves a ray): in make test-all, with the
# catalogue's renders below; the analytic crossings are checked in make test against the
# orbit equation, mpmath and GHW's bands (tests/test_radius.py, the tests above)
@pytest.mark.slow
def test_kerr_schild_finds_the_same_crossings():
    """The Kerr-Schild ODE (Hamiltonian flow in Cartesian Kerr-Schild, diffrax Dopri8 at rtol =
    atol = 1e-13, an event at z = 0 root-found on the dense output to 1e-14) finds every
    analytic crossing outside 1.5 R to 1e-10 relative (issue 31: the ODE's own error at
    these tolerances over a few radians, measured <= 3.3e-11), and no other: captured rays
    stop at 1.5 R there (where their fate is decided), so crossings inside it, which no disk
    (r_inner > 1.5 R) can hold, are the analytic path's alone. Three views: from above at
    30 R, nearly in the plane at 15 R, and at 6 R."""
    from reference._disk_ks import ks_disk_crossings

    for th, r, fov in [(10.0, 30.0, 60.0), (80.0, 15.0, 50.0), (45.0, 6.0, 90.0)]:
        s = _disk_scene(th, r, {"r_outer": 20.0}, size=(16, 9), fov=fov, r_sphere=1000.0)
        res = reference.render(s)
        ra = np.asarray(res.disk_radius).reshape(-1, 3)
        rk, _, az_k, _, _ = ks_disk_crossings(s)
        outside = ~(ra <= 1.5)  # (NaN: the ray ended before crossing k)
        assert np.array_equal(np.isfinite(ra[outside]), np.isfinite(rk[outside])), (th, r)
        both = np.isfinite(ra) & np.isfinite(rk)
        assert both.sum() >= 100 and both[:, 1].sum() >= 2
        assert np.max(np.abs(ra[both] - rk[both]) / ra[both]) <= 1e-10, (th, r)
        # the azimuths too (rad, the same 1e-10 of the ray's scale)
        aa = np.asarray(res.disk_phi).reshape(-1, 3)
        dphi = np.angle(np.exp(1j * (aa[both] - az_k[both])))
        assert np.max(np.abs(dphi)) <= 1e-9, (th, r)
    # and reference.render under the Kerr-Schild formulation reads its own crossings
    from reference import ReferenceConfig

    cfg = ReferenceConfig(formulation="kerr_schild", rtol=1e-13, atol=1e-13)
    res_ks = reference.render(s, cfg)
    hit_a, hit_k = np.asarray(res.disk_hit), np.asarray(res_ks.disk_hit)
    assert np.array_equal(hit_a, hit_k)
    np.testing.assert_allclose(np.asarray(res_ks.disk_g)[hit_k], np.asarray(res.disk_g)[hit_a],
                               rtol=1e-9)  # fmt: skip
    with pytest.raises(ValueError, match="formulation 'binet' finds no disk crossings"):
        reference.render(s, ReferenceConfig(formulation="binet"))


@pytest.mark.slow
def test_disk_catalogue_scenes_render():
    """Every disk scene of the catalogue (benchmarks/scenes/disk/, not in the sky catalogue
    that compare and regress take) loads and renders, the disk seen in each frame; the sigma
    family's crossings (float64 and float32) agree with the reference's on three of them
    (`SIGMA_CHECKED`, `_sigma_crossings_agree`)."""
    import os

    from benchmarks.harness import _catalogue as cat

    folder = os.path.join(cat.SCENE_DIR, "disk")
    files = sorted(f for f in os.listdir(folder) if f.endswith(".toml"))
    assert {"face-on.toml", "m87.toml", "inclined-60.toml", "edge-on.toml", "static-10.toml",
            "fall-inside.toml", "orbit.toml"} <= set(files)  # fmt: skip
    assert not any(n.startswith("disk") for n in cat.names())
    for f in files:
        s = sc.load(os.path.join(folder, f))
        s = sc.from_dict(
            {
                **_toml(os.path.join(folder, f)),
                "camera": {"width": 24, "height": 14, "fov_deg": float(s.camera.fov_deg)},
            },
            name=f,  # fmt: skip
        )
        res = reference.render(s)
        assert np.asarray(res.disk_hit).any(), f
        assert np.all(np.isfinite(np.asarray(res.colour))), f
        for name in SIGMA_CHECKED.get(f, ()):
            _sigma_crossings_agree(s, res, fastpath.render(s, name), name, f)


# The views on which CI holds the sigma family to the reference: far (the split node map,
# 1000 R), near (a static observer at 10 R) and inside the horizon for "sigma"; the far view
# alone for sigma-f64; "exact" inside the horizon (the OTHER_UNIVERSE ends, every order; its
# per-pixel program compiles in ~17 s per observer kind, 2026-12-24). Each distinct disk-table
# shape compiles in ~12.6 s (measured 2026-12-24: the split and unsplit node maps, sigma-f64's
# 8192 nodes); the whole catalogue measured the same way (2026-12-24, both configurations, and
# "exact" at 48x27) met the same bounds.
SIGMA_CHECKED = {
    "m87.toml": ("sigma-f64", "sigma"),
    "static-10.toml": ("sigma",),
    "fall-inside.toml": ("sigma", "exact"),
}


# The sigma family's crossing radii against the reference's (issue 33's targets). float64
# (sigma-f64, 8192 nodes, 256 samples per pi): median |dr|/r <= 1e-9 over every crossing
# (measured <= 4.2e-10 on this catalogue at 24x14), each <= 1e-7 where a disk can lie
# (r >= 1.5 R; measured max 5.4e-9); inside the horizon, on rays of E near 0 seen from inside
# it (whose neighbouring nodes have no photon, z = 1/b^2 < 0: the table's stencil straddles
# them), up to 8.3e-6 measured, held to the float32 p99 target 1e-4. float32
# ("sigma"): k = 0 median <= 1e-6 and p99 <= 1e-4 (measured <= 7.9e-7 and 3.4e-5); a later
# crossing's radius is the pixel's float32 sigma rounding amplified as the photon ring
# demagnifies its images, e^(pi k) (the Lyapunov exponent of Schwarzschild's photon orbit is
# 1 per radian of winding), so k's bounds are k = 0's times e^(pi k) (measured k = 1 median
# 4.1e-6 to 8.5e-6, k = 2 9.7e-5).
def _sigma_crossings_agree(s, ref, fast, name, label):
    rr, rf = np.asarray(ref.disk_radius), np.asarray(fast.disk_radius, np.float64)
    hr, hf = np.asarray(ref.disk_hit), np.asarray(fast.disk_hit)
    # where a crossing exists and whether it lies on the disk: the same, except a crossing
    # within the radius's error of an edge of the disk
    edges = np.array([float(s.disk.r_inner), float(s.disk.r_outer)])
    near = np.any(np.abs(rr[..., None] - edges) <= 1e-4 * edges, axis=-1)
    assert np.array_equal(np.isfinite(rr), np.isfinite(rf)), (label, name)
    assert np.array_equal(hr | near, hf | near), (label, name)
    both = np.isfinite(rr) & np.isfinite(rf)
    rel = np.where(both, np.abs(rf - rr) / np.where(both, rr, 1.0), 0.0)
    if name == "exact":
        # the elliptic solution per pixel against the reference's: rounding only, the two
        # constructions of the same ray (the reference's photon, the fast path's momenta
        # linear in NDC) differing by a few eps in direction, amplified near the critical ray
        # as 1 / |b - b_c| (measured on the whole catalogue at 48x27, 2026-12-24: median
        # <= 6.0e-14, max 4.1e-13; the max bound 250x that, since the pixel nearest b_c is
        # placed by the camera's grid, not chosen)
        assert np.median(rel[both]) <= 1e-12 and rel.max() <= 1e-10, (label, rel.max())
        g_floor = 1e-12
    elif name == "sigma-f64":
        disk_side = both & (rr >= 1.5 * float(s.R))
        assert np.median(rel[both]) <= 1e-9, (label, np.median(rel[both]))
        assert rel[disk_side].max() <= 1e-7 and rel.max() <= 1e-4, (label, rel.max())
        g_floor = 1e-12
    else:
        for k in range(rr.shape[-1]):
            on = both[..., k]
            if on.any():
                amp = math.exp(math.pi * k)
                assert np.median(rel[..., k][on]) <= 1e-6 * amp, (label, k)
                assert np.percentile(rel[..., k][on], 99) <= 1e-4 * amp, (label, k)
        g_floor = 1e-5  # E + Omega L_z from float32 momenta: ~10 roundings, condition <= 10
    # g per crossing on the disk: |d ln g / d ln r| <= 16 on these views (u^t's share is at
    # most 1/2 at r >= 3 R, Omega L_z's (3/2) g u^t Omega |L_z| <= 12 with g <= 2 and
    # |L_z| <= 20 R); plus g's own rounding
    on = hr & hf
    gr, gf = np.asarray(ref.disk_g)[on], np.asarray(fast.disk_g, np.float64)[on]
    assert np.all(np.abs(gf / gr - 1.0) <= 16.0 * rel[on] + g_floor), (label, name)


def _toml(path):
    import tomllib

    with open(path, "rb") as fh:
        return tomllib.load(fh)


def test_what_declines_disk_scenes_says_why():
    """The sigma configurations render disk scenes (issue 33); the thesis's family declines
    them (its table has no radius along the ray), in `render` and in the real-time frame, and
    the harness until it judges it (issue 34):
    each with the reason, never drawing the scene as if it had no disk."""
    import os

    from benchmarks.harness import _catalogue as cat

    s = _disk_scene(60.0, 30.0, {"r_outer": 20.0}, size=(8, 6))
    assert fastpath.supports(s, "sigma") is True and fastpath.supports(s, "exact") is True
    for call, why in (
        (lambda: fastpath.render(s, "thesis"), "the thesis's psi table holds one number"),
        (lambda: fastpath.display(s, "thesis"), "the thesis's psi table holds one number"),
        (lambda: fastpath.table_for(s, "thesis-f64"), "it has no radius along the ray"),
    ):
        with pytest.raises(ValueError, match=r"has a \[disk\]: " + ".*" + why):
            call()
    assert "has a [disk]" in fastpath.supports(s, "thesis")
    with pytest.raises(ValueError, match=r"has a \[disk\]: this command judges the sky only"):
        cat.load(os.path.join(cat.SCENE_DIR, "disk", "m87.toml"))  # sweep, horizon, ...
