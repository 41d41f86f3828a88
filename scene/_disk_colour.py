"""The disk's colour, one definition for every renderer (issue 33: the reference, the fast path
and the harness colour a crossing the same way): the emission of crossings on the disk
(`disk_emission`) and the pixel's composite of the sky and its crossings (`composite_disk`),
host-side float64 (numpy). docs/physics.md §19."""

import numpy as np

from ._disk import disk_texture, page_thorne_temperature
from ._nodes import node_blackbody, node_colour
from ._shift import WHITE_K

# Crossings coloured per pass (`disk_emission`): (m, 3) float64 temporaries of 3 MB, where
# those of a 1920x1080 frame's 1.5e6 crossings (~36 MB) are mapped afresh by the allocator on
# every use, each page faulted in: the texture took 0.29-0.37 s in the orbit's frame, 0.06 s
# in passes (2-core VM, 2026-12-25).
_EMIT = 1 << 17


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
    if r.size > _EMIT:  # (each crossing's colour its own: the same numbers in any pass)
        az = np.asarray(az)
        out = np.empty((r.size, 3))
        for s in range(0, r.size, _EMIT):
            e = slice(s, s + _EMIT)
            out[e] = disk_emission(scene, r[e], az[e], g[e])
        return out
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
    sky = np.asarray(sky_colour).reshape(n, 3)
    # The sum in float64, then float32, only on the pixels that show the disk: the others'
    # float32 is the sky's (a float64 copy of the whole frame cost 0.14-0.17 s of first-touch
    # page faults at 1920x1080 on a 2-core VM); in passes of `_EMIT` pixels, as the emission.
    out = sky.astype(np.float32)
    for s in range(0, n, _EMIT):
        e = slice(s, s + _EMIT)
        hit_e, r_e, az_e, g_e = hit[e], r[e], az[e], g[e]
        shown = hit_e.any(axis=1)
        p = np.flatnonzero(shown)
        if scene.disk.opacity == "thin":
            q, k = np.nonzero(hit_e)  # (row-major: each pixel's crossings in order of k)
            em = np.zeros((p.size, 3))
            colour = disk_emission(scene, r_e[q, k], az_e[q, k], g_e[q, k])
            np.add.at(em, (np.cumsum(shown) - 1)[q], colour)
            out[s + p] = np.asarray(sky[e][p], np.float64) + em
        else:
            k = np.argmax(hit_e[p], axis=1)
            out[s + p] = disk_emission(scene, r_e[p, k], az_e[p, k], g_e[p, k])
    return out
