"""Issue 7: the reference sharded over local devices and spread over processes gives the
single-device result. Each case runs tests/scale_worker.py in fresh processes (the device
count is fixed when JAX starts) and compares with the same work done here on one device."""

import json
import os
import socket
import subprocess
import sys

import numpy as np
import pytest
import scale_worker  # tests/ is on sys.path (pytest's rootdir conftest)

from benchmarks.harness._metrics import reference_uncertainty

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def _env(**extra):
    env = {k: v for k, v in os.environ.items() if not k.startswith("BH_")}
    return {**env, "JAX_ENABLE_X64": "1", "PYTHONPATH": ROOT, **extra}


@pytest.fixture(scope="module")
def single():
    import jax

    assert len(jax.local_devices()) == 1 and jax.process_count() == 1
    return scale_worker.results()


def _load(prefix, i=0):
    with np.load(f"{prefix}.{i}.npz") as z:
        return {k: z[k] for k in z.files}


def _compare(a, b, exact_elliptic):
    """Statuses identical. Landing points: the elliptic formulation is bit-identical with
    the same per-device batch; when the partitioned program is compiled for another batch,
    rounding may differ by a few ulp in b, which moves the landing point by the reference's
    own float64 uncertainty 1e-15 exp(dphi - 2) (docs/physics.md §10; measured 1.1e-14
    here): bound 10x that plus 1e-15 per pixel. The Kerr-Schild ODE at rtol 1e-12 moves by
    up to ~1e-12 (measured 1.1e-12) when rounding differs, as it does on one device between
    chunk sizes 128 and 256: bound 1e-10, the suite's formulation-agreement tolerance."""
    for form in ("elliptic", "kerr_schild"):
        np.testing.assert_array_equal(a[f"{form}_status"], b[f"{form}_status"])
        la, lb = a[f"{form}_landing"], b[f"{form}_landing"]
        np.testing.assert_array_equal(np.isnan(la), np.isnan(lb))
        d = np.where(np.isnan(la), 0.0, np.abs(la - lb)).max(axis=-1)
        if form == "kerr_schild":
            tol = 1e-10
        elif exact_elliptic:
            tol = 0.0
        else:
            tol = 10 * (1e-15 + reference_uncertainty(a[f"{form}_dphi"]))
        assert np.all(d <= tol), (form, d.max())
    np.testing.assert_array_equal(a["deflection_status"], b["deflection_status"])
    assert np.max(np.abs(a["deflection_dphi"] - b["deflection_dphi"])) <= 1e-10
    # fastpath.display on each device's rows runs the same per-row program (rows are
    # independent): bit-identical pixels.
    np.testing.assert_array_equal(a["frame"], b["frame"])


# ~35 s on 2 cores: in make test-all (make test keeps the two processes below, whose chunks
# are spread the same way over processes instead of devices)
@pytest.mark.slow
def test_two_virtual_devices_give_the_single_device_result(tmp_path, single):
    prefix = str(tmp_path / "two")
    env = _env(XLA_FLAGS="--xla_force_host_platform_device_count=2")
    subprocess.run(
        [sys.executable, os.path.join(HERE, "scale_worker.py"), prefix], env=env, check=True
    )
    two = _load(prefix)
    assert two["devices"].tolist() == [2, 1]  # really two devices, one process
    _compare(single, two, exact_elliptic=False)


def test_timing_uses_one_cpu_device_per_core(tmp_path):
    """`python -m benchmarks timing --cpu-devices 2` starts JAX with two CPU devices (one
    core each), over which fastpath.display splits the rows, and records the count."""
    out = tmp_path / "t"
    env = _env()
    env.pop("XLA_FLAGS", None)
    argv = ["timing", "--size", "16x8", "--config", "sigma", "--repeats", "1"]
    subprocess.run(
        [sys.executable, "-m", "benchmarks", *argv, "--cpu-devices", "2", "--out", str(out)],
        env=env,
        cwd=ROOT,
        check=True,
        capture_output=True,
    )
    with open(out / "timing.json") as f:
        doc = json.load(f)
    assert doc["provenance"]["local_devices"] == 2
    assert doc["configs"]["sigma"]["frame_ms"] > 0


def _free_port():
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


def _run_two_processes(args) -> list:
    """`python *args` as processes 0 and 1 of a jax.distributed job on localhost; exit codes."""
    port = _free_port()
    procs = [
        subprocess.Popen(
            [sys.executable, *args],
            env=_env(
                BH_COORDINATOR=f"localhost:{port}", BH_NUM_PROCESSES="2", BH_PROCESS_ID=str(i)
            ),
            cwd=ROOT,
        )
        for i in range(2)
    ]
    try:
        return [p.wait(timeout=600) for p in procs]
    finally:
        for p in procs:
            p.kill()


@pytest.mark.slow  # ~64 s here (two jax.distributed processes start and compile); test-all
def test_two_processes_on_localhost_give_the_single_process_result(tmp_path, single):
    """jax.distributed with 2 CPU processes (gloo collectives): chunks spread over the
    processes and exchanged; each process ends with the whole frame."""
    prefix = str(tmp_path / "mp")
    assert _run_two_processes([os.path.join(HERE, "scale_worker.py"), prefix]) == [0, 0]
    for i in range(2):
        got = _load(prefix, i)
        assert got["devices"].tolist() == [1, 2]
        # Same chunks (128 rays) on one device each: bit-identical.
        _compare(single, got, exact_elliptic=True)


# 72 s on 2 cores: in make test-all (multi-process rendering itself stays in make test, above)
@pytest.mark.slow
def test_a_sweep_spread_over_two_processes_gives_the_single_process_points(tmp_path, capsys):
    """`benchmarks sweep` under jax.distributed: point i on process i mod 2, the store as the
    meeting place, process 0 writing sweep.json; the points' error summaries equal a
    single-process run's (deterministic: same renders, same reference)."""
    from benchmarks import _cli

    argv = ["sweep", "--size", "16x9", "--factors", "root", "--repeats", "1", "--no-progress"]
    assert _cli.main([*argv, "--out", str(tmp_path / "one")]) == 0
    capsys.readouterr()
    shared = str(tmp_path / "two")
    assert _run_two_processes(["-m", "benchmarks", *argv, "--out", shared]) == [0, 0]
    docs = []
    for d in ("one", "two"):
        with open(tmp_path / d / "sweep.json") as f:
            docs.append(json.load(f))
    labels = [p["label"] for p in docs[0]["points"]]
    assert labels == ["thesis", "sigma", "thesis-root=linear"]
    assert [p["label"] for p in docs[1]["points"]] == labels
    for a, b in zip(docs[0]["points"], docs[1]["points"], strict=True):
        assert a["summary"] == b["summary"], a["label"]
