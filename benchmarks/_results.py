"""What a renderer returns, checked (`check_result`), and one frame run through the interface
(`render_frame`, `rerender_seconds`): public in `benchmarks.renderers`."""

import time

import numpy as np

from ._interface import Declined, RendererError, decline_hint

# |landing| may differ from 1 by this much: a float16 renderer's unit vector carries up to
# half an ulp (2^-11 = 4.9e-4) per component, so its norm may be off by ~1e-3; anything
# further is not a unit vector (a position, an unnormalised direction).
UNIT_TOL = 2e-3


def result_field(res, key):
    """A result's field, read as an attribute or as a mapping key.

    **Arguments:**
    - `res`: what a renderer's `render` returned (a `RendererResult`, any object with the
      fields as attributes, or a mapping with them as keys);
    - `key`: the field's name ("status", "landing", "colour", "dphi", "g", "magnification").

    **Returns:** the field's value as the renderer gave it, or None when it is absent."""
    if isinstance(res, dict):
        return res.get(key)
    return getattr(res, key, None)


def check_result(scene, res):
    """A renderer's render of a scene, checked against the interface and made a
    `scene.RenderResult`.

    **Arguments:**
    - `scene`: the `scene.Scene` rendered (its camera gives H, W);
    - `res`: what the renderer's `render(scene)` returned (see `result_field`).

    **Returns:** a `scene.RenderResult`: status (H, W) int32, landing (H, W, 3) float64,
    colour (H, W, 3) float32 or None, dphi (H, W) float64 or None, g and magnification (H, W)
    or None, the disk's crossings (`_disk_fields`) or None; the reference-only fields None.

    **Raises:** `RendererError` saying what is wrong: a missing field, a shape other than
    (H, W) / (H, W, 3), a status code outside `scene.Status`, a landing that is not a finite
    unit vector (within UNIT_TOL) where the status is SPHERE, a non-finite colour, a g not
    finite and > 0 or a magnification not finite where SPHERE."""
    import jax.numpy as jnp

    import scene as sc
    from scene import RenderResult, Status

    H, W = scene.camera.height, scene.camera.width
    got = {}
    for key, shape in (("status", (H, W)), ("landing", (H, W, 3))):
        v = result_field(res, key)
        if v is None:
            raise RendererError(f"the result has no {key!r} (it must have status and landing).")
        try:
            v = np.asarray(v)
        except Exception as e:
            raise RendererError(f"{key!r} is not an array: {type(e).__name__}: {e}") from None
        if v.shape != shape:
            raise RendererError(f"{key!r} has shape {v.shape}; the scene needs {shape}.")
        got[key] = v
    st = got["status"]
    if st.dtype.kind not in "iu":
        if st.dtype.kind != "f" or not np.all(np.isfinite(st) & (st == np.round(st))):
            raise RendererError(f"status must hold integer Status codes, got dtype {st.dtype}.")
    codes = {int(s) for s in Status}
    bad = ~np.isin(st, list(codes))
    if bad.any():
        i = tuple(int(k) for k in np.argwhere(bad)[0])
        raise RendererError(
            f"status holds {int(bad.sum())} unknown code(s), e.g. {st[i]!r} at pixel (row, "
            f"col) {i}; the codes are {{{', '.join(f'{s.name}: {int(s)}' for s in Status)}}}."
        )
    st = st.astype(np.int32)
    land = got["landing"].astype(np.float64)
    on = st == Status.SPHERE
    n = np.linalg.norm(land, axis=-1)
    badl = on & ~(np.all(np.isfinite(land), axis=-1) & (np.abs(n - 1.0) <= UNIT_TOL))
    if badl.any():
        i = tuple(int(k) for k in np.argwhere(badl)[0])
        raise RendererError(
            f"landing must be a finite unit vector where status is SPHERE: {int(badl.sum())} "
            f"pixel(s) are not, e.g. {land[i].tolist()} (norm {n[i]:.6g}) at pixel {i}."
        )
    land = np.where(on[..., None], land, 0.0)
    colour = result_field(res, "colour")
    if colour is not None:
        colour = np.asarray(colour)
        if colour.shape != (H, W, 3):
            raise RendererError(f"'colour' has shape {colour.shape}; the scene needs {(H, W, 3)}.")
        if not np.all(np.isfinite(colour)):
            bad = int(np.sum(~np.isfinite(colour)))
            raise RendererError(f"'colour' has {bad} non-finite values.")
    # optional: the frequency ratio, scored on shifted skies (docs/physics.md §16)
    g = _sphere_field(res, "g", (H, W), on, lambda v: np.isfinite(v) & (v > 0),
                      "(nu_observed / nu_emitted) must be finite and > 0")  # fmt: skip
    own_colour = colour is not None
    if colour is None:  # the sky at the landing point; shifted by g as the reference shifts it
        sky = np.asarray(sc.sample(scene.sky.texture, jnp.asarray(land)))
        colour = np.zeros(sky.shape)
        shift = g is not None and scene.sky.shift == "doppler"
        colour[on] = sc.exact_colour(g[on], sky[on]) if shift else sky[on]
    dphi = result_field(res, "dphi")
    if dphi is not None:
        dphi = np.asarray(dphi, np.float64)
        if dphi.shape != (H, W):
            raise RendererError(f"'dphi' has shape {dphi.shape}; the scene needs {(H, W)}.")
    # optional: the signed lensing magnification (docs/physics.md §17)
    mu = _sphere_field(res, "magnification", (H, W), on, np.isfinite, "must be finite")
    disk = _disk_fields(scene, res, H, W)
    if disk and not own_colour:  # the disk's crossings over that sky, as the reference's
        K = disk["disk_radius"].shape[-1]
        flat = {k: v.reshape(H * W, K) for k, v in disk.items() if v is not None}
        gk = flat.get("disk_g", np.ones((H * W, K)))
        colour = sc.composite_disk(
            scene,
            colour.reshape(H * W, 3),
            flat["disk_radius"],
            flat["disk_phi"],
            flat["disk_hit"],
            gk,
        ).reshape(H, W, 3)
    return RenderResult(
        status=st,
        landing=land,
        colour=colour.astype(np.float32),
        dphi=dphi,
        impact=None,
        steps=None,
        null_residual=None,
        ang_mom_residual=None,
        g=g,
        magnification=mu,
        **disk,
    )


def _disk_fields(scene, res, H, W) -> dict:
    """The optional disk crossings of a result on a scene with a [disk] (issue 34): disk_radius
    (H, W, K), K = max_order + 1, NaN where the ray has ended before crossing k, else > 0;
    disk_phi (H, W, K) the global azimuth, finite where the radius is; disk_g (H, W, K),
    finite and > 0 on the disk (optional); disk_hit (H, W, K) bool, or where r_inner <= r <=
    r_outer when absent. {} without disk_radius (a renderer that returns only the colour)."""
    r = result_field(res, "disk_radius")
    if r is None or getattr(scene, "disk", None) is None:
        return {}
    K = int(scene.disk.max_order) + 1
    shape = (H, W, K)
    r = np.asarray(r, np.float64)
    if r.shape != shape:
        raise RendererError(f"'disk_radius' has shape {r.shape}; the scene needs {shape}.")
    if np.any(~np.isnan(r) & ~(r > 0)):
        raise RendererError("'disk_radius' must be > 0 or NaN (the ray ended before crossing k).")
    az = result_field(res, "disk_phi")
    if az is None:
        raise RendererError("the result has 'disk_radius' but no 'disk_phi' (both or neither).")
    az = np.asarray(az, np.float64)
    if az.shape != shape or np.any(np.isfinite(r) & ~np.isfinite(az)):
        raise RendererError(
            f"'disk_phi' must have shape {shape} and be finite where disk_radius is, got "
            f"shape {az.shape}."
        )
    hit = result_field(res, "disk_hit")
    if hit is None:
        hit = (r >= float(scene.disk.r_inner)) & (r <= float(scene.disk.r_outer))
    hit = np.asarray(hit)
    if hit.shape != shape:
        raise RendererError(f"'disk_hit' has shape {hit.shape}; the scene needs {shape}.")
    hit = hit.astype(bool) & np.isfinite(r)
    g = result_field(res, "disk_g")
    if g is not None:
        g = np.asarray(g, np.float64)
        if g.shape != shape or np.any(hit & ~(np.isfinite(g) & (g > 0))):
            raise RendererError(f"'disk_g' must have shape {shape} and be finite and > 0 on "
                                "the disk (disk_hit).")  # fmt: skip
        g = np.where(hit, g, 0.0)
    return {"disk_radius": r, "disk_phi": np.where(np.isfinite(r), az, np.nan), "disk_hit": hit,
            "disk_g": g}  # fmt: skip


def _sphere_field(res, key, shape, on, valid, rule):
    """An optional per-pixel field of a result (float64, 0 off the sphere), or None; a
    RendererError naming the first pixel where status is SPHERE and valid(value) fails."""
    v = result_field(res, key)
    if v is None:
        return None
    v = np.asarray(v, np.float64)
    if v.shape != shape:
        raise RendererError(f"{key!r} has shape {v.shape}; the scene needs {shape}.")
    bad = on & ~valid(v)
    if bad.any():
        i = tuple(int(k) for k in np.argwhere(bad)[0])
        raise RendererError(
            f"{key!r} {rule} where status is SPHERE: {int(bad.sum())} pixel(s) are not, e.g. "
            f"{v[i]!r} at pixel {i}."
        )
    return np.where(on, v, 0.0)


def _materialise(res):
    """Every array field of a result on the host (a JAX renderer's work ends here)."""
    for key in ("status", "landing", "colour", "dphi", "g", "magnification", "disk_radius",
                "disk_phi", "disk_hit", "disk_g"):  # fmt: skip
        v = result_field(res, key)
        if v is not None:
            np.asarray(v)


def render_frame(renderer, scene, timing=None):
    """One frame through the interface: `supports(scene)` if the renderer has it, then
    `render(scene)`, then `check_result`; a renderer's failure is an outcome, never raised.

    **Arguments:**
    - `renderer`: a renderer (`FrameRenderer`; one without `render` declines);
    - `scene`: the `scene.Scene` to render;
    - `timing`: optional dict that gets "render_s", the wall time (s) of `render(scene)`
      until its arrays are on the host (the first call of a JIT renderer includes its
      compilation).

    **Returns:** a 3-tuple (result, reason, error): (RenderResult, None, None) when it
    rendered, (None, reason, None) when it declines the scene (`supports` gave a reason or it
    raised `Declined`), (None, None, error) when it raised or returned what the interface
    does not allow (the message says which)."""
    sup = getattr(renderer, "supports", None)
    if callable(sup):
        try:
            ok = sup(scene)
        except Declined as e:  # declining by raising works here too
            return None, str(e) or "declined (no reason given)", None
        except Exception as e:
            return None, None, f"supports() raised {type(e).__name__}: {e}"
        if ok is not True:
            if isinstance(ok, str) and ok:
                return None, ok, None
            return None, None, f"supports() must return True or a reason (str), got {ok!r}"
    if not callable(getattr(renderer, "render", None)):
        return None, "the renderer has no render(scene) (deflection only)", None
    try:
        t0 = time.perf_counter()
        res = renderer.render(scene)
        _materialise(res)
        if timing is not None:
            timing["render_s"] = time.perf_counter() - t0
    except Declined as e:
        return None, str(e) or "declined (no reason given)", None
    except RendererError as e:  # the renderer's own account of what is wrong (the file route)
        return None, None, str(e)
    except Exception as e:
        return None, None, f"render() raised {decline_hint(e)}"
    try:
        return check_result(scene, res), None, None
    except RendererError as e:
        return None, None, str(e)


def rerender_seconds(renderer, scene) -> float | None:
    """The wall time of one more `render(scene)` until its arrays are on the host: a warm call
    (compiled programs and caches of the first are kept; `supports` is not asked again, so
    what a renderer prepares there, a built-in's table, is made inside this call).

    **Arguments:**
    - `renderer`: a `FrameRenderer` that has rendered `scene` once already;
    - `scene`: the `scene.Scene`.

    **Returns:** the seconds (float), or None when the call raises."""
    try:
        t0 = time.perf_counter()
        _materialise(renderer.render(scene))
        return time.perf_counter() - t0
    except Exception:
        return None
