"""The benchmark harness (issue 4): metrics on synthetic cases with known answers, the scene
catalogue, every CLI command on the catalogue at a reduced size, resume after an interrupt,
and the regression gate failing on a degraded configuration."""

import csv
import dataclasses
import json
import math
import os
import statistics

import numpy as np
import pytest

import analytic
import fastpath
import scene as sc
from benchmarks import _cli, renderers
from benchmarks.commands import _regress as rg
from benchmarks.harness import _catalogue as cat
from benchmarks.harness import _core, _metrics
from scene import RenderResult, Status

SIZE = "16x9"  # one size for every CLI test: the compiled programs are shared


def _run(capsys, *argv):
    rc = _cli.main([*argv, "--no-progress"])
    out = capsys.readouterr()
    return rc, out.out, out.err


# ---------------------------------------------------------------------------- metrics
def _rotated(n, theta):
    """Unit vectors a and b = a turned by theta (rad) about an axis normal to a."""
    rng = np.random.default_rng(1)
    a = rng.normal(size=(n, 3))
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    p = np.cross(a, rng.normal(size=(n, 3)))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    b = np.cos(theta)[:, None] * a + np.sin(theta)[:, None] * p
    return a, b


def test_angular_error_and_stats_known_angles():
    theta = np.concatenate([np.geomspace(1e-9, 1e-3, 50), np.linspace(0.1, math.pi - 1e-6, 50)])
    a, b = _rotated(theta.size, theta)
    err = _metrics.angular_error(a[None], b[None], np.ones((1, theta.size), bool))[0]
    # atan2(|a x b|, a.b) is accurate to a few ulp of 1 absolute at every angle (the vectors'
    # own rounding, 1.1e-16 per component): 1e-15 rad. arccos(a.b) would give 0 for 1e-9.
    np.testing.assert_allclose(err, theta, rtol=0, atol=1e-15)
    b[3] = np.nan
    err = _metrics.angular_error(a[None], b[None], np.ones((1, theta.size), bool))[0]
    assert err[3] == math.pi and np.isfinite(err).all()
    st = _metrics.stats(theta)
    assert st["count"] == theta.size
    assert st["median"] == np.percentile(theta, 50) and st["max"] == theta.max()
    assert st["p99.9"] == np.percentile(theta, 99.9)
    assert _metrics.stats([])["median"] is None


def test_confusion_and_edge_band():
    ref = np.zeros((6, 10), np.int32)
    ref[:, 5:] = Status.HOLE
    fast = ref.copy()
    fast[0, 5] = Status.SPHERE  # one HOLE pixel read as SPHERE
    fast[5, 9] = Status.ESCAPE
    cm = _metrics.confusion(ref, fast)
    assert cm[Status.SPHERE, Status.SPHERE] == 30
    assert cm[Status.HOLE, Status.SPHERE] == 1 and cm[Status.HOLE, Status.ESCAPE] == 1
    assert cm.sum() == 60 and cm[Status.HOLE, Status.HOLE] == 28
    ref2 = np.zeros((4, 10), np.int32)
    ref2[:, 5:] = Status.HOLE
    for k in (0, 1, 3):
        band = _metrics.edge_band(ref2, ref2, k)
        cols = np.flatnonzero(band.any(axis=0))
        # edge pixels are columns 4 and 5; k pixels of Chebyshev distance widen both sides
        assert list(cols) == list(range(4 - k, 6 + k)) and band[:, cols].all()
    with pytest.raises(ValueError, match="band width"):
        _metrics.edge_band(ref2, ref2, -1)
    with pytest.raises(ValueError, match="status values"):
        _metrics.confusion(ref2, ref2 + 7)


def test_ciede2000_known_pair():
    import colour

    # Sharma, Wu & Dalal (2005), table 1, pair 1: Delta E00 = 2.0425 (4 decimals given).
    lab = np.array([[50.0, 2.6772, -79.7751], [50.0, 0.0, -82.7485]])
    wp = colour.RGB_COLOURSPACES["sRGB"].whitepoint
    # Invert colour-science's own RGB -> XYZ matrix (its XYZ -> RGB matrix is the published,
    # rounded inverse, a round trip through which moves L*a*b* by 4e-3).
    m = colour.RGB_COLOURSPACES["sRGB"].matrix_RGB_to_XYZ
    rgb = colour.Lab_to_XYZ(lab, wp) @ np.linalg.inv(m).T
    np.testing.assert_allclose(_metrics.linear_srgb_to_lab(rgb), lab, atol=1e-10)
    de = _metrics.delta_e_2000(rgb[:1], rgb[1:])
    assert abs(de[0] - 2.0425) < 6e-5  # the table's rounding to 4 decimals (5e-5)
    assert np.all(_metrics.delta_e_2000(rgb, rgb) == 0.0)


def test_compare_on_a_synthetic_pair():
    h, w = 5, 8
    theta = np.linspace(1e-6, 1e-2, h * w)
    a, b = _rotated(h * w, theta)
    status = np.zeros((h, w), np.int32)
    status[:, -1] = Status.HOLE
    z = np.zeros((h, w))
    col = np.full((h, w, 3), 0.5, np.float32)

    def result(land, st):
        return RenderResult(st, land.reshape(h, w, 3), col, z, z, z.astype(np.int32), z, z)

    fast_status = status.copy()
    fast_status[0, 0] = Status.HOLE
    summary, maps = _metrics.compare(result(a, status), result(b, fast_status), band=1)
    both = (status == 0) & (fast_status == 0)
    t = theta.reshape(h, w)
    assert summary["misclassified"] == 1
    assert summary["error_rad"]["all"]["count"] == both.sum()
    assert abs(summary["error_rad"]["all"]["max"] - t[both].max()) < 1e-15
    edge = maps["edge"]
    assert summary["error_rad"]["edge"]["count"] + summary["error_rad"]["interior"]["count"] == (
        both.sum()
    )
    assert abs(summary["error_rad"]["interior"]["max"] - t[both & ~edge].max()) < 1e-15
    assert summary["delta_e_2000"]["max"] == 0.0
    img, chans = _metrics.error_image(maps)
    assert img.shape == (h, w, 4) and chans[0] == "error_rad" and img[0, 0, 1] == 1.0


def test_reference_uncertainty_predicts_the_sensitivity_of_dphi():
    import jax
    import jax.numpy as jnp

    import scene as sc

    swept = jax.jit(analytic.swept_angle, static_argnums=4)  # eager Carlson loops take 16 s
    bc = sc.critical_impact(1.0)
    for r_obs, rel in ((4.0, 1e-8), (4.0, 1e-12), (10.0, 1e-10)):
        b = jnp.asarray(bc * (1 + rel))
        args = (jnp.asarray(1 / r_obs), jnp.asarray(1 / 50.0))
        _, d0 = swept(*args, b, jnp.asarray(False), 1.0)
        _, d1 = swept(*args, b * (1 + _metrics.REFERENCE_B_RTOL), jnp.asarray(False), 1.0)
        measured = abs(float(d1 - d0))
        predicted = float(_metrics.reference_uncertainty(float(d0)))
        # dphi = -ln|b/b_c - 1| + c with c in [1.6, 2.4] over the geometries of
        # docs/physics.md §10, against the estimate's c = 2: a factor e^0.4 = 1.5 either way,
        # and the perturbation's own rounding (1e-16 of 1e-15) adds 10%: bound 2x.
        assert predicted / 2 < measured < 2 * predicted, (r_obs, rel, measured, predicted)


def test_pareto_blockiness_shadow_jitter():
    t = [1.0, 2.0, 3.0, 2.5, 4.0, np.nan]
    e = [5.0, 3.0, 1.0, 3.5, 1.0, 0.1]
    assert list(_metrics.pareto_front(t, e)) == [True, True, True, False, False, False]
    yy, xx = np.mgrid[0:20, 0:30]
    b = _metrics.blockiness(0.25 * xx, np.ones((20, 30), bool))
    # a ramp of 0.25 table intervals per pixel: every pixel reads s = 0.25, so one interval
    # covers 4 pixels and all are undersampled
    assert b["samples_per_pixel_median"] == 0.25 and b["undersampled_fraction"] == 1.0
    assert b["pixels_per_sample_p99"] == 4.0 and b["intervals_spanned"] == 0.25 * 29
    flat = _metrics.blockiness(np.zeros((4, 4)), np.ones((4, 4), bool))
    assert flat["pixels_per_sample_p99"] is None and flat["intervals_spanned"] == 0.0
    disc = np.where((yy - 9.5) ** 2 + (xx - 14.5) ** 2 < 36.0, Status.HOLE, Status.SPHERE)
    r = _metrics.shadow_radius_px(disc)
    assert abs(r - math.sqrt(np.sum(disc == Status.HOLE) / math.pi)) < 1e-12
    j = _metrics.jitter([1.0, 2.5, 3.0, 4.5], [1.0, 2.0, 3.0, 4.0])
    assert j["diff_max_px"] == 0.5 and abs(j["diff_rms_px"] - math.sqrt(0.125)) < 1e-15
    assert j["roughness_reference_px"] == 0.0 and j["roughness_fast_px"] > 0.9


# ---------------------------------------------------------------------------- catalogue
def test_catalogue_covers_the_required_scenes():
    names = cat.names()
    for needed in (
        "typical",
        "far-1e4",
        "far-1e6",
        "photon-sphere",
        "horizon-out-1e-2",
        "horizon-out-1e-6",
        "horizon-in-1e-2",
        "horizon-in-1e-6",
        "interior-0.1",
        "fall-crossing",
        "orbit",
        "grazing-edge",
        "sphere-inside",
        "asymptotic",
    ):
        assert needed in names
    r_of = {n: float(cat.load(n).frames[0].observer.r) for n in names}
    assert r_of["far-1e6"] == 1e6 and r_of["photon-sphere"] == 1.5 and r_of["interior-0.1"] == 0.1
    assert r_of["horizon-in-1e-6"] == 1 - 1e-6 and r_of["horizon-out-1e-2"] == 1 + 1e-2
    assert math.isinf(float(cat.load("asymptotic").frames[0].r_sphere))
    s = cat.load("sphere-inside").frames[0]
    assert float(s.r_sphere) < float(s.observer.r)
    fall = cat.load("fall-crossing", width=8, height=4)
    frs = [float(f.observer.r) for f in fall.frames]
    assert fall.is_sequence and max(frs) > 1.0 > min(frs) and 1.0 in frs
    assert all(f.camera.width == 8 for f in fall.frames) and len(set(fall.hashes)) == len(frs)
    assert cat.load("typical", width=8).hashes != cat.load("typical", width=9).hashes
    assert cat.load("orbit").frames[0].observer.kind == "orbit"


def test_catalogue_bad_input(tmp_path):
    with pytest.raises(ValueError, match="unknown scene 'nope'.*catalogue: asymptotic"):
        cat.load("nope")
    p = tmp_path / "s.toml"
    p.write_text('[observer]\nkind = "canonic"\nr = 4.0\n[sequence]\nfield = "observer.r"\n')
    with pytest.raises(ValueError, match="exactly 'field' and 'values'"):
        cat.load(str(p))
    p.write_text('[sequence]\nfield = "bogus"\nvalues = [1.0]\n')
    with pytest.raises(ValueError, match="section.key"):
        cat.load(str(p))
    p.write_text('[observer]\nkind = "canonic"\nr = -4.0\n')
    with pytest.raises(ValueError, match=r"scene 's'.*observer"):
        cat.load(str(p))
    with pytest.raises(ValueError, match="width must be an integer"):
        cat.load("typical", width=0)


# ---------------------------------------------------------------------------- CLI
# The scenes make test's compare checks by name (provenance, the CSV, g on the shifted orbit,
# the maps); every other catalogue scene, and the thesis's refusals at r = R in the falls, go
# through regress in make test and through compare in the slow whole-catalogue test below
# (CI's 12-minute aim: the falls' frames doubled this test's 75 s).
COMPARE_SCENES = ["typical", "orbit-doppler"]


def test_compare_and_resume(tmp_path, capsys):
    _compare_and_resume(tmp_path, capsys, COMPARE_SCENES)


@pytest.mark.slow
def test_compare_whole_catalogue_and_resume(tmp_path, capsys):
    _compare_and_resume(tmp_path, capsys, [])


def _compare_and_resume(tmp_path, capsys, scenes):
    out = str(tmp_path / "cmp")
    rc, text, _ = _run(capsys, "compare", *scenes, "--size", SIZE, "--out", out)
    n_frames = sum(len(cat.load(n).frames) for n in (scenes or cat.names()))
    assert rc == 0 and f"{2 * n_frames} computed, 0 reused" in text
    with open(os.path.join(out, "compare.json")) as f:
        doc = json.load(f)
    prov = doc["provenance"]
    for k in ("commit", "versions", "device", "platform", "cpu"):
        assert k in prov
    assert set(prov["cpu"]) == {"model_name", "family", "model", "extensions"}
    assert len(doc["results"]) == 2 * n_frames
    refused = [r for r in doc["results"] if r["refused"]]
    # only the thesis at r = R exactly (the falls' frames at r = 1.0) is refused
    expected = [("fall-crossing[4]", "thesis"), ("fall-doppler[2]", "thesis")]
    names = scenes or cat.names()
    expected = [e for e in expected if e[0].split("[")[0] in names]
    assert [(r["frame"], r["config_name"]) for r in refused] == expected
    typ = next(r for r in doc["results"] if r["frame"] == "typical" and r["config_name"] == "sigma")
    s = typ["summary"]
    assert s["reference_ill_conditioned"] >= 0
    for band in ("all", "edge", "interior", "conditioned"):
        assert set(s["error_rad"][band]) >= {"count", "median", "p90", "p99", "p99.9", "max"}
    assert len(s["confusion"]) == len(Status) and s["pixels"] == 144
    assert typ["scene_hash"] == cat.load("typical", width=16, height=9).hashes[0]
    with open(os.path.join(out, "compare.csv")) as f:
        rows = list(csv.DictReader(f))
    row = next(r for r in rows if r["frame"] == "typical" and r["config"] == "sigma")
    assert float(row["err_all_max"]) == s["error_rad"]["all"]["max"]
    assert int(row["misclassified"]) == s["misclassified"]
    # g is scored on the shifted scenes only, in the summary, the CSV and the error map
    for r in doc["results"]:
        if r["summary"] is not None:
            shifted = "doppler" in r["frame"]
            assert (r["summary"]["g_rel"] is not None) == shifted, r["frame"]
    orb = next(r for r in doc["results"] if r["frame"] == "orbit-doppler" and r["config_name"]
               == "sigma")  # fmt: skip
    row = next(r for r in rows if r["frame"] == "orbit-doppler" and r["config"] == "sigma")
    assert float(row["g_rel_all_p99"]) == orb["summary"]["g_rel"]["all"]["p99"]
    assert row["g_rel_all_p99"] and not next(
        r for r in rows if r["frame"] == "typical" and r["config"] == "sigma"
    ).get("g_rel_all_p99")
    import OpenImageIO as oiio

    g_map = oiio.ImageInput.open(os.path.join(out, "maps", "sigma", "orbit-doppler.exr"))
    assert "g_rel" in g_map.spec().channelnames
    g_map.close()

    inp = oiio.ImageInput.open(os.path.join(out, "maps", "sigma", "typical.exr"))
    spec = inp.spec()
    px = np.asarray(inp.read_image("float")).reshape(9, 16, spec.nchannels)
    inp.close()
    # OpenEXR stores channels sorted by name: look them up by name
    assert sorted(spec.channelnames) == ["delta_e_2000", "edge_band", "error_rad", "misclassified"]
    assert spec.getattribute("scene_hash") == typ["scene_hash"]
    err = px[..., spec.channelindex("error_rad")]
    # float32 EXR of the float64 maximum: equal to float32 rounding (relative 6e-8)
    assert abs(err.max() - s["error_rad"]["all"]["max"]) <= 1e-7 * err.max()
    assert px[..., spec.channelindex("misclassified")].sum() == s["misclassified"]
    rc, text, _ = _run(capsys, "compare", *scenes, "--size", SIZE, "--out", out)
    assert rc == 0 and f"0 computed, {2 * n_frames} reused" in text


def test_interrupted_compare_resumes(tmp_path, capsys, monkeypatch):
    out = str(tmp_path / "cmp")
    real = _core.compare_frame
    calls = []

    def flaky(*a, **k):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*a, **k)

    monkeypatch.setattr(_core, "compare_frame", flaky)
    rc, _, err = _run(capsys, "compare", "typical", "orbit", "--size", SIZE, "--out", out)
    assert rc == 130 and "rerun the same command to resume" in err
    assert len(os.listdir(os.path.join(out, "results"))) == 2
    monkeypatch.setattr(_core, "compare_frame", real)
    rc, text, _ = _run(capsys, "compare", "typical", "orbit", "--size", SIZE, "--out", out)
    assert rc == 0 and "2 computed, 2 reused" in text


def test_edited_code_is_never_scored_from_an_earlier_runs_units(tmp_path, capsys, monkeypatch):
    """Stored units and reference renders under --out are keyed by the code that made them:
    after an edit of the suite (a new fingerprint) a rerun recomputes all of them; an edit of a
    plugin's file changes its digest even when its version string stays."""
    out = str(tmp_path / "cmp")
    rc, text, _ = _run(capsys, "compare", "typical", "--size", SIZE, "--out", out)
    assert rc == 0 and "2 computed, 0 reused" in text
    monkeypatch.setattr(_core, "code_fingerprint", lambda packages=(): f"edited{packages}")
    rc, text, _ = _run(capsys, "compare", "typical", "--size", SIZE, "--out", out)
    assert rc == 0 and "2 computed, 0 reused" in text
    # one reference render per version of the reference's code, none overwritten
    assert len(os.listdir(os.path.join(out, "reference-cache"))) == 2

    # the fingerprint follows the sources: a copy of a package, then one edited byte
    root = tmp_path / "suite"
    (root / "scene").mkdir(parents=True)
    (root / "scene" / "a.py").write_text("x = 1\n")
    monkeypatch.undo()
    monkeypatch.setattr(_core, "_SUITE_ROOT", str(root))
    _core.code_fingerprint.cache_clear()
    try:
        before = _core.code_fingerprint(("scene",))
        _core.code_fingerprint.cache_clear()
        (root / "scene" / "a.py").write_text("x = 2\n")
        assert _core.code_fingerprint(("scene",)) != before
    finally:
        monkeypatch.undo()
        _core.code_fingerprint.cache_clear()

    plugin = tmp_path / "mine.py"
    plugin.write_text("from peers.weak_field import WeakField\nclass Mine(WeakField):\n"
                      "    name = 'mine'\nrenderer = Mine()\n")  # fmt: skip
    first = _core.renderer_code(renderers.load(f"{plugin}:renderer"))
    plugin.write_text(plugin.read_text() + "# an edit, same version\n")
    again = _core.renderer_code(renderers.load(f"{plugin}:renderer"))
    assert first is not None and again != first


def test_render_command(tmp_path, capsys):
    out = str(tmp_path / "r")
    rc, _, _ = _run(capsys, "render", "typical", "--size", SIZE, "--out", out)
    assert rc == 0
    for f in ("image.exr", "image.png", "status.png", "render.json"):
        assert os.path.isfile(os.path.join(out, "typical", f))
    rc, _, _ = _run(
        capsys,
        "render",
        "fall-crossing",
        "--renderer",
        "fast",
        "--config",
        "thesis",
        "--size",
        SIZE,
        "--out",
        out,
    )
    assert rc == 0
    with open(os.path.join(out, "fall-crossing-4", "render.json")) as f:
        info = json.load(f)
    assert "canonic observer" in info["refused"]  # r = R: refused with the reason, not lost
    assert os.path.isfile(os.path.join(out, "fall-crossing-3", "image.exr"))


def test_sweep_command(tmp_path, capsys):
    out = str(tmp_path / "sw")
    rc, text, _ = _run(
        capsys,
        "sweep",
        "--size",
        SIZE,
        "--factors",
        "root,scheme,exact",
        "--repeats",
        "1",
        "--out",
        out,
    )
    assert rc == 0
    with open(os.path.join(out, "sweep.json")) as f:
        doc = json.load(f)
    labels = [p["label"] for p in doc["points"]]
    assert labels == [
        "thesis",
        "sigma",
        "thesis-root=linear",
        "thesis-scheme=rk2",
        "thesis-scheme=verlet",
        "exact",
    ]
    for p in doc["points"]:
        assert p["timing"]["frame_ms"] > 0 and "p99" in p["summary"]["error_rad"]["all"]
    # "exact" has the smallest p99 of all points, so it is on the front whatever its time
    assert "exact" in doc["pareto_p99"]
    t = [p["timing"]["frame_ms"] for p in doc["points"]]
    e = [p["summary"]["error_rad"]["all"]["p99"] for p in doc["points"]]
    assert [p["pareto_p99"] for p in doc["points"]] == list(_metrics.pareto_front(t, e))
    with open(os.path.join(out, "sweep.csv")) as f:
        assert len(list(csv.DictReader(f))) == len(labels)
    rc, _, err = _run(capsys, "sweep", "--factors", "bogus", "--out", out)
    assert rc == 2 and "unknown sweep factor" in err


def test_horizon_command(tmp_path, capsys):
    out = str(tmp_path / "hz")
    rc, _, _ = _run(
        capsys, "horizon", "--size", SIZE, "--max-k", "1", "--frames", "3", "--out", out
    )
    assert rc == 0
    with open(os.path.join(out, "horizon.json")) as f:
        doc = json.load(f)
    pts = {(p["observer"], p["r_over_R_minus_1"], p["config_name"]): p for p in doc["points"]}
    for obs in ("canonic", "rain"):
        for x in (0.1, -0.1):
            for c in ("thesis", "sigma"):
                assert pts[(obs, x, c)]["summary"]["pixels"] == 144
                assert "undersampled_fraction" in pts[(obs, x, c)]["blockiness"]
    assert pts[("rain", 0.0, "thesis")]["refused"] and pts[("rain", 0.0, "sigma")]["summary"]
    traj = doc["shadow_trajectory"]
    assert len(traj["frames"]) == 3 and set(traj["jitter"]) == {"thesis", "sigma"}
    assert all(f["shadow_radius_px_reference"] > 0 for f in traj["frames"])
    for f in ("horizon.csv", "shadow.csv"):
        assert os.path.isfile(os.path.join(out, f))


def test_timing_command(tmp_path, capsys):
    out = str(tmp_path / "t")
    rc, text, _ = _run(
        capsys,
        "timing",
        "--size",
        SIZE,
        "--repeats",
        "2",
        "--config",
        "thesis",
        "--config",
        "sigma",
        "--out",
        out,
    )
    assert rc == 0 and "fps" in text
    with open(os.path.join(out, "timing.json")) as f:
        doc = json.load(f)
    assert doc["budget_ms"] == 16.0 and doc["provenance"]["device"]
    for c in ("thesis", "sigma"):
        t = doc["configs"][c]
        assert len(t["shade_runs_ms"]) == 2 and t["shade_first_call_s"] > 0
        # The whole frame (table build then per-pixel work) is timed as one: its median is
        # frame_ms, the parts' medians add up to parts_ms.
        assert len(t["frame_runs_ms"]) == 2
        assert t["frame_ms"] == statistics.median(t["frame_runs_ms"])
        assert t["frame_p10_ms"] <= t["frame_ms"] <= t["frame_p90_ms"]
        assert t["frame_min_ms"] == min(t["frame_runs_ms"])
        assert abs(t["parts_ms"] - t["table_build_ms"] - t["shade_ms"]) < 1e-9
        assert t["within_budget"] == (t["frame_ms"] <= 16.0)
    assert doc["configs"]["sigma"]["per_pixel"].startswith("frame")


def test_xla_costs_benchmark_records_every_unit_cost(tmp_path):
    """`benchmarks.bench.xla_costs` (the unit costs behind docs/performance.md) at a small
    size: every operation and gather is present with how it was measured, and the directly
    timed quantities (a copy, the gathers, a dispatch) are positive; chain differences may
    come out at or below zero at this size (noise against a few microseconds), so they are
    only required to be finite."""
    from benchmarks.bench import xla_costs as bx

    argv = ["--out", str(tmp_path), "--width", "64", "--height", "36", "--repeats", "2"]
    assert bx.main(argv) == 0
    with open(tmp_path / "xla_costs.json") as f:
        doc = json.load(f)
    assert doc["elements"] == 64 * 36 and doc["provenance"]["device"]
    costs = doc["costs_ms"]
    assert set(bx._OPS) <= set(costs) and set(bx._OPS) == set(doc["methods"])
    assert all(math.isfinite(v) for v in costs.values())
    direct = [k for k in costs if k.startswith(("gather", "read", "dispatch"))]
    assert len(direct) == 6 and all(costs[k] > 0 for k in direct)


def test_cli_bad_input(capsys):
    rc, _, err = _run(capsys, "compare", "typical", "--config", "nope")
    assert rc == 2 and "unknown renderer 'nope'" in err
    rc, _, err = _run(capsys, "compare", "typical", "--set", "thesis.bogus=1")
    assert rc == 2 and "no field 'bogus'" in err
    rc, _, err = _run(capsys, "compare", "typical", "--set", "thesis.table_size=abc")
    assert rc == 2 and "not a valid int" in err
    with pytest.raises(SystemExit):
        _cli.main(["compare", "--size", "16by9"])
    assert "WIDTHxHEIGHT" in capsys.readouterr().err


def test_one_writer_of_a_commands_results(tmp_path, capsys):
    """write_results: <name>.json with the provenance (the writer's alone: a document with
    its own is refused), <name>.csv and the further tables, and the line saying so."""
    from benchmarks.harness._output import write_results

    out = str(tmp_path / "o")
    paths = write_results(out, "cmd", {"a": 1}, [{"x": 1, "y": 2.5}],
                          tables={"more.csv": [{"z": "q"}]}, also=["maps/"])  # fmt: skip
    assert [os.path.basename(p) for p in paths] == ["cmd.json", "cmd.csv", "more.csv"]
    with open(paths[0]) as f:
        doc = json.load(f)
    assert set(doc) == {"provenance", "a"} and doc["provenance"]["versions"]["jax"]
    with open(paths[1]) as f:
        assert list(csv.DictReader(f)) == [{"x": "1", "y": "2.5"}]
    assert capsys.readouterr().out.strip().endswith("cmd.json, cmd.csv, more.csv, maps/")
    with pytest.raises(ValueError, match="its own 'provenance'"):
        write_results(out, "cmd", {"provenance": {}}, [])


# ---------------------------------------------------------------------------- gate
def test_regress_gate(tmp_path, capsys):
    base = str(tmp_path / "baselines")
    common = [
        "typical",
        "orbit",
        "--size",
        SIZE,
        "--baselines",
        base,
        "--out",
        str(tmp_path / "rg"),
    ]
    rc, _, err = _run(capsys, "regress", *common)
    assert rc == 2 and "--update" in err  # no baseline yet: a clear error, nothing written
    assert not os.path.exists(base)
    rc, _, _ = _run(capsys, "regress", *common, "--update")
    assert rc == 0
    with open(os.path.join(base, "thesis.json")) as f:
        written = f.read()
    doc = json.loads(written)
    assert doc["provenance"]["versions"]["jax"] and set(doc["frames"]) == {"typical", "orbit"}
    rc, text, _ = _run(capsys, "regress", *common)
    assert rc == 0 and "0 failure(s)" in text
    # A deliberately degraded thesis configuration (N = 250 table samples instead of 2000):
    # the table spacing grows 8x, the linear-interpolation error 64x; the gate must fail and
    # name the scene and the metric.
    rc, text, err = _run(capsys, "regress", *common, "--set", "thesis.table_size=250")
    assert rc == 1
    assert "scene 'typical', config 'thesis': metric error" in err
    # the changed setting is one failure of the renderer, named once, not once per frame, and
    # the counts add up: 2 frames x 2 renderers checked, the thesis's 2 failed
    assert err.count("settings differ") == 1 and "table_size: 2000 -> 250" in err
    assert "regress: 4 frame x renderer checks, 2 passed, 2 failed;" in text
    assert "1 of them renderer-level" in text
    # regress.csv: the same verdicts, one row per frame x renderer, beside regress.json
    with open(tmp_path / "rg" / "regress.csv") as f:
        verdict = {(r["frame"], r["renderer"]): r for r in csv.DictReader(f)}
    assert {k: r["result"] for k, r in verdict.items()} == {
        ("typical", "thesis"): "fail", ("orbit", "thesis"): "fail",
        ("typical", "sigma"): "pass", ("orbit", "sigma"): "pass",
    }  # fmt: skip
    assert "metric error" in verdict[("typical", "thesis")]["first_failure"]
    with open(tmp_path / "rg" / "regress.json") as f:
        assert json.load(f)["provenance"]["versions"]["jax"]  # the one writer's
    # frames the baselines do not hold: one failure of the renderer, naming them
    rc, text, err = _run(capsys, "regress", "typical", "orbit", "far-1e4", *common[2:])
    assert rc == 1 and err.count("have no baseline") == 2  # thesis and sigma, once each
    assert "1 frame(s) have no baseline (far-1e4); its baselines hold 2 frame(s)" in err
    assert "6 frame x renderer checks, 4 passed, 2 failed (2 of them without a baseline)" in text
    with open(os.path.join(base, "thesis.json")) as f:
        assert f.read() == written  # never overwritten without --update
    failures, _ = rg.regress(
        {"sigma": renderers.resolve(["sigma"], ["sigma.grading=1"])["sigma"]},
        baselines=base,
        scenes=["typical"],
        out=str(tmp_path / "rg2"),
    )
    assert any("metric error" in f and "'typical'" in f for f in failures)
    doc["format_version"] = 0
    with open(os.path.join(base, "thesis.json"), "w") as f:
        json.dump(doc, f)
    rc, _, err = _run(capsys, "regress", *common)
    assert rc == 2 and "incompatible version" in err


def test_update_refuses_a_frame_whose_fate_rounding_decides(tmp_path, capsys):
    """A static observer at 3 R sees the shadow's edge at 45 deg; at 16x9 with a 90 deg field
    the middle row's pixel 12 looks along x = 1, y = 0, exactly 45 deg from the centre: its
    fate is rounding's (reference.uncertainty inf), another CPU may decide it otherwise, so
    --update refuses the frame and writes nothing; a degree of yaw moves it off the edge."""
    text = """[sky]\nr_sphere = inf\n[observer]\nkind = "canonic"\nr = 3.0\n[camera]
fov_deg = 90.0\nyaw_deg = {yaw}\n"""
    for yaw, want in ((0.0, 2), (1.0, 0)):
        p = tmp_path / f"edge-{yaw:g}.toml"
        p.write_text(text.format(yaw=yaw))
        base = str(tmp_path / f"b{yaw:g}")
        out = str(tmp_path / "o")
        rc, _, err = _run(capsys, "regress", str(p), "--size", SIZE, "--baselines", base,
                          "--config", "sigma", "--update", "--out", out)  # fmt: skip
        if want:
            assert rc == 2 and "hold pixels whose fate the reference cannot certify" in err
            assert f"edge-0 ({want} px)" in err and not os.path.exists(base)
        else:
            assert rc == 0 and os.path.isfile(os.path.join(base, "sigma.json"))


def test_own_rounding_is_the_configurations_float32_rounding():
    """sigma's float32 landing points against the same table read in float64: the median
    over pixels is a few float32 ulp of a unit vector (~20 rounded operations of <= 6e-8 rad:
    1.2e-6 worst case, amplified near the critical ray only), so it lies in (0, 1e-5]; a
    float64 configuration has none to report."""
    d = sc.default()
    s = dataclasses.replace(d, camera=dataclasses.replace(d.camera, width=24, height=14))
    r = rg.own_rounding(s, fastpath.FastConfig(table="sigma"))["rounding_rad"]
    assert r["count"] > 100 and 0.0 < r["median"] <= 1e-5 and r["max"] >= r["median"]
    f64 = rg.own_rounding(s, fastpath.FastConfig(table="sigma", dtype="float64"))
    assert f64 == {"rounding_rad": None, "rounding_statuses": 0}


def test_own_rounding_finds_the_statuses_the_thesis_float32_arccos_decides():
    """At 1e4 R the shadow is ~2.6e-4 rad across, the size of float32 arccos's step near
    psi = 0 (sqrt(2 * 2^-24) = 3.5e-4 rad), so the thesis's float32 and float64 pipelines
    must disagree on some statuses there; a float64 configuration has none by definition."""
    (s,) = cat.load("far-1e4", width=48, height=27).frames
    assert rg.own_rounding(s, fastpath.configurations()["thesis"])["rounding_statuses"] > 0
    assert rg.own_rounding(s, fastpath.configurations()["thesis-f64"])["rounding_statuses"] == 0


def test_check_frame_rules():
    st = {"count": 10, "median": 1e-6, "p90": 2e-6, "p99": 1e-5, "p99.9": 1e-4, "max": 1e-3}
    summ = {
        "status_counts_reference": {"SPHERE": 9},
        "confusion": [[9]],
        "misclassified": 0,
        "error_rad": {"all": st},
    }
    base = {"scene_hash": "a", "refused": None, "summary": summ}
    assert rg.check_frame("s", "c", base, base) == []
    within = json.loads(json.dumps(base))
    within["summary"]["error_rad"]["all"]["max"] = 1e-3 * 1.1  # exactly at base*(1+rel)
    assert rg.check_frame("s", "c", base, within) == []
    grown = json.loads(json.dumps(base))
    grown["summary"]["error_rad"]["all"]["median"] = 1e-6 * 1.02 + 1e-6 + 1e-9
    (msg,) = rg.check_frame("s", "c", base, grown)
    assert "scene 's'" in msg and "metric error median" in msg
    flipped = json.loads(json.dumps(base))
    flipped["summary"]["confusion"] = [[8]]
    assert "status confusion changed" in rg.check_frame("s", "c", base, flipped)[0]
    # Statuses the configuration's own rounding decides (it and its float64 twin disagree
    # there) may move between machines: 2 per such pixel (one entry down, one up).
    flipped["rounding_statuses"] = 1
    assert rg.check_frame("s", "c", base, flipped) == []
    flipped["summary"]["confusion"] = [[6]]  # 3 moved > 2 allowed
    assert "3 entries moved, 2 allowed" in rg.check_frame("s", "c", base, flipped)[0]
    moved = dict(base, scene_hash="b")
    assert "scene changed" in rg.check_frame("s", "c", base, moved)[0]
    # The configuration's own rounding widens each statistic's tolerance by 2 r (the
    # baseline's machine and this one each round by about r).
    rounded = json.loads(json.dumps(grown))
    rounded["rounding_rad"] = dict(st, median=1e-9)
    assert rg.check_frame("s", "c", base, rounded) == []
    rounded["rounding_rad"]["median"] = 0.4e-9  # 2 r = 0.8e-9 < the 1e-9 of growth
    (msg,) = rg.check_frame("s", "c", base, rounded)
    assert "2 x rounding" in msg


def test_settings_added_after_a_baseline_leave_it_valid_at_their_defaults():
    """A FastConfig field added to the suite later (issue 19's study fields) is absent from
    older baselines: at its default it is a note, not a change; set otherwise it is a change."""
    import dataclasses

    from benchmarks import renderers
    from benchmarks.commands import _regress

    thesis = renderers.builtins()["thesis"]
    old = {k: v for k, v in renderers.config_of(thesis).items() if k != "arithmetic"}
    diff, added = _regress.config_changes(old, thesis)
    assert diff == {} and added == {"arithmetic": "vector"}
    polar = renderers.FastRenderer("thesis", dataclasses.replace(thesis.config, arithmetic="polar"))
    diff, added = _regress.config_changes(old, polar)
    assert diff == {"arithmetic": (None, "polar")} and added == {}
    diff, _ = _regress.config_changes({**old, "step": 0.1}, thesis)
    assert set(diff) == {"step"}


def test_scene_set_overrides_a_field_in_every_scene():
    """compare --scene-set SECTION.KEY=VALUE: the value read as TOML, set before the scene is
    built (its hash changes with it); a malformed one, a section no scene has, or a disk
    field on a scene without a [disk] is refused, naming it."""
    assert cat.parse_override("disk.max_order=1") == ("disk.max_order", 1)
    assert cat.parse_override("disk.opacity = thin") == ("disk.opacity", "thin")
    a = cat.load("disk/face-on", width=4, height=3, disk=True)
    b = cat.load("disk/face-on", width=4, height=3, disk=True, overrides=[("disk.max_order", 1)])
    assert (a.frames[0].disk.max_order, b.frames[0].disk.max_order) == (2, 1)
    assert a.hashes != b.hashes
    with pytest.raises(ValueError, match="SECTION.KEY=VALUE"):
        cat.parse_override("disk.max_order")
    with pytest.raises(ValueError, match="has no \\[disk\\]"):
        cat.load("typical", width=4, height=3, overrides=[("disk.max_order", 1)])
    with pytest.raises(ValueError, match="section one of observer, camera, sky, spacetime, disk"):
        cat.load("typical", width=4, height=3, overrides=[("lens.k", 1)])
