"""`make bench-gpu` (issue 7) must run where OpenImageIO, colour-science and tqdm are absent:
here it runs on the CPU at a small size in a process where importing them fails, and its
JSON is checked for every configuration, the published method's rows and the reference's."""

import json
import os
import subprocess
import sys

import pytest

import fastpath
from benchmarks.bench.disk_frame import GPU_FRAMES

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

BLOCK = (
    "import sys\n"
    "for m in ('OpenImageIO', 'colour', 'tqdm'):\n"
    "    sys.modules[m] = None  # import raises ImportError\n"
    "from benchmarks.bench.gpu import main\n"
    "sys.exit(main(sys.argv[1:]))\n"
)


@pytest.mark.slow  # every configuration through the script, ~75 s: make test-all
def test_bench_gpu_runs_without_image_colour_or_progress_libraries(tmp_path):
    env = {**os.environ, "JAX_ENABLE_X64": "1", "PYTHONPATH": ROOT}
    argv = ["--out", str(tmp_path), "--size", "32x18", "--accuracy-size", "32x18"]
    argv += ["--repeats", "1", "--sample", "64", "--peer-table", "64x64", "--peer-dphi", "1e-3"]
    subprocess.run([sys.executable, "-c", BLOCK, *argv], env=env, check=True, cwd=ROOT)
    with open(tmp_path / "bench_gpu.json") as f:
        out = json.load(f)
    assert set(out["fast"]) == set(fastpath.configurations())
    for name, row in out["fast"].items():
        assert row["frame_ms"] > 0 and row["pixels"] == 32 * 18, name
    # The per-pixel elliptic variant against the elliptic reference: the same float64
    # formula through two camera paths, a few ulp (measured ~1e-16); 1e-10 is the suite's
    # formulation-agreement bound.
    assert out["fast"]["exact"]["error_rad"]["max"] <= 1e-10
    assert out["fast"]["exact"]["misclassified"] == 0
    assert out["reference"]["elliptic"]["rays_per_s"] > 0
    # the shift's paired cost, without colour-science (the GPU machine has none)
    assert set(out["shift"]["configs"]) == {"sigma", "thesis"}
    assert all(r["doppler_ms"] > 0 and r["none_ms"] > 0 for r in out["shift"]["configs"].values())
    # the disk's frame beside the sky-only one (issue 33), without colour-science either
    disk = out["disk_frame"]["sigma"]
    assert set(disk) == set(GPU_FRAMES)
    assert all(r["disk_ms"] > 0 and r["sky_ms"] > 0 and r["disk_table_ms"] > 0
               for r in disk.values())  # fmt: skip
    # the published method beside them, on the default scene or, where the paper's sky at
    # infinity declines its sky at 50 R, on the same view with the sky at infinity
    peers = out["peers"]
    assert set(peers) == {"bruneton2020", "bruneton2020-sphere"}
    assert peers["bruneton2020-sphere"]["scene"] == "default"
    assert "infinity" in peers["bruneton2020"]["default_scene_declined"]
    assert peers["bruneton2020"]["scene"] == "default, sky at infinity"
    for name, row in peers.items():
        assert row["frame_ms"] > 0 and row["pixels"] == 32 * 18, name
        assert row["renderer"]["config"]["width"] == 64 and row["precompute_s"] >= 0
        e = row["error_rad"]
        assert 0 <= e["median"] <= e["p99"] <= e["max"], name
    ks = out["reference"]["kerr_schild@1e-10"]
    assert ks["rays"] == 64 and ks["error_rad_vs_elliptic"]["max"] <= 1e-6  # rtol 1e-10 x windings
