"""Antialiasing that lensing does not break (issue 21, docs/physics.md §17): the star-field
sky, the reference's pixel integral with its error bar, the reference's and the fast path's
magnification against the closed form, the footprint filter's invariants, the `antialias`
command, and the unfiltered path untouched."""

import json
import math
import os

import jax.numpy as jnp
import numpy as np
import pytest

import fastpath
import reference
import scene as sc
from benchmarks import _antialias as aa
from benchmarks import _cli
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
    a, b = st.star_catalogue(5000, 3), st.star_catalogue(5000, 3)
    assert np.array_equal(a.directions, b.directions) and np.array_equal(a.flux, b.flux)
    assert not np.array_equal(a.directions, st.star_catalogue(5000, 4).directions)
    assert np.allclose(np.linalg.norm(a.directions, axis=-1), 1.0, rtol=0, atol=1e-15)
    assert a.magnitude.min() >= 0.0 and a.magnitude.max() <= st.MAG_LIMIT
    # unit-luminance colours: flux luminance is 10^(-0.4 m) REF_FLUX (float64 rounding)
    lum = a.flux @ sc.spectral_data()["rgb_to_xyz"][1]
    assert np.allclose(lum, 10 ** (-0.4 * a.magnitude) * st.REF_FLUX, rtol=1e-12, atol=0)
    assert np.all(a.flux >= 0)
    for w in (256, 1024):
        tex = st.star_texture(a, w, w // 2)
        omega = st.texel_solid_angles(w, w // 2)
        assert math.isclose(omega.sum() * w, 4 * math.pi, rel_tol=1e-12)
        total = np.einsum("hwc,h->c", tex.astype(np.float64), omega)
        # each texel is stored in float32 (relative rounding 2^-24); the sum of positive
        # terms keeps that relative bound
        assert np.allclose(total, a.flux.sum(axis=0), rtol=EPS32, atol=0)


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


def test_fast_magnification_agrees_with_the_reference_away_from_edges():
    """sigma-footprint's mu against the reference's on a lensed view. Away from the status
    edges the cubic table's landing error (below 1e-6 rad, tests/test_fastpath_sigma.py)
    varies over a table interval, which spans many pixels here, so the relative error of
    its derivative stays far below 1e-3; and the parity agrees everywhere both exist."""
    s = _stars_scene(48, 27, fov=90.0)
    m = reference.magnification(s)
    f = fastpath.render(s, "sigma-footprint")
    st_ = np.asarray(f.status)
    ok = m.ok & (st_ == Status.SPHERE)
    from benchmarks import _metrics

    interior = ok & ~_metrics.edge_band(np.where(m.ok, 0, 1), st_, 2)
    assert interior.sum() > 300
    mu = np.asarray(f.magnification, np.float64)
    rel = np.abs(mu[interior] / m.mu[interior] - 1)
    assert np.percentile(rel, 99) <= 1e-3, np.percentile(rel, 99)
    assert np.all(np.sign(mu[ok]) == np.sign(m.mu[ok]))
    assert np.all(mu[st_ != Status.SPHERE] == 0)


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
    # what the filter is for (issue 21): measured at this size NMSE 65.5 -> 0.71
    assert e_filt["nmse"] < 0.5 * e_plain["nmse"], (e_plain, e_filt)
    # status is the same arithmetic; the landing differs only by the cubic interpolant
    assert np.array_equal(np.asarray(plain.status), np.asarray(filt.status))
    assert plain.magnification is None


def test_footprint_configuration_rules():
    with pytest.raises(ValueError, match="footprint='aniso' differentiates the sigma"):
        fastpath.FastConfig(footprint="aniso")
    with pytest.raises(ValueError, match=r"probes must be an integer in \[1, 32\], got 0"):
        fastpath.FastConfig(table="sigma", footprint="aniso", probes=0)
    assert not fastpath.has_frame("sigma-footprint") and fastpath.has_frame("sigma")
    with pytest.raises(ValueError, match="filters each pixel's footprint"):
        fastpath.frame(_stars_scene(), "sigma-footprint")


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

    from benchmarks import _metrics

    out = tmp_path / "cmp"
    argv = ["compare", "typical", "--size", "24x14", "--config", "sigma-footprint",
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
    from benchmarks import _files, _harness

    ex = str(tmp_path / "ex")
    assert _cli.main(["export", ex, "typical", "--size", "24x14", "--no-progress"]) == 0
    (_e, _i, s, _h), = list(_files.scored_frames(ex))  # fmt: skip
    r = fastpath.render(s, "sigma-footprint")
    d = os.path.join(ex, _harness.file_stem(s.name))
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
