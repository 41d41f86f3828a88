"""The disk's colour, one definition for every renderer (issue 33: the reference, the fast path
and the harness colour a crossing the same way): the emission of crossings on the disk
(`disk_emission`) and the pixel's composite of the sky and its crossings (`composite_disk`),
host-side float64 (numpy). docs/physics.md §19."""

import numpy as np

from ._disk import disk_texture, page_thorne_temperature
from ._nodes import node_blackbody, node_colour
from ._shift import WHITE_K


def disk_emission(scene, r, az, g):
    """Linear sRGB (n, 3) float64 of crossings on the disk at radii r, azimuths az with
    frequency ratios g (n,): the emission model of `scene._disk` (texture: the procedural
    pattern, shifted by g with shift = "doppler"; blackbody: a Planck spectrum at g T(r), or T
    with shift = "none", at the ratio g T / WHITE_K), each read between exact values at
    nodes 2^-14 apart in log2 of its ratio (`scene.node_colour`, `scene.node_blackbody`: the
    texture's error <= 1.5e-6 of M(g)'s largest entry, the blackbody's <= 6e-9 of its largest
    channel for ratios in [1/8, 8]; docs/physics.md §19), ~10x faster than the exact sums per
    crossing and, like them, a function of each crossing's own ratio only.

    **Arguments:**

    - `scene`: the `Scene` (its `disk` and `R`).
    - `r`, `az`, `g`: (n,) the crossings' radii, global azimuths (rad) and frequency ratios
      (g is read only with the disk's shift = "doppler").

    **Returns:**

    (n, 3) float64 linear sRGB.
    """
    disk = scene.disk
    r = np.asarray(r, np.float64)
    g = np.asarray(g, np.float64) if disk.shift == "doppler" else np.ones_like(r)
    if disk.emission == "texture":
        rgb = np.asarray(
            disk_texture(r, az, float(disk.r_inner), float(disk.r_outer), float(scene.R), np)
        )
        return node_colour(g, rgb) if disk.shift == "doppler" else rgb
    T = np.asarray(page_thorne_temperature(r, disk, np))
    return node_blackbody(g * T / WHITE_K)


def composite_disk(scene, sky_colour, r, az, hit, g):
    """The pixel colour (n, 3) float32 of the sky's colour (n, 3) and the disk's crossings
    (n, K): "opaque", the first crossing on the disk (else the sky); "thin", every crossing
    on the disk summed, plus the sky. Only the crossings shown are coloured (opaque: the
    first on the disk of each pixel).

    **Arguments:**

    - `scene`: the `Scene` (its `disk`: opacity, emission, shift).
    - `sky_colour`: (n, 3) the sky's colour of each pixel.
    - `r`, `az`, `g`: (n, K) the crossings' radii, azimuths and frequency ratios.
    - `hit`: (n, K) bool, the crossings on the disk.

    **Returns:**

    (n, 3) float32 linear sRGB.
    """
    n = r.shape[0]
    # The sum in float64, then float32, only on the pixels that show the disk: the others'
    # float32 is the sky's (one float32 copy, where a float64 copy of the whole frame cost
    # 0.14-0.17 s of a 1920x1080 frame's first-touch page faults on a 2-core VM).
    out = np.asarray(sky_colour).reshape(n, 3).astype(np.float32)
    shown = hit.any(axis=1)
    p = np.flatnonzero(shown)
    if scene.disk.opacity == "thin":
        q, k = np.nonzero(hit)  # (row-major: each pixel's crossings in order of k)
        em = np.zeros((p.size, 3))
        np.add.at(em, (np.cumsum(shown) - 1)[q], disk_emission(scene, r[q, k], az[q, k], g[q, k]))
        out[p] = np.asarray(sky_colour, np.float64).reshape(n, 3)[p] + em
    else:
        k = np.argmax(hit[p], axis=1)
        out[p] = disk_emission(scene, r[p, k], az[p, k], g[p, k])
    return out
