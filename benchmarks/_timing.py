"""Timing helpers: the first call (trace + compile + run) apart from warm runs; every timed
call ends in block_until_ready (or device_get)."""

import json
import os
import statistics
import time

import jax


def time_calls(fn, repeats: int = 3) -> dict:
    """fn() -> result (blocked). Returns first-call seconds and warm min/median/all."""
    t0 = time.perf_counter()
    out = jax.block_until_ready(fn())
    first = time.perf_counter() - t0
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = jax.block_until_ready(fn())
        runs.append(time.perf_counter() - t0)
    return {
        "first_call_s": first,
        "warm_median_s": statistics.median(runs),
        "warm_min_s": min(runs),
        "warm_runs_s": runs,
        "result": out,
    }


def provenance() -> dict:
    import importlib.metadata as md
    import platform
    import subprocess

    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            check=False,
            cwd=os.path.dirname(__file__),
        ).stdout.strip()
    except OSError:
        commit = ""
    versions = {}
    for p in ("jax", "jaxlib", "diffrax", "equinox", "numpy", "OpenImageIO", "colour-science"):
        try:
            versions[p] = md.version(p)
        except md.PackageNotFoundError:
            versions[p] = None
    dev = jax.devices()[0]
    return {
        "commit": commit or None,
        "versions": versions,
        "python": platform.python_version(),
        "device": str(dev),
        "device_kind": dev.device_kind,
        "platform": dev.platform,
        "cpu_count": os.cpu_count(),
        "compilation_cache": bool(jax.config.jax_compilation_cache_dir),
    }


def write_json(path: str, obj) -> None:
    """Atomic JSON write: temporary file in the same folder, then rename."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w") as f:
        json.dump(obj, f, indent=2, sort_keys=True, default=float)
        f.write("\n")
    os.replace(tmp, path)
