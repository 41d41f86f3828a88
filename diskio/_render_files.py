"""The files of one render, the same wherever a render is written (`python -m reference
render`, `python -m benchmarks render`, `benchmarks compare --images`), and the status legend.

A render folder holds:

- image.exr   linear RGB, float32 (the render's colour, black off the sphere);
- image.png   the same through colour-science's sRGB encoding, 8 bits; a render with a
              frequency shift (`g`, sky.shift = "doppler") is high dynamic range (beaming
              ~ g^4) and is tone mapped first (`diskio.tone_map`: Reinhard's L/(1 + L) on the
              luminance at 0 EV, the chromaticity kept), noted in render.json;
- g.exr       with a frequency shift, the ratio g = nu_observed / nu_emitted per pixel
              (float32, 0 off the sphere);
- status.png  the status map in the legend's colours (`STATUS_COLOURS`), for viewing;
- status.exr  the status codes as floats, one channel named "status", for reading back;
- disk.exr    with a disk's crossings (`disk_radius`, ...), their channels disk_radius.k<k>,
              disk_phi.k<k>, disk_hit.k<k> (1 or 0) and, where the render has g, disk_g.k<k>,
              float32 (NaN where a ray ended before crossing k): the names the file route's
              answer.exr uses;
- render.json what the caller records (scene, renderer, configuration, timing, provenance)
              with the status counts and the solver diagnostics added.

A refused render (a configuration that declines the scene) writes render.json alone."""

import os

import numpy as np

from ._atomic import write_json
from ._image import tone_map, write_image

# The status legend, in the order of the Status codes (scene.Status: SPHERE = 0 ... MAX_STEPS
# = 4; tests/test_layout.py checks the names). Okabe-Ito colours, distinguishable with
# colour-vision deficiency; display values (already sRGB-like), not linear.
STATUS_COLOURS = {
    "SPHERE": (0.0, 0.45, 0.70),  # blue
    "HOLE": (0.0, 0.0, 0.0),  # black
    "OTHER_UNIVERSE": (0.80, 0.47, 0.65),  # reddish purple
    "ESCAPE": (0.94, 0.89, 0.26),  # yellow
    "MAX_STEPS": (0.84, 0.37, 0.0),  # vermillion
}
_LEGEND = np.array(list(STATUS_COLOURS.values()), dtype=np.float32)

IMAGE_FILES = ("image.exr", "image.png", "status.png", "status.exr")


DISK_FIELDS = ("disk_radius", "disk_phi", "disk_hit", "disk_g")


def disk_channels(result) -> tuple:
    """A render's disk crossings as disk.exr holds them: ((h, w, c) float32, channel names
    "<field>.k<k>" for each of `DISK_FIELDS` the render carries and each order k)."""
    chans, names = [], []
    for f in DISK_FIELDS:
        v = getattr(result, f, None)
        if v is None:
            continue
        v = np.asarray(v, np.float32)
        for k in range(v.shape[-1]):
            chans.append(v[..., k])
            names.append(f"{f}.k{k}")
    return np.stack(chans, axis=-1), tuple(names)


def status_image(status) -> np.ndarray:
    """A status map in the legend's colours (`STATUS_COLOURS`), for viewing.

    **Arguments:**

    - `status`: (h, w) `scene.Status` codes.

    **Returns:**

    (h, w, 3) float32 display-ready RGB in [0, 1].
    """
    return _LEGEND[np.asarray(status)]


def write_render(folder: str, result, info: dict) -> list:
    """Write one render's files into a folder (module docstring).

    **Arguments:**

    - `folder`: the render folder.
    - `result`: anything with `status` (h, w) codes and `colour` (h, w, 3) linear RGB, and
      optionally `g` (h, w) (then image.png is tone mapped and g.exr written), `steps`,
      `null_residual`, `ang_mom_residual` (reported as maxima); None for a refused render
      (render.json alone).
    - `info`: what the caller records (a dict, copied); the status counts, the image size, the
      PNG's tone map (with `g`) and the solver diagnostics are added.

    **Returns:**

    The list of the paths written, render.json last.
    """
    info = dict(info)
    paths = []
    if result is not None:
        status = np.asarray(result.status)
        colour = np.asarray(result.colour)
        paths = [os.path.join(folder, f) for f in IMAGE_FILES]
        g = getattr(result, "g", None)
        write_image(paths[0], colour)
        if g is None:
            write_image(paths[1], colour)
        else:  # HDR from beaming: tone mapped for display, the EXR stays linear
            write_image(paths[1], tone_map(colour))
            info["png_tone_map"] = "Reinhard L/(1+L), luminance, exposure 0 EV (diskio.tone_map)"
            paths.append(os.path.join(folder, "g.exr"))
            write_image(paths[-1], np.asarray(g, np.float32), channels=("g",))
        write_image(paths[2], status_image(status))
        write_image(paths[3], status.astype(np.float32), channels=("status",))
        if getattr(result, "disk_radius", None) is not None:
            paths.append(os.path.join(folder, "disk.exr"))
            chans, names = disk_channels(result)
            write_image(paths[-1], chans, channels=names)
        names = list(STATUS_COLOURS)
        info["status_counts"] = {n: int(np.sum(status == i)) for i, n in enumerate(names)}
        info["width"], info["height"] = int(status.shape[1]), int(status.shape[0])
        for field, key in (
            ("steps", "max_steps_per_ray"),
            ("null_residual", "max_null_residual"),
            ("ang_mom_residual", "max_ang_mom_residual"),
        ):
            v = getattr(result, field, None)
            if v is None:
                continue
            v = np.asarray(v)
            if v.dtype.kind in "iu":
                info[key] = int(v.max())
                continue
            ok = np.isfinite(v)
            info[key] = float(v[ok].max()) if ok.any() else None
            if not ok.all():  # shown, not hidden: strict JSON has no NaN
                info[f"{key}_nonfinite_pixels"] = int(np.sum(~ok))
    paths.append(os.path.join(folder, "render.json"))
    write_json(paths[-1], info)
    return paths
