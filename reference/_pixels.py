"""Ground truth for a pixel, not a ray (issue 21; docs/physics.md §17).

`render_pixels`: a pixel's colour is the mean of the sky's colour over its square (a box
filter on the image plane, in pixel coordinates `scene.ndc_at`), estimated by stratified
sampling: spp = n x n strata per pixel, one uniformly jittered sample in each, traced by the
reference (`trace_directions`) and coloured as `reference.render` colours a ray. Its standard
error per pixel and channel is the collapsed-strata estimate: with the strata paired
side by side, se^2 = sum over pairs (f_a - f_b)^2 / spp^2, whose expectation is at least the
estimator's variance (a pair's squared difference holds twice the strata's variance plus the
square of their means' difference): conservative in expectation, and so summed over pixels,
not per pixel. se is itself an estimate from the same samples, heavy-tailed where the sky has
features smaller than a stratum: a star that no sample hits gives se = 0 and a low mean, one
that a single sample hits a large se. Measured (benchmarks.bench.pixel_truth, 10,240 pixels
against a 1024-sample estimate, docs/physics.md §17): at spp 64, 89% of the lit
pixel-channels lie within 2 se on the star field (90% on the procedural sky; 95% would be a
Gaussian's), 1.1% of the pixels have se = 0 yet differ, while the summed squared error is 0.68
of the summed se^2.

`magnification`: per pixel mu = dOmega_view / dOmega_sky, the solid angle the pixel sees in
the observer's rest frame over the solid angle its landing directions cover on the sky sphere
(directions from the centre, the texture's measure), signed: negative where the image is
mirrored. The landing direction's derivatives by pixel come from central differences of
traced rays at steps h and h/2, Richardson-extrapolated; their difference bounds the error
(a pixel whose stencil crosses a change of status has no magnification: `ok` False)."""

import dataclasses
import math

import jax.numpy as jnp
import numpy as np

import scene as sc
from scene import Status

from ._config import ReferenceConfig
from ._image import ray_colour, trace_directions
from ._precision import require_x64


@dataclasses.dataclass(frozen=True)
class PixelTruth:
    """The ground truth of a frame's pixels (`render_pixels`).

    **Fields:**

    - `colour`: (H, W, 3) float64, the pixel's mean linear colour.
    - `colour_se`: (H, W, 3) float64, its standard error (conservative in expectation, not per
      pixel: module doc).
    - `coverage`: (H, W) float64, the fraction of samples that reached the sky sphere (SPHERE).
    - `spp`: the samples per pixel (how it was sampled).
    - `seed`: the jitter's seed (how it was sampled).
    """

    colour: np.ndarray
    colour_se: np.ndarray
    coverage: np.ndarray
    spp: int
    seed: int


def pixel_strata(spp) -> int:
    """The n of the n x n jittered strata in which `render_pixels` takes spp samples a pixel.

    **Arguments:**

    - `spp`: samples per pixel; the square of an even integer (the strata are paired side by
      side for the standard error): 4, 16, 36, 64, ...

    **Returns:**

    n = sqrt(spp), an int.

    **Raises:**

    - `ValueError` naming spp unless it is the square of an even integer.
    """
    n = math.isqrt(spp) if isinstance(spp, int) and not isinstance(spp, bool) else 0
    if n < 2 or n * n != spp or n % 2:
        raise ValueError(
            f"spp must be the square of an even integer (n x n strata, paired side by side "
            f"for the standard error): 4, 16, 36, 64, ...; got spp={spp!r}."
        )
    return n


def _trace_at(scene: sc.Scene, px, py, config, progress=False, desc="pixels"):
    """Status, landing, energy of the rays through continuous pixel coordinates px, py."""
    d = jnp.stack(sc.directions_at(scene.camera, jnp.asarray(px), jnp.asarray(py)), axis=-1)
    o = scene.observer
    ray = trace_directions(
        sc.tetrad(o),
        o.position(),
        d.reshape(-1, 3),
        scene.R,
        scene.r_sphere,
        config,
        progress=progress,
        desc=desc,
        energies=sc.tetrad_energies(o),
    )
    shape = np.shape(px)
    return (
        np.asarray(ray.status).reshape(shape),
        np.asarray(ray.landing).reshape(*shape, 3),
        np.asarray(ray.energy).reshape(shape),
    )


def _pixel_grid(camera):
    j, i = np.meshgrid(
        np.arange(camera.height, dtype=np.float64),
        np.arange(camera.width, dtype=np.float64),
        indexing="ij",
    )
    return i, j


def render_pixels(
    scene: sc.Scene,
    spp: int = 16,
    *,
    config: ReferenceConfig | None = None,
    seed: int = 0,
    progress: bool = False,
) -> PixelTruth:
    """The pixel integral of the scene's sky colour, with its standard error (module doc).

    spp stratified samples per pixel, jittered from `seed`, each traced by the reference and
    coloured as `reference.render` colours a ray. Costs spp reference renders of the frame.

    **Arguments:**

    - `scene`: the `scene.Scene` (camera H x W pixels).
    - `spp`: samples per pixel, the square of an even integer (default 16; `pixel_strata`).
    - `config` (keyword-only): the `ReferenceConfig` of the traces; None (default):
      `ReferenceConfig()`.
    - `seed` (keyword-only): the seed of the jitter (numpy's default_rng; default 0).
    - `progress` (keyword-only): accepted (default False); the samples' traces show no
      progress bar.

    **Returns:**

    A `PixelTruth`: `colour` and `colour_se` (H, W, 3) float64, `coverage` (H, W) float64,
    `spp` and `seed`.

    **Raises:**

    - `ValueError` for an spp `pixel_strata` refuses.
    - `RuntimeError` unless JAX runs in float64 (`require_x64`).
    """
    require_x64()
    n = pixel_strata(spp)
    config = config or ReferenceConfig()
    cam = scene.camera
    i, j = _pixel_grid(cam)
    rng = np.random.default_rng(seed)
    total = np.zeros((cam.height, cam.width, 3))
    var = np.zeros((cam.height, cam.width, 3))
    cover = np.zeros((cam.height, cam.width))
    for b in range(n):
        for a in range(0, n, 2):
            pair = []
            for aa in (a, a + 1):
                u = (aa + rng.uniform(size=i.shape)) / n
                v = (b + rng.uniform(size=i.shape)) / n
                status, landing, energy = _trace_at(scene, i + u, j + v, config)
                c, _ = ray_colour(status, landing, energy, scene)
                c = c.astype(np.float64)
                total += c
                cover += status == Status.SPHERE
                pair.append(c)
            var += (pair[0] - pair[1]) ** 2
    return PixelTruth(
        colour=total / spp,
        colour_se=np.sqrt(var) / spp,
        coverage=cover / spp,
        spp=spp,
        seed=seed,
    )


@dataclasses.dataclass(frozen=True)
class Magnification:
    """The reference's magnification per pixel (`magnification`).

    **Fields:**

    - `mu`: (H, W) float64 signed magnification (module doc), 0 where not ok.
    - `error`: (H, W) float64, the Richardson difference bounding |mu - mu_true| (0 where not
      ok).
    - `ok`: (H, W) bool, every ray of the pixel's stencil reached the sky sphere.
    """

    mu: np.ndarray
    error: np.ndarray
    ok: np.ndarray


def solid_angle_rate(v, vx, vy):
    """(vx x vy) . v for unit vectors v (..., 3) and their derivatives by px and py: the
    solid angle they sweep per unit pixel area, signed (the orientation of the map)."""
    return np.einsum("...i,...i->...", np.cross(vx, vy), v)


def magnification(
    scene: sc.Scene, *, step: float = 1e-3, config: ReferenceConfig | None = None
) -> Magnification:
    """The reference's magnification per pixel (module doc), from central differences.

    Central differences at steps `step` and step/2 (in pixels; 9 rays a pixel with the
    centre's), Richardson-extrapolated. Where the landing direction varies on scales of a pixel,
    rounding (~1e-16 / step) and truncation (~step^2) are both far below 1e-6 relative; near the
    critical curve the Richardson difference says so.

    **Arguments:**

    - `scene`: the `scene.Scene` (camera H x W pixels).
    - `step` (keyword-only): the difference step in pixels, a float in [1e-6, 0.1] (default
      1e-3).
    - `config` (keyword-only): the `ReferenceConfig` of the traces; None (default):
      `ReferenceConfig()`.

    **Returns:**

    A `Magnification`: `mu` and `error` (H, W) float64, `ok` (H, W) bool.

    **Raises:**

    - `ValueError` unless `step` is a float in [1e-6, 0.1].
    - `RuntimeError` unless JAX runs in float64 (`require_x64`).
    """
    require_x64()
    if not (isinstance(step, float) and 1e-6 <= step <= 0.1):
        raise ValueError(f"step must be a float in [1e-6, 0.1] pixels, got {step!r}.")
    config = config or ReferenceConfig()
    cam = scene.camera
    i, j = _pixel_grid(cam)
    cx, cy = i + 0.5, j + 0.5
    status, landing, _ = _trace_at(scene, cx, cy, config)
    ok = status == Status.SPHERE
    rates = []
    for h in (step, step / 2):
        d = []
        for dx, dy in ((h, 0.0), (0.0, h)):
            sp, lp, _ = _trace_at(scene, cx + dx, cy + dy, config)
            sm, lm, _ = _trace_at(scene, cx - dx, cy - dy, config)
            ok &= (sp == Status.SPHERE) & (sm == Status.SPHERE)
            d.append((lp - lm) / (2 * h))
        rates.append(solid_angle_rate(landing, d[0], d[1]))
    # Central differences err by O(h^2): D(h/2) + (D(h/2) - D(h)) / 3 removes it.
    sky = rates[1] + (rates[1] - rates[0]) / 3
    X, Y = sc.ndc(cam, jnp.float64)
    view = np.asarray(sc.view_rate(cam, X, Y))
    with np.errstate(divide="ignore", invalid="ignore"):
        mu = view / sky
        err = np.abs(mu) * np.abs(rates[1] - rates[0]) / np.abs(sky)
    ok &= np.isfinite(mu) & (sky != 0)
    return Magnification(mu=np.where(ok, mu, 0.0), error=np.where(ok, err, 0.0), ok=ok)
