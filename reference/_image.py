"""render(scene, config): one backward ray per pixel (the per-ray API is `_deflection`).

Rays are traced in fixed-size chunks by one compiled, vmapped program (a Python loop over
chunks gives bounded memory, a progress bar and a uniform compile); each chunk is split over
the local devices and the chunks over the processes (`reference._shard`). Under vmap a chunk costs
as much as its slowest ray, so ODE formulations sort rays by |b - b_c| first: the slow
near-critical rays share chunks. G = c = 1; lengths in units of R."""

import functools as ft

import jax
import jax.numpy as jnp
import numpy as np

import scene as sc
from scene import RenderResult, Status

from . import _shard
from ._chunks import chunked as chunked
from ._chunks import run_chunks as run_chunks
from ._config import ReferenceConfig
from ._initial import photon
from ._precision import require_x64
from ._trace import Ray, trace_finish, trace_plan, trace_ray
from ._uncertainty import BOUND_CHUNK, trace_uncertainty


@ft.partial(jax.jit, static_argnames=("cfg",))
def _trace_chunk_ode(tetrad, x, dirs, R, r_sphere, cfg, energies=None):
    return jax.vmap(lambda d: trace_ray(tetrad, x, d, R, r_sphere, cfg, energies))(dirs)


@jax.jit
def _plan_chunk(tetrad, x, dirs, R, r_sphere, energies=None):
    return jax.vmap(lambda d: trace_plan(tetrad, x, d, R, r_sphere, energies))(dirs)


@jax.jit
def _plan_chunk_observers(tetrads, xs, dirs, R, r_spheres, energies=None):
    return jax.vmap(lambda f, x, d, r_sph, en: trace_plan(f, x, d, R, r_sph, en))(
        tetrads, xs, dirs, r_spheres, energies
    )


@jax.jit
def _finish_chunk(plans, R):
    return jax.vmap(lambda p: trace_finish(p, R))(plans)


def _trace_chunk(tetrad, x, dirs, R, r_sphere, cfg, energies=None):
    """One chunk of rays from one observer; called on `_shard.place`d arguments it runs split
    over the local devices. The elliptic formulation runs as two programs, plan and legs
    (`reference._trace.trace_plan`: XLA CPU's fusion of the two costs ~25 % of the swept
    angle), the ODE formulations as one."""
    if cfg.integrates:
        return _trace_chunk_ode(tetrad, x, dirs, R, r_sphere, cfg, energies)
    return _finish_chunk(_plan_chunk(tetrad, x, dirs, R, r_sphere, energies), R)


@ft.partial(jax.jit, static_argnames=("cfg",))
def _trace_chunk_observers_ode(tetrads, xs, dirs, R, r_spheres, cfg, energies=None):
    return jax.vmap(lambda f, x, d, r_sph, en: trace_ray(f, x, d, R, r_sph, cfg, en))(
        tetrads, xs, dirs, r_spheres, energies
    )


def trace_chunk_observers(tetrads, xs, dirs, R, r_spheres, cfg, energies=None):
    """One chunk of rays, each from its own observer (tetrad, position, the tetrad's Killing
    energies) and sphere; programs as `_trace_chunk`."""
    if cfg.integrates:
        return _trace_chunk_observers_ode(tetrads, xs, dirs, R, r_spheres, cfg, energies)
    plans = _plan_chunk_observers(tetrads, xs, dirs, R, r_spheres, energies)
    return _finish_chunk(plans, R)


@jax.jit
def _impacts(tetrad, x, dirs, R, energies=None):
    return jax.vmap(lambda d: photon(tetrad, x, R, d, energies=energies).impact)(dirs)


def trace_directions(
    tetrad,
    x,
    dirs,
    R,
    r_sphere,
    config: ReferenceConfig,
    *,
    progress=False,
    desc="reference",
    energies=None,
):
    """Trace rest-space directions from one observer: the reference's rays, in chunks.

    Rays run in chunks of `config.chunk` (split over the local devices and the processes,
    `reference._shard`); the ODE formulations sort the rays by |b - b_c| first when there is
    more than one chunk, and the result is returned in the order of `dirs`.

    **Arguments:**

    - `tetrad`: (4, 4), the observer's tetrad (`scene.tetrad`).
    - `x`: (3,) the observer's Cartesian position.
    - `dirs`: (n, 3) unit rest-space directions (right, up, forward components); cast to
      float64.
    - `R`: the horizon radius, a scalar.
    - `r_sphere`: the sky sphere's radius, a scalar (may be inf).
    - `config`: the `ReferenceConfig`.
    - `progress` (keyword-only): show a progress bar over the chunks (default False).
    - `desc` (keyword-only): the progress bar's label (default "reference").
    - `energies` (keyword-only): (4,) the tetrad's Killing energies
      (`scene.tetrad_energies`); without them (None, the default) E = p_t comes from g K, which
      cancels deep inside the horizon (`reference.photon`).

    **Returns:**

    A `Ray` of numpy arrays with leading axis n: `status` (n,) int32, `landing` (n, 3), the
    other fields (n,) (`steps` int32, the rest float64).

    **Raises:**

    - `RuntimeError` unless JAX runs in float64 (`require_x64`).
    """
    require_x64()
    dirs = jnp.asarray(dirs, jnp.float64)
    n = dirs.shape[0]
    chunk = _shard.bucket(n, config.chunk)
    order = None
    if config.integrates and n > chunk:
        b = np.asarray(_impacts(tetrad, x, dirs, R, energies))
        key = np.where(np.isfinite(b), np.abs(b - sc.critical_impact(float(R))), np.inf)
        order = np.argsort(key, kind="stable")
        dirs = dirs[order]

    def program(te, xx, rr, r_sph, en, d):
        return _trace_chunk(te, xx, d, rr, r_sph, config, en)

    ray = run_chunks(program, [tetrad, x, R, r_sphere, energies], [dirs], n, chunk, progress, desc)
    if order is not None:
        inv = np.empty_like(order)
        inv[order] = np.arange(n)
        ray = jax.tree.map(lambda a: a[inv], ray)
    return ray


def render(
    scene: sc.Scene,
    config: ReferenceConfig | None = None,
    *,
    progress: bool = False,
    uncertainty: bool = False,
) -> RenderResult:
    """Reference render of a scene: one backward null geodesic per pixel, float64.

    A scene with a disk renders with the elliptic formulation (the exact crossings) or
    "kerr_schild" (z = 0 events).

    **Arguments:**

    - `scene`: the `scene.Scene` to render (camera H x W pixels).
    - `config`: the `ReferenceConfig`; None (default): `ReferenceConfig()` (elliptic).
    - `progress` (keyword-only): show a progress bar over the chunks (default False).
    - `uncertainty` (keyword-only): also bound each pixel's landing error
      (`RenderResult.uncertainty`, `reference._uncertainty`; elliptic only: it costs about as
      much again as the render). Default False.

    **Returns:**

    A `scene.RenderResult` of numpy arrays: `status` (H, W) int32 `scene.Status` codes,
    `landing` (H, W, 3) float64 unit directions (0 off the sphere), `colour` (H, W, 3) float32
    linear RGB, `dphi`, `impact`, `null_residual`, `ang_mom_residual` (H, W) float64, `steps`
    (H, W) int32; `uncertainty` (H, W) float64 or None; `g` (H, W) float64 where the sky has
    shift = "doppler", else None; with a disk, `disk_radius`, `disk_phi`, `disk_hit`, `disk_g`
    (H, W, K).

    **Raises:**

    - `ValueError` for uncertainty=True with an ODE formulation, and for a disk scene with
      formulation "binet".
    - `RuntimeError` unless JAX runs in float64 (`require_x64`).
    """
    require_x64()
    config = config or ReferenceConfig()
    if uncertainty and config.integrates:
        raise ValueError(
            f"uncertainty=True bounds the elliptic formulation's error; formulation "
            f"{config.formulation!r} has no such bound (compare it with the elliptic one)."
        )
    if scene.disk is not None and config.integrates and config.formulation != "kerr_schild":
        raise ValueError(
            f"formulation {config.formulation!r} finds no disk crossings; a disk scene "
            "renders with 'elliptic' (the exact crossings) or 'kerr_schild' (z = 0 events)."
        )
    cam = scene.camera
    dirs = sc.pixel_directions(cam, jnp.float64).reshape(-1, 3)
    tetrad = sc.tetrad(scene.observer)
    energies = sc.tetrad_energies(scene.observer)
    x = scene.observer.position()
    disk = None
    if scene.disk is not None and not config.integrates:  # the disk beside the sky's programs
        from ._disk import sky_and_disk

        ray, disk = sky_and_disk(scene, dirs, tetrad, x, energies, config.chunk, progress)
    else:
        ray = trace_directions(
            tetrad, x, dirs, scene.R, scene.r_sphere, config, progress=progress, energies=energies
        )
    bound = None
    if uncertainty:
        n = dirs.shape[0]
        chunk = _shard.bucket(max(n, BOUND_CHUNK), config.chunk)  # one shape for small frames
        o = scene.observer

        def program(r, th, ph, u, xx, rr, r_sph, d):
            return trace_uncertainty(r, th, ph, u, xx, d, rr, r_sph, o.radial)[1]

        rep = [o.r, o.theta, o.phi, o.u, x, scene.R, scene.r_sphere]
        bound = run_chunks(program, rep, [dirs], n, chunk, desc="uncertainty")
    if scene.disk is not None and config.formulation == "kerr_schild":  # events at z = 0
        from ._disk_ks import ks_disk_result

        disk = ks_disk_result(scene, config)
    return result_from_rays(ray, scene, bound, disk)


def result_from_rays(ray: Ray, scene: sc.Scene, uncertainty=None, disk=None) -> RenderResult:
    """The (height, width) `scene.RenderResult` of a frame's rays: reshaped and coloured.

    **Arguments:**

    - `ray`: a `Ray` of the frame's n = H W rays in row-major pixel order (leading axis n).
    - `scene`: the `scene.Scene` (camera H x W pixels; its sky colours the rays).
    - `uncertainty`: the rays' uncertainty bounds, (n,), or None (default).
    - `disk`: the disk's crossings `(r, azimuth, hit, g)`, each (n, K) (`reference._disk`), or
      None (default); with them the colour composites the disk.

    **Returns:**

    A `scene.RenderResult`: the ray's fields reshaped to (H, W) and (H, W, 3) (`landing`),
    `colour` (H, W, 3) float32, `g` (H, W) float64 or None (sky shift "none"), `uncertainty`
    (H, W) or None, and with `disk` the fields `disk_radius`, `disk_phi`, `disk_hit`, `disk_g`
    (H, W, K).
    """
    H, W = scene.camera.height, scene.camera.width
    shaped = jax.tree.map(lambda a: np.asarray(a).reshape(H, W, *np.shape(a)[1:]), ray)
    colour, g = ray_colour(shaped.status, shaped.landing, shaped.energy, scene)
    fields = {}
    if disk is not None:
        r, az, hit, gd = (np.asarray(v) for v in disk)
        colour = sc.composite_disk(scene, colour.reshape(-1, 3), r, az, hit, gd)
        colour = colour.reshape(H, W, 3)
        K = r.shape[1]
        fields = {"disk_radius": r.reshape(H, W, K), "disk_phi": az.reshape(H, W, K),
                  "disk_hit": hit.reshape(H, W, K), "disk_g": gd.reshape(H, W, K)}  # fmt: skip
    return RenderResult(
        status=shaped.status,
        landing=shaped.landing,
        colour=colour,
        dphi=shaped.dphi,
        impact=shaped.impact,
        steps=shaped.steps,
        null_residual=shaped.null_residual,
        ang_mom_residual=shaped.ang_mom_residual,
        uncertainty=None if uncertainty is None else np.asarray(uncertainty).reshape(H, W),
        g=g,
        **fields,
    )


def ray_colour(status, landing, energy, scene: sc.Scene):
    """(colour float32 (..., 3), g or None) of rays with these statuses, landing directions
    and Killing energies: the sky's bilinear reading where the status is SPHERE (shifted by
    g with shift = "doppler", `frequency_ratio`), black elsewhere."""
    on = status == Status.SPHERE
    colour = np.asarray(sc.sample(scene.sky.texture, jnp.asarray(landing)))
    g = None
    if scene.sky.shift == "doppler":
        g = np.where(on, frequency_ratio(energy, scene.r_sphere, scene.R), 0.0)
        shifted = sc.exact_colour(g[on], colour[on])
        colour = np.zeros(colour.shape)
        colour[on] = shifted
    return np.where(on[..., None], colour, 0.0).astype(np.float32), g


def frequency_ratio(energy, r_sphere, R):
    """g = nu_observed / nu_emitted = sqrt(h(r_sphere)) / E of photons whose backward tangent
    K = d - u (unit frequency at the observer) has Killing energy E = g(K, d/dt), emitted by
    the static sky sphere at r_sphere (h = 1 at infinity), float64 (docs/physics.md §16). E is
    conserved along the geodesic, so the trace does not enter: the observer's tetrad energies
    (`scene.tetrad_energies`) give it without cancellation."""
    E = np.asarray(energy, np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        return float(sc.sqrt_h_sphere(r_sphere, R)) / E
