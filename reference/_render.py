"""render(scene, config): one backward ray per pixel; and the per-ray `deflection` API.

Rays are traced in fixed-size chunks by one compiled, vmapped program (a Python loop over
chunks gives bounded memory, a progress bar and a uniform compile); each chunk is split over
the local devices and the chunks over the processes (`reference._shard`). Under vmap a chunk costs
as much as its slowest ray, so ODE formulations sort rays by |b - b_c| first: the slow
near-critical rays share chunks. G = c = 1; lengths in units of R."""

import functools as ft
import math

import jax
import jax.numpy as jnp
import numpy as np

import scene as sc
from scene import RenderResult, Status

from . import _shard
from ._config import ReferenceConfig
from ._initial import photon
from ._precision import require_x64
from ._trace import Ray, trace_ray


@ft.partial(jax.jit, static_argnames=("cfg",))
def _trace_chunk(frame, x, dirs, R, r_sphere, cfg):
    """One chunk of rays; called on `_shard.place`d arguments it runs split over the local
    devices."""
    return jax.vmap(lambda d: trace_ray(frame, x, d, R, r_sphere, cfg))(dirs)


@ft.partial(jax.jit, static_argnames=("cfg",))
def _trace_chunk_frames(frames, xs, dirs, R, r_spheres, cfg):
    return jax.vmap(lambda f, x, d, rs: trace_ray(f, x, d, R, rs, cfg))(frames, xs, dirs, r_spheres)


@jax.jit
def _impacts(frame, x, dirs, R):
    return jax.vmap(lambda d: photon(frame, x, R, d).impact)(dirs)


def _chunked(fn, n, chunk, progress, desc):
    """Run fn(start, stop) -> Ray over [0, n) in padded chunks; concatenate. With several
    processes (`jax.distributed`), each traces every P-th chunk and the chunks are then
    exchanged (`reference._shard`); one process traces them all."""
    n_chunks = math.ceil(n / chunk)
    mine = _shard.my_chunks(n_chunks)
    it = mine
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(mine, desc=desc, unit="chunk", total=len(mine))
    parts = {i: jax.device_get(fn(i * chunk, min((i + 1) * chunk, n))) for i in it}
    if _shard.processes()[1] > 1:
        shapes = jax.eval_shape(lambda: fn(0, min(chunk, n)))
        template = jax.tree.map(lambda a: np.zeros(a.shape, a.dtype), shapes)
        parts = _shard.gather_chunks(parts, n_chunks, template)
    else:
        parts = [parts[i] for i in range(n_chunks)]
    return jax.tree.map(lambda *a: np.concatenate(a)[:n], *parts)


def trace_directions(
    frame, x, dirs, R, r_sphere, config: ReferenceConfig, *, progress=False, desc="reference"
):
    """Trace (n, 3) rest-space directions from one observer; returns a Ray of numpy arrays."""
    require_x64()
    dirs = jnp.asarray(dirs, jnp.float64)
    n = dirs.shape[0]
    chunk = _shard.chunk_multiple(min(config.chunk, max(n, 1)))
    order = None
    if config.formulation != "elliptic" and n > chunk:
        b = np.asarray(_impacts(frame, x, dirs, R))
        key = np.where(np.isfinite(b), np.abs(b - sc.critical_impact(float(R))), np.inf)
        order = np.argsort(key, kind="stable")
        dirs = dirs[order]
    pad = (-n) % chunk
    dirs_p = jnp.concatenate([dirs, jnp.broadcast_to(dirs[:1], (pad, 3))]) if pad else dirs

    def fn(s, e):
        (fr, xx, rr, rs), (d,) = _shard.place([frame, x, R, r_sphere], [dirs_p[s : s + chunk]])
        return _trace_chunk(fr, xx, d, rr, rs, config)

    ray = _chunked(fn, n, chunk, progress, desc)
    if order is not None:
        inv = np.empty_like(order)
        inv[order] = np.arange(n)
        ray = jax.tree.map(lambda a: a[inv], ray)
    return ray


def render(
    scene: sc.Scene, config: ReferenceConfig | None = None, *, progress: bool = False
) -> RenderResult:
    """Reference render of a scene: one backward null geodesic per pixel, float64.
    config defaults to ReferenceConfig() (elliptic)."""
    require_x64()
    config = config or ReferenceConfig()
    cam = scene.camera
    dirs = sc.pixel_directions(cam, jnp.float64).reshape(-1, 3)
    frame = sc.tetrad(scene.observer)
    x = scene.observer.position()
    ray = trace_directions(frame, x, dirs, scene.R, scene.r_sphere, config, progress=progress)
    return result_from_rays(ray, scene)


def result_from_rays(ray: Ray, scene: sc.Scene) -> RenderResult:
    H, W = scene.camera.height, scene.camera.width
    shaped = jax.tree.map(lambda a: np.asarray(a).reshape(H, W, *np.shape(a)[1:]), ray)
    colour = np.asarray(sc.sample(scene.sky.texture, jnp.asarray(shaped.landing)))
    colour = np.where((shaped.status == Status.SPHERE)[..., None], colour, 0.0).astype(np.float32)
    return RenderResult(
        status=shaped.status,
        landing=shaped.landing,
        colour=colour,
        dphi=shaped.dphi,
        impact=shaped.impact,
        steps=shaped.steps,
        null_residual=shaped.null_residual,
        ang_mom_residual=shaped.ang_mom_residual,
    )


_OBSERVERS = ("canonic", "fall", "rain")


def _radial_u(r, observer, r_start, R):
    """Vectorised radial 4-velocities (validated on the host first)."""
    hr = 1.0 - R / r
    if observer == "canonic":
        E = np.where(hr > 0, np.sqrt(np.abs(hr)), 0.0)
        u_r = np.where(hr > 0, 0.0, -np.sqrt(np.abs(hr)))
    elif observer == "rain":
        E = np.ones_like(r)
        u_r = -np.sqrt(R / r)
    else:
        E = np.sqrt(1.0 - R / r_start)
        u_r = -np.sqrt(np.maximum(R / r - R / r_start, 0.0))
    w = 1.0 / (E - u_r)
    return np.stack([w, u_r, np.zeros_like(r), np.zeros_like(r)], axis=-1)


def deflection(
    alpha,
    r_obs,
    r_sphere,
    *,
    observer="canonic",
    r_start=None,
    R=1.0,
    formulation="elliptic",
    config: ReferenceConfig | None = None,
):
    """Per-ray reference: (status, dphi), arrays broadcast over the inputs.

    alpha: angle (rad) between the viewing direction and the direction of the centre in the
    observer's rest frame; r_obs, r_sphere: radii (r_sphere may be inf); observer: "canonic",
    "fall" (from rest at r_start) or "rain". dphi: total orbital angle swept from the observer
    to the landing point, windings included, not reduced mod 2 pi; meaningful where status ==
    Status.SPHERE (0 elsewhere). formulation selects the integrator (see ReferenceConfig)."""
    require_x64()
    if observer not in _OBSERVERS:
        raise ValueError(f"observer must be one of {_OBSERVERS}, got {observer!r}.")
    R = float(R)
    if not (math.isfinite(R) and R > 0):
        raise ValueError(f"R must be finite and > 0, got R={R!r}.")
    a, ro, rs = np.broadcast_arrays(
        np.asarray(alpha, np.float64),
        np.asarray(r_obs, np.float64),
        np.asarray(r_sphere, np.float64),
    )
    shape = a.shape
    a, ro, rs = a.ravel(), ro.ravel(), rs.ravel()
    if not np.all(np.isfinite(a)):
        raise ValueError(f"alpha must be finite, got {a[~np.isfinite(a)][:3]}.")
    if np.any((a < 0) | (a > math.pi)):
        raise ValueError(f"alpha must lie in [0, pi] rad, got {a[(a < 0) | (a > math.pi)][:3]}.")
    if not np.all(np.isfinite(ro) & (ro > 0)):
        raise ValueError(
            f"r_obs must be finite and > 0, got {ro[~(np.isfinite(ro) & (ro > 0))][:3]}."
        )
    if np.any(np.isnan(rs) | ~(rs > R)):
        raise ValueError(
            f"r_sphere must be > R = {R} (or inf), got {rs[np.isnan(rs) | ~(rs > R)][:3]}."
        )
    if np.any(rs == ro):
        raise ValueError("r_obs must differ from r_sphere (the observer cannot sit on the sphere).")
    rst = None
    if observer == "canonic":
        if np.any(ro == R):
            raise ValueError(
                f"canonic observer exactly on the horizon (r_obs = R = {R}) is "
                "undefined because h(R) = 0; use R*(1 +- 1e-6) or observer='fall'."
            )
        if r_start is not None:
            raise ValueError("r_start applies only to observer='fall'.")
    elif observer == "fall":
        if r_start is None:
            raise ValueError("observer='fall' needs r_start (the radius of rest).")
        rst = np.broadcast_to(np.asarray(r_start, np.float64), shape).ravel()
        if not np.all(np.isfinite(rst) & (rst > R)):
            raise ValueError(f"r_start must be finite and > R = {R}, got {rst[~(rst > R)][:3]}.")
        if np.any(ro > rst):
            raise ValueError(
                f"fall from rest at r_start needs r_obs <= r_start, got r_obs="
                f"{ro[ro > rst][:3]} > r_start={rst[ro > rst][:3]}."
            )
    elif r_start is not None:
        raise ValueError("r_start applies only to observer='fall'.")
    cfg = config or ReferenceConfig(formulation=formulation)
    if config is not None and formulation != "elliptic" and config.formulation != formulation:
        raise ValueError("pass the formulation either in formulation= or in config, not both.")
    if a.size == 0:
        return np.zeros(shape, np.int32), np.zeros(shape)
    u = _radial_u(ro, observer, rst, R)
    zeros = np.zeros_like(ro)
    frames = jax.vmap(lambda r, uu: sc.tetrad_at(r, 0.0, 0.0, uu, R, True))(
        jnp.asarray(ro), jnp.asarray(u)
    )
    xs = np.stack([ro, zeros, zeros], axis=-1)
    dirs = np.stack([np.sin(a), zeros, np.cos(a)], axis=-1)  # right = +phi-hat, forward = centre
    n = a.size
    chunk = _shard.chunk_multiple(min(cfg.chunk, n))
    pad = (-n) % chunk

    def padded(v):
        v = jnp.asarray(v)
        return jnp.concatenate([v, jnp.broadcast_to(v[:1], (pad, *v.shape[1:]))]) if pad else v

    F, X, D, S = padded(frames), padded(xs), padded(dirs), padded(rs)

    def fn(s, e):
        (rr,), (f, xx, d, rs) = _shard.place(
            [jnp.asarray(R)], [a[s : s + chunk] for a in (F, X, D, S)]
        )
        return _trace_chunk_frames(f, xx, d, rr, rs, cfg)

    ray = _chunked(fn, n, chunk, False, "deflection")
    return ray.status.reshape(shape), ray.dphi.reshape(shape)
