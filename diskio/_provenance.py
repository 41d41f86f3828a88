"""What every JSON result records about where it was made: commit (and whether the tree had
uncommitted changes), package versions, Python, the JAX device and the host CPU. Timings and
float32 results depend on the CPU (vector width, FMA), so it is named."""

import importlib.metadata as md
import os
import platform
import subprocess


def cpu_description() -> dict:
    """The host CPU as Linux reports it.

    Its model name, family/model numbers, and which of the vector extensions that change XLA
    CPU's code and float32 rounding it has. Timings and float32 results depend on it.

    **Returns:**

    A dict with "model_name", "family", "model" (str, None where /proc/cpuinfo is unavailable)
    and "extensions" (a list of "avx2", "fma", "avx512f" present).
    """
    info = {}
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if not line.strip():
                    break  # the first processor's block is enough
                k, _, v = line.partition(":")
                info[k.strip()] = v.strip()
    except OSError:
        pass
    flags = set(info.get("flags", "").split())
    return {
        "model_name": info.get("model name"),
        "family": info.get("cpu family"),
        "model": info.get("model"),
        "extensions": [x for x in ("avx2", "fma", "avx512f") if x in flags],
    }


def provenance() -> dict:
    """Where a result was made: recorded in every JSON result.

    **Returns:**

    A JSON-able dict: "commit" (None outside a git checkout), "uncommitted_changes" (whether
    the tracked files differ from it), "versions" of the suite's packages (None where not
    installed), "python", "device", "device_kind", "platform", "local_devices", "cpu_count",
    "cpu" (`cpu_description`) and "compilation_cache" (whether JAX's is on).
    """
    import jax  # here, not at import: diskio is also used where JAX has not started yet

    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            check=False,
            cwd=os.path.dirname(__file__),
        ).stdout.strip()
        dirty = bool(
            subprocess.run(
                ["git", "status", "--porcelain", "--untracked-files=no"],
                capture_output=True,
                text=True,
                check=False,
                cwd=os.path.dirname(__file__),
            ).stdout.strip()
        )
    except OSError:
        commit, dirty = "", None
    versions = {}
    for p in ("jax", "jaxlib", "diffrax", "equinox", "numpy", "OpenImageIO", "colour-science"):
        try:
            versions[p] = md.version(p)
        except md.PackageNotFoundError:
            versions[p] = None
    dev = jax.devices()[0]
    return {
        "commit": commit or None,
        "uncommitted_changes": dirty if commit else None,
        "versions": versions,
        "python": platform.python_version(),
        "device": str(dev),
        "device_kind": dev.device_kind,
        "platform": dev.platform,
        "local_devices": len(jax.local_devices()),
        "cpu_count": os.cpu_count(),
        "cpu": cpu_description(),
        "compilation_cache": bool(jax.config.jax_compilation_cache_dir),
    }
