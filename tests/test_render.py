"""Whole-image reference renders and the demo command."""

import json
import os
import subprocess
import sys

import numpy as np

import reference
import scene as sc
from reference import Status


def _small(observer, r_sphere=30.0, **cam):
    cam = {"width": 24, "height": 16, "fov_deg": 100.0, **cam}
    return sc.Scene(
        sc.Schwarzschild(1.0),
        observer,
        sc.Sky(r_sphere, sc.procedural_texture(64, 32)),
        sc.Camera(**cam),
    )


def test_render_fields_and_statuses():
    res = reference.render(_small(sc.canonic(4.0)))
    assert res.status.shape == (16, 24) and res.landing.shape == (16, 24, 3)
    assert np.all(np.isfinite(res.colour)) and res.colour.dtype == np.float32
    c = res.counts()
    assert c["SPHERE"] > 0 and c["HOLE"] > 0 and c["MAX_STEPS"] == 0
    ok = np.asarray(res.status) == Status.SPHERE
    # Landing directions are unit vectors to rounding (a few ulp).
    np.testing.assert_allclose(
        np.linalg.norm(np.asarray(res.landing)[ok], axis=-1), 1.0, atol=1e-14
    )
    assert np.all(np.asarray(res.colour)[~ok] == 0)


def test_symmetric_scene_gives_symmetric_status():
    """Canonic observer on the equator looking at the centre: the status map is mirror
    symmetric left-right and up-down (pixel centres are symmetric about the image centre)."""
    s = np.asarray(reference.render(_small(sc.canonic(3.0), fov_deg=120.0)).status)
    np.testing.assert_array_equal(s, s[:, ::-1])
    np.testing.assert_array_equal(s, s[::-1, :])


def test_render_inside_and_across_the_horizon_is_finite():
    for obs in (sc.canonic(0.3), sc.fall(1.0, 3.0), sc.rain(0.5), sc.canonic(1 - 1e-6)):
        res = reference.render(_small(obs))
        for f in ("landing", "colour", "dphi"):
            assert np.all(np.isfinite(np.asarray(getattr(res, f)))), (obs.kind, f)
        assert res.counts()["MAX_STEPS"] == 0


def test_demo_command_writes_images(tmp_path):
    import OpenImageIO as oiio

    out = tmp_path / "demo"
    env = {**os.environ, "JAX_ENABLE_X64": "1"}
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "reference",
            "render",
            "--width",
            "32",
            "--height",
            "18",
            "--out",
            str(out),
            "--no-progress",
        ],
        capture_output=True,
        text=True,
        env=env,
        cwd=os.path.dirname(os.path.dirname(__file__)),
    )
    assert p.returncode == 0, p.stderr
    for name in ("image.exr", "image.png", "status.png", "status.exr"):
        inp = oiio.ImageInput.open(str(out / name))
        assert inp is not None, name
        spec = inp.spec()
        assert (spec.width, spec.height) == (32, 18), name
        inp.close()
    summary = json.loads((out / "render.json").read_text())
    assert sum(summary["status_counts"].values()) == 32 * 18
    assert summary["provenance"]["versions"]["jax"]


def test_demo_command_reports_bad_scene(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[observer]\nkind = "canonic"\nr = 1.0\n')
    p = subprocess.run(
        [sys.executable, "-m", "reference", "render", str(bad), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        env={**os.environ, "JAX_ENABLE_X64": "1"},
        cwd=os.path.dirname(os.path.dirname(__file__)),
    )
    assert p.returncode == 2 and "exactly on the horizon" in p.stderr
