"""Antialiasing that lensing does not break (issue 21, docs/physics.md §17): the star-field
sky, the reference's pixel integral with its error bar, the reference's and the fast path's
magnification against the closed form, the footprint filter's invariants, the `antialias`
command, and the unfiltered path untouched."""

import dataclasses
import json
import os

import jax.numpy as jnp
import numpy as np
import pytest

import fastpath
import reference
import scene as sc
from benchmarks import _cli
from benchmarks.commands import _antialias as aa
from fastpath import _footprint as fp
from scene import Status
from scene import _stars as st

EPS32 = float(np.finfo(np.float32).eps)


def _stars_scene(width=24, height=14, *, r=6.0, fov=60.0, stars=20_000, tw=512, yaw=10.0):
    return sc.from_dict(
        {
            "sky": {"r_sphere": 50.0, "texture": "stars", "texture_width": tw, "stars": stars},
            "observer": {"kind": "canonic", "r": r},
            "camera": {"width": width, "height": height, "fov_deg": fov, "yaw_deg": yaw},
        },
        name="stars",
    )


def test_star_catalogue_is_deterministic_and_its_texture_keeps_the_flux():
    """The catalogue is deterministic, and the texture holds each star's flux over its texel's
    solid angle, both rebuilt here from the layout (`scene._sky`: column i spans longitudes
    -pi + [i, i + 1] 2 pi / W, row j latitudes pi/2 - [j, j + 1] pi / H) and the solid angle's
    integral, Omega_j = (2 pi / W)(sin lat_top - sin lat_bottom): the texel sum is the
    catalogue's flux (what `scene._stars` claims at every resolution)."""
    a, b = st.star_catalogue(5000, 3), st.star_catalogue(5000, 3)
    assert np.array_equal(a.directions, b.directions) and np.array_equal(a.flux, b.flux)
    assert not np.array_equal(a.directions, st.star_catalogue(5000, 4).directions)
    assert np.allclose(np.linalg.norm(a.directions, axis=-1), 1.0, rtol=0, atol=1e-15)
    assert a.magnitude.min() >= 0.0 and a.magnitude.max() <= st.MAG_LIMIT
    # unit-luminance colours: flux luminance is 10^(-0.4 m) REF_FLUX (float64 rounding)
    lum = a.flux @ sc.spectral_data()["rgb_to_xyz"][1]
    assert np.allclose(lum, 10 ** (-0.4 * a.magnitude) * st.REF_FLUX, rtol=1e-12, atol=0)
    assert np.all(a.flux >= 0)
    x, y, z = a.directions.T
    lon, lat = np.arctan2(y, x), np.arcsin(np.clip(z, -1, 1))
    for w in (256, 1024):
        h = w // 2
        col = np.floor((lon + np.pi) / (2 * np.pi) * w).astype(int) % w
        row = np.minimum(np.floor((np.pi / 2 - lat) / np.pi * h).astype(int), h - 1)
        top = np.pi / 2 - np.arange(h) * np.pi / h
        omega = (2 * np.pi / w) * (np.sin(top) - np.sin(top - np.pi / h))
        want = np.zeros((h, w, 3))
        np.add.at(want, (row, col), a.flux)  # the flux of the stars in each texel
        got = st.star_texture(a, w, h).astype(np.float64) * omega[:, None, None]
        # stored in float32 (relative 2^-24 per texel, eps32 / 2) after a few float64 roundings
        # of the quotient: within eps32 of the flux, texel by texel (a star on a texel boundary
        # to within rounding of arctan2 may sit in either neighbour: none does here)
        assert np.allclose(got, want, rtol=EPS32, atol=0)
        assert np.allclose(got.sum(axis=(0, 1)), a.flux.sum(axis=0), rtol=EPS32, atol=0)


@pytest.mark.parametrize("w", [64, 256])
def test_the_bilinear_star_sky_keeps_the_flux_to_sinc_of_half_a_texel(w):
    """What the pixel truth integrates is the bilinear sky (`scene.sample`), not the texel sum:
    a texel's bilinear hat over latitude integrates cos(lat) to 2 cos(lat_j)(1 - cos D) / D
    (D = pi / H), its solid angle times sin(D/2) / (D/2) = 1 - D^2/24 (exactly, for every row
    but the two at the poles, where the sky is constant beyond the first texel centre); along
    longitude the hat integrates to 2 pi / W exactly. So the bilinear sky's flux is the
    catalogue's times that factor (-4.0e-4 relative at W = 64, -2.5e-5 at 256, -1.6e-6 at 1024)
    plus the pole rows' own, here in closed form, against a quadrature of `scene.sample` that
    is exact for this sky: longitudes at the texel centres (trapezoid, exact for piecewise
    linear), latitudes by 8-point Gauss-Legendre between texel centres (smooth there: a linear
    function times cos, relative error << 1e-12) and the polar caps (constant)."""
    h = w // 2
    cat_ = st.star_catalogue(3000, 5)
    tex = st.star_texture(cat_, w, h)
    D = np.pi / h
    lat_c = np.pi / 2 - (np.arange(h) + 0.5) * D
    lon_c = -np.pi + (np.arange(w) + 0.5) * 2 * np.pi / w
    gx, gw = np.polynomial.legendre.leggauss(8)
    # latitude nodes: between consecutive centres, then the two caps
    edges = [(lat_c[j + 1], lat_c[j]) for j in range(h - 1)]
    edges += [(lat_c[0], np.pi / 2), (-np.pi / 2, lat_c[-1])]
    lats, wts = [], []
    for lo, hi in edges:
        lats.append(0.5 * (hi - lo) * gx + 0.5 * (hi + lo))
        wts.append(0.5 * (hi - lo) * gw * np.cos(lats[-1]))
    lats, wts = np.concatenate(lats), np.concatenate(wts)
    LAT, LON = np.meshgrid(lats, lon_c, indexing="ij")
    d = np.stack([np.cos(LAT) * np.cos(LON), np.cos(LAT) * np.sin(LON), np.sin(LAT)], axis=-1)
    vals = np.asarray(sc.sample(jnp.asarray(tex), jnp.asarray(d)), np.float64)
    quad = np.einsum("lwc,l->c", vals, wts) * (2 * np.pi / w)
    # the closed form: each row's flux weight (interior rows 2 cos(lat_j)(1 - cos D) / D, the
    # pole rows their half hat and the cap) times the row's texel sum, times 2 pi / W
    weight = 2 * np.cos(lat_c) * (1 - np.cos(D)) / D
    c = np.pi / 2 - D / 2  # |latitude| of the pole rows' centres (the sky is symmetric)
    half = np.sin(c) - (np.cos(c - D) - np.cos(c)) / D  # int_0^D (1 - x/D) cos(c - x) dx
    weight[[0, -1]] = half + (1.0 - np.sin(c))  # + the cap beyond the centre, weight 1
    closed = np.einsum("hwc,h->c", tex.astype(np.float64), weight) * (2 * np.pi / w)
    # float32 texels and sample's float32 weights: each value rounded to ~4 eps32 relative
    assert np.allclose(quad, closed, rtol=8 * EPS32, atol=0), (quad, closed)
    # the interior rows' factor, as the docs state it
    interior = np.einsum("hwc,h->c", tex[1:-1].astype(np.float64), weight[1:-1])
    texel = np.einsum("hwc,h->c", tex[1:-1].astype(np.float64),
                      (np.sin(lat_c[1:-1] + D / 2) - np.sin(lat_c[1:-1] - D / 2)))  # fmt: skip
    assert np.allclose(interior / texel, np.sin(D / 2) / (D / 2), rtol=1e-12, atol=0)


def test_stars_scene_keys_and_their_errors():
    s = _stars_scene()
    assert s.sky.texture.shape == (256, 512, 3)
    with pytest.raises(sc.SceneError) as e:
        sc.from_dict({"sky": {"texture": "procedural", "stars": 10, "star_seed": 2}})
    msg = str(e.value)
    assert "sky.stars applies only to texture = 'stars'" in msg
    assert "sky.star_seed applies only" in msg  # both reported at once
    with pytest.raises(sc.SceneError, match=r"sky.stars must be an integer in \[1, 1e7\], got 0"):
        sc.from_dict({"sky": {"texture": "stars", "stars": 0}})
    with pytest.raises(sc.SceneError, match="sky.star_seed must be an integer >= 0, got -1"):
        sc.from_dict({"sky": {"texture": "stars", "star_seed": -1}})


def test_directions_at_the_pixel_centres_are_the_cameras_rays():
    cam = sc.Camera(7, 5, fov_deg=70.0, yaw_deg=15.0, pitch_deg=-4.0, roll_deg=9.0)
    j, i = np.meshgrid(np.arange(5.0) + 0.5, np.arange(7.0) + 0.5, indexing="ij")
    a = sc.directions_at(cam, jnp.asarray(i), jnp.asarray(j))
    b = sc.pixel_direction_components(cam, jnp.float64)
    for u, v in zip(a, b, strict=True):
        assert np.array_equal(np.asarray(u), np.asarray(v))  # bit for bit: one camera model


def test_pixel_truth_of_a_uniform_sky_is_exact_and_its_error_bar_zero():
    s = _stars_scene(12, 7)
    tex = np.full((64, 128, 3), 0.25, np.float32)
    s = sc.Scene(s.spacetime, s.observer, sc.Sky(s.sky.r_sphere, tex), s.camera, name="flat")
    t = reference.render_pixels(s, 4)
    full = t.coverage == 1.0
    assert full.sum() > 20 and (t.coverage < 1).any()  # the shadow's edge is in view
    # every sample of a fully covered pixel reads 0.25 (bilinear of equal texels, float32)
    assert np.all(t.colour[full] == 0.25) and np.all(t.colour_se[full] == 0.0)
    # a partly covered pixel is 0.25 times its coverage, exactly (sums of 0.25 and 0)
    assert np.array_equal(t.colour[..., 0], 0.25 * t.coverage)


def test_pixel_truth_error_bar_is_conservative():
    """Two independent estimates (spp 16, seeds 0 and 1): E|a - b|^2 = Var a + Var b per
    pixel-channel, and the collapsed-strata estimate's expectation is at least the variance,
    so sum |a - b|^2 / sum (se_a^2 + se_b^2) over the lit pixel-channels is at most 1 in
    expectation (seed pairs (0, 1), (2, 3), (4, 5) gave 0.73, 0.87, 0.88 at spp 16 and
    0.29 to 0.70 at spp 36: conservative, as it should be). Per pixel the bar is an
    estimate, not a bound: where a star falls in one stratum, it is heavy-tailed."""
    s = _stars_scene(24, 14)
    a, b = reference.render_pixels(s, 16, seed=0), reference.render_pixels(s, 16, seed=1)
    var = a.colour_se**2 + b.colour_se**2
    lit = var > 0
    assert lit.sum() > 500
    d2 = (a.colour - b.colour)[lit] ** 2
    assert d2.sum() <= var[lit].sum(), d2.sum() / var[lit].sum()
    with pytest.raises(ValueError, match=r"spp must be the square of an even integer.*spp=9"):
        reference.render_pixels(s, 9)


def test_the_pixel_truths_coverage_is_measured():
    """benchmarks.bench.pixel_truth's measure (make bench, 10,240 pixels) at a tiny size: the
    coverage fractions are fractions, nested in k, and a zero se that hides a difference is
    counted (docs/physics.md §17 has the full-size figures)."""
    from benchmarks.bench import pixel_truth as bpt

    out = bpt.measure((12, 7), spps=(4,), dense_spp=16, skies=("stars",),
                      sky_fields={"texture_width": 256, "stars": 5000})  # fmt: skip
    c = out["skies"]["stars"]["spp"]["4"]
    assert c["pixels"] == 84 and c["pixel_channels_lit"] > 0
    w = [c[f"within_{k:g}se_channels"] for k in bpt.KS]
    assert 0.0 <= w[0] <= w[1] <= w[2] <= 1.0, w
    assert 0 <= c["zero_se_but_differs"] <= c["pixels"] and c["mse_over_mean_var"] >= 0


@pytest.mark.parametrize("r", [4.0, 1e4])
def test_magnification_looking_outward_is_h(r):
    """A static observer looking radially outward at a sky at infinity: a ray at a small angle
    a from the axis has b = r a / sqrt(h) and reaches the sky at position angle
    Phi = b / r + O(b^3), so mu = (sin a da) / (sin Phi dPhi) -> h(r) = 1 - R/r on the axis
    (docs/physics.md §17)."""
    s = sc.from_dict(
        {
            "sky": {"r_sphere": 1e15, "texture_width": 64},
            "observer": {"kind": "canonic", "r": r},
            "camera": {"width": 1, "height": 1, "fov_deg": 1.0, "yaw_deg": 180.0},
        }
    )
    h = 1.0 - 1.0 / r
    m = reference.magnification(s)
    assert bool(m.ok[0, 0])
    # the certificate holds, and is small: the landing's rounding (a few 1e-16) over the
    # stencil's angular step (1e-3 px of 1.7e-2 rad: 1.7e-5) is ~1e-11 per difference
    assert abs(m.mu[0, 0] - h) <= m.error[0, 0] <= 1e-8 * h
    f = fastpath.render(s, "sigma-footprint")
    # the float32 pipeline's forward-mode derivative: ~30 rounded operations, each within
    # eps32 relative, and the cross product and quotient: 64 eps32
    assert abs(float(f.magnification[0, 0]) / h - 1.0) <= 64 * EPS32


def _magnification_case():
    s = _stars_scene(48, 27, fov=90.0)
    m = reference.magnification(s)
    f = fastpath.render(s, "sigma-footprint")
    st_ = np.asarray(f.status)
    ok = m.ok & (st_ == Status.SPHERE)
    from benchmarks.harness import _metrics

    interior = ok & ~_metrics.edge_band(np.where(m.ok, 0, 1), st_, 2)
    return s, m, f, ok, interior


def test_fast_magnification_agrees_with_the_reference_away_from_edges():
    """sigma-footprint's mu against the reference's on a lensed view, away from the status
    edges. Its error has two sources (test_fast_magnification_error_is_interpolation_and_
    rounding, under make test-all, measures them apart): the cubic interpolant's, 2.0e-6 at
    most (its float64 twin against the reference, converging as h^2), and float32 rounding,
    the jvp running the whole pipeline in float32 (eps32 = 1.2e-7 per operation) and mu
    being a cross product of two such derivatives over their magnitudes: measured p99
    6.7e-5 and max 2.8e-4 (560 and 2400 eps32), which another CPU's float32 rounding (XLA's
    vector width and FMA contraction) moves by tens of percent (the gate's 2 r term,
    benchmarks/commands/_regress.py): asserted below 3e-4 at p99 and 1.5e-3 at most, 5x the largest
    seen. The parity agrees everywhere both exist."""
    s, m, f, ok, interior = _magnification_case()
    assert interior.sum() > 300
    mu = np.asarray(f.magnification, np.float64)
    rel = np.abs(mu[interior] / m.mu[interior] - 1)
    assert np.percentile(rel, 99) <= 3e-4 and rel.max() <= 1.5e-3, (
        np.percentile(rel, 99), rel.max())  # fmt: skip
    assert np.all(np.sign(mu[ok]) == np.sign(m.mu[ok]))
    assert np.all(mu[np.asarray(f.status) != Status.SPHERE] == 0)


@pytest.mark.slow
def test_fast_magnification_error_is_interpolation_and_rounding():
    """The two sources apart (~90 s: two float64 footprint pipelines compile). In float64 (same
    table, same interpolant) mu agrees with the reference within the reference's certified
    error (Magnification.error, the Richardson difference: 1e-10 on most pixels, 4.9e-6 at
    most) plus the interpolant's, which the twin with twice the nodes estimates as the
    reference estimates its own: Catmull-Rom's derivative converges as h^2 (measured: the
    largest error 2.0e-6, 4.9e-7, 1.3e-7 at N, 2N, 4N nodes), so the finer twin takes 3/4 of
    it away and the largest difference of the two bounds the largest error by 4/3 of it
    (taken as 2: not every node is asymptotic; per pixel the difference vanishes where the
    error changes sign, so the bound is on the frame's largest). What float32 adds is
    rounding: within the bounds of the test above against its own float64 twin."""
    s, m, f, ok, interior = _magnification_case()
    cfg64 = dataclasses.replace(fastpath.configurations()["sigma-footprint"], dtype="float64")
    fine = dataclasses.replace(cfg64, table_size=2 * cfg64.table_size)
    mu64, mu_fine = (np.asarray(fastpath.render(s, c).magnification, np.float64)[interior]
                     for c in (cfg64, fine))  # fmt: skip
    rel64 = np.abs(mu64 / m.mu[interior] - 1)
    own = m.error[interior] / np.abs(m.mu[interior])
    interp = 2.0 * np.max(np.abs(mu64 / mu_fine - 1))
    assert rel64.max() <= own.max() + interp, (rel64.max(), own.max(), interp)
    rel32 = np.abs(np.asarray(f.magnification, np.float64)[interior] / mu64 - 1)
    assert np.percentile(rel32, 99) <= 3e-4 and rel32.max() <= 1.5e-3


def test_footprint_filter_of_a_constant_sky_is_the_constant_and_the_pyramid_keeps_flux():
    s = _stars_scene(32, 18, fov=90.0)
    tex = np.full((128, 256, 3), 0.37, np.float32)
    flat = sc.Scene(s.spacetime, s.observer, sc.Sky(s.sky.r_sphere, tex), s.camera, name="c")
    f = fastpath.render(flat, "sigma-footprint")
    on = np.asarray(f.status) == Status.SPHERE
    # equal weights summing to 1 over trilinear reads of equal texels: float32 rounding of
    # the probe sum and the division, 4 eps32
    assert np.abs(np.asarray(f.colour)[on] / 0.37 - 1).max() <= 4 * EPS32
    pyr = fp.mip_pyramid(s.sky.texture)
    t = np.asarray(pyr.texels, np.float64)
    widths, heights, offs = (np.asarray(a) for a in (pyr.widths, pyr.heights, pyr.offsets))
    assert pyr.levels == 9 and (widths[-1], heights[-1]) == (2, 1)  # 512x256 down to 2x1
    flux = []
    for lv in range(pyr.levels):
        w, h, o = widths[lv], heights[lv], offs[lv]
        img = t[o : o + w * h].reshape(h, w, 3)
        flux.append(np.einsum("hwc,h->c", img, st.texel_solid_angles(w, h)))
    # solid-angle weighted means keep the flux; float32 storage per level: eps32 relative
    assert np.allclose(flux, flux[0], rtol=2 * EPS32, atol=0)


def test_footprint_reduces_error_against_the_pixel_truth_and_leaves_geometry_alone():
    s = _stars_scene(32, 18, fov=90.0, stars=50_000, tw=1024)
    truth = reference.render_pixels(s, 16)
    plain = fastpath.render(s, "sigma")
    filt = fastpath.render(s, "sigma-footprint")
    e_plain = aa.colour_errors(truth.colour, np.asarray(plain.colour, np.float64))
    e_filt = aa.colour_errors(truth.colour, np.asarray(filt.colour, np.float64))
    # What the filter is for (issue 21). Against a truth with noise of its own the expected
    # NMSE is the render's own error plus the truth's floor, sum se^2 / sum truth^2 (the
    # noise is independent of the render; E se^2 >= its variance, so the floor is not
    # understated): here 0.77 at spp 16, and the filtered frame's 0.71 is all of it (0.27
    # against a 256-sample truth whose floor is 0.10). The unfiltered frame aliases, 65.5:
    # the README's claim is NMSE 40-53x lower with the filter (Fig. 11), so the error beyond
    # the floor must fall at least 40x.
    floor = float(np.sum(truth.colour_se**2) / np.sum(truth.colour**2))
    assert e_plain["nmse"] > 40 * floor, (e_plain, floor)  # the unfiltered frame aliases
    assert e_filt["nmse"] - floor <= (e_plain["nmse"] - floor) / 40, (e_plain, e_filt, floor)
    # status is the same arithmetic; the landing differs only by the cubic interpolant
    assert np.array_equal(np.asarray(plain.status), np.asarray(filt.status))
    assert plain.magnification is None


def test_footprint_configuration_rules():
    with pytest.raises(ValueError, match="footprint='aniso' differentiates the sigma"):
        fastpath.FastConfig(footprint="aniso")
    with pytest.raises(ValueError, match=r"probes must be an integer in \[1, 32\], got 0"):
        fastpath.FastConfig(table="sigma", footprint="aniso", probes=0)
    assert not fastpath.has_display("sigma-footprint") and fastpath.has_display("sigma")
    with pytest.raises(ValueError, match="filters each pixel's footprint"):
        fastpath.display(_stars_scene(), "sigma-footprint")


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--spp", "9"], "spp must be the square of an even integer"),
        (["--frames", "1"], "--frames must be >= 2"),
        (["--config", "sigma-footprint"], "name an unfiltered configuration"),
        (["--footprint-config", "sigma"], "has footprint='none'"),
        (["--trajectory", "spiral"], "unknown trajectory 'spiral'"),
    ],
)
def test_antialias_refuses_bad_input_before_any_work(tmp_path, capsys, extra, message):
    assert _cli.main(["antialias", "--out", str(tmp_path / "x"), *extra]) == 2
    assert message in capsys.readouterr().err


def test_block_mean_is_the_supersampled_pixel():
    img = np.arange(4 * 6 * 3, dtype=np.float64).reshape(4, 6, 3)
    m = aa.block_mean(img, 2)
    assert m.shape == (2, 3, 3)
    assert np.array_equal(m[1, 2], img[2:4, 4:6].mean(axis=(0, 1)))


def test_compare_scores_a_renderers_magnification(tmp_path):
    """The harness scores a returned magnification against the reference's (mu_rel in the
    JSON, mu_rel_* columns in the CSV, a mu_rel channel in the error map); a renderer
    without one is not scored."""
    import csv

    from benchmarks.harness import _metrics

    out = tmp_path / "cmp"
    argv = ["compare", "typical", "--size", "16x9", "--config", "sigma-footprint",
            "--config", "sigma", "--out", str(out), "--no-progress"]  # fmt: skip
    assert _cli.main(argv) == 0
    doc = json.loads((out / "compare.json").read_text())
    by = {r["config_name"]: r["summary"] for r in doc["results"]}
    assert by["sigma"]["mu_rel"] is None
    mu = by["sigma-footprint"]["mu_rel"]
    assert mu["all"]["count"] > 50 and mu["parity_mismatch"] == 0
    # as in test_fast_magnification_agrees_with_the_reference_away_from_edges
    assert mu["interior"]["p99"] <= 1e-3
    with open(out / "compare.csv") as f:
        row = next(r for r in csv.DictReader(f) if r["config"] == "sigma-footprint")
    assert float(row["mu_rel_all_median"]) == mu["all"]["median"]
    img, names = _metrics.error_image(
        {
            "error_rad": np.zeros((2, 2)),
            "misclassified": np.zeros((2, 2)),
            "delta_e": np.zeros((2, 2)),
            "edge": np.zeros((2, 2)),
            "mu_rel": np.array([[np.nan, 1e-6], [0.0, 0.0]]),
        }  # fmt: skip
    )
    assert names[-1] == "mu_rel" and img[0, 0, -1] == 0 and img[0, 1, -1] > 0


def test_the_file_route_scores_a_magnification(tmp_path):
    """An outside renderer's magnification through answer.exr (float32) and answer.npz
    (float64) is scored as compare scores sigma-footprint's."""
    import diskio
    from benchmarks.commands import _file_route
    from benchmarks.harness import _core

    ex = str(tmp_path / "ex")
    assert _cli.main(["export", ex, "typical", "--size", "16x9", "--no-progress"]) == 0
    (_e, _i, s, _h), = list(_file_route.scored_frames(ex))  # fmt: skip
    r = fastpath.render(s, "sigma-footprint")
    d = os.path.join(ex, _core.file_stem(s.name))
    st_ = np.asarray(r.status, np.float64)[..., None]
    img = np.concatenate([st_, np.asarray(r.landing), np.asarray(r.magnification)[..., None]],
                         axis=-1)  # fmt: skip
    names = ("status", "landing.x", "landing.y", "landing.z", "magnification")
    diskio.write_image(os.path.join(d, "answer.exr"), img.astype(np.float32), channels=names)
    out = tmp_path / "s"
    assert _cli.main(["score", ex, "--name", "mine", "--out", str(out), "--no-progress"]) == 0
    mu = json.loads((out / "score.json").read_text())["results"][0]["summary"]["mu_rel"]
    # float32 channels: the magnification rounded to 6e-8 relative, the landing likewise
    assert mu["parity_mismatch"] == 0 and mu["interior"]["p99"] <= 1e-3
    os.remove(os.path.join(d, "answer.exr"))
    np.savez(os.path.join(d, "answer.npz"), status=np.asarray(r.status),
             landing=np.asarray(r.landing), magnification=np.asarray(r.magnification))  # fmt: skip
    assert _cli.main(["score", ex, "--name", "mine", "--out", str(tmp_path / "n"),
                      "--no-progress"]) == 0  # fmt: skip
    mu2 = json.loads((tmp_path / "n" / "score.json").read_text())["results"][0]["summary"]
    assert mu2["mu_rel"]["all"]["count"] == mu["all"]["count"]
