"""Image output with OpenImageIO (all image I/O) and colour-science (sRGB encoding), written
atomically: a temporary file in the same folder, then os.replace."""

import json
import os
import tempfile

import numpy as np


def _atomic_path(path):
    d = os.path.dirname(os.path.abspath(path)) or "."
    os.makedirs(d, exist_ok=True)
    base, ext = os.path.splitext(os.path.basename(path))
    fd, tmp = tempfile.mkstemp(prefix=f".{base}.", suffix=ext, dir=d)
    os.close(fd)
    return tmp


def write_image(path: str, pixels: np.ndarray, *, channels=None, metadata=None) -> None:
    """Write (h, w) or (h, w, c) pixels. EXR/HDR get float32 as given (linear); PNG, JPEG and
    TIFF get 8-bit sRGB (colour-science's sRGB encoding of the clipped linear values), except
    integer arrays, which are written as they are (uint8/uint16). channels: names of the c
    channels (EXR keeps them, e.g. "error_rad"); metadata: string attributes for the header."""
    import OpenImageIO as oiio

    arr = np.asarray(pixels)
    if arr.ndim == 2:
        arr = arr[..., None]
    ext = os.path.splitext(path)[1].lower()
    if ext in (".exr", ".hdr"):
        data, fmt = np.ascontiguousarray(arr, dtype=np.float32), "float"
    elif np.issubdtype(arr.dtype, np.integer):
        fmt = "uint16" if arr.dtype.itemsize > 1 else "uint8"
        data = np.ascontiguousarray(arr.astype(np.uint16 if fmt == "uint16" else np.uint8))
    else:
        import colour

        enc = colour.cctf_encoding(np.clip(arr.astype(np.float64), 0.0, 1.0), function="sRGB")
        data, fmt = np.ascontiguousarray(np.round(enc * 255.0).astype(np.uint8)), "uint8"
    h, w, c = data.shape
    tmp = _atomic_path(path)
    try:
        out = oiio.ImageOutput.create(path)
        if out is None:
            raise ValueError(f"OpenImageIO cannot write {path!r}: {oiio.geterror()}")
        spec = oiio.ImageSpec(w, h, c, fmt)
        if channels is not None:
            if len(channels) != c:
                raise ValueError(f"{len(channels)} channel names for {c} channels: {channels!r}.")
            spec.channelnames = tuple(channels)
        for k, v in (metadata or {}).items():
            spec.attribute(k, str(v))
        if not out.open(tmp, spec):
            raise OSError(f"cannot open {tmp!r} for writing: {out.geterror()}")
        ok = out.write_image(data)
        out.close()
        if not ok:
            raise OSError(f"writing {path!r} failed: {out.geterror()}")
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; results are for sharing
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


STATUS_COLOURS = np.array(
    [
        [0.0, 0.45, 0.70],  # SPHERE: blue
        [0.0, 0.0, 0.0],  # HOLE: black
        [0.80, 0.47, 0.65],  # OTHER_UNIVERSE: reddish purple
        [0.94, 0.89, 0.26],  # ESCAPE: yellow
        [0.84, 0.37, 0.0],  # MAX_STEPS: vermillion
    ],
    dtype=np.float32,
)  # Okabe-Ito colours: distinguishable with colour-vision deficiency


def status_image(status: np.ndarray) -> np.ndarray:
    """Status map (h, w) -> display-ready RGB in [0, 1] (already sRGB-like, not linear)."""
    return STATUS_COLOURS[np.asarray(status)]


def cpu_description() -> dict:
    """The host CPU as Linux reports it (model name, family/model numbers, and which of the
    vector extensions that change XLA CPU's code and float32 rounding it has); empty
    fields where /proc/cpuinfo is unavailable. Timings and float32 results depend on it."""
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
    """Commit, package versions, device, host CPU: recorded in every JSON result."""
    import importlib.metadata as md
    import platform
    import subprocess

    import jax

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


def write_json(path: str, obj) -> None:
    """Atomic JSON write: temporary file in the same folder, then rename."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w") as f:
        json.dump(obj, f, indent=2, sort_keys=True, default=float)
        f.write("\n")
    os.replace(tmp, path)
