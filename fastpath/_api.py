"""The fast path's public entry points. Each resolves its configuration once (a name or a
`FastConfig`: `_families.resolve`) and calls the family's own methods (`FastConfig`'s
interface): the thesis's psi table (`PsiConfig`), the observer-frame sigma table
(`SigmaConfig`) or the per-pixel analytic variant (`ExactConfig`). G = c = 1; lengths in
units of R."""

import numpy as np

import scene as sc
from scene import RenderResult

from . import _shift
from ._config import FastConfig
from ._families import PsiConfig, resolve
from ._texture import PackedTexture, pack_texture


def reads_table(config) -> bool:
    """Whether the configuration reads a table (built per (r_obs, r_sphere) by `make_table`).

    **Arguments:**

    - `config`: a configuration name (`configurations()`) or a `FastConfig`.

    **Returns:**

    A bool.
    """
    return resolve(config).reads_table


def has_display(config) -> bool:
    """Whether the configuration has a real-time shader (`display`).

    Table pipelines without a footprint filter have one (the footprint is `render`'s, in float
    arithmetic, not the 8-bit sampler's).

    **Arguments:**

    - `config`: a configuration name (`configurations()`) or a `FastConfig`.

    **Returns:**

    A bool.
    """
    return resolve(config).display_refusal() is None


def make_table(r_obs, r_sphere, R, config="thesis"):
    """The table a configuration reads for (r_obs, r_sphere).

    **Arguments:**

    - `r_obs`: the observer's radius.
    - `r_sphere`: the sky sphere's radius (may be inf).
    - `R`: the horizon radius.
    - `config`: a configuration name (`configurations()`; default "thesis") or a `FastConfig`.

    **Returns:**

    A psi `Table`, a `SigmaTable`, or None for a configuration without one ("exact").

    **Raises:**

    - `ValueError` for an unknown configuration, and for a psi table at r_obs = R.
    """
    return resolve(config).make_table(r_obs, r_sphere, R)


def _prepared(observer, r_sphere, R, cfg: FastConfig, table):
    """The configuration's refusals (before the table, then with it), raised as ValueError,
    and the table: the one passed in, or a new one for the observer's radius."""
    reason = cfg.refusal(observer)
    if reason:
        raise ValueError(reason)
    if table is None:
        table = cfg.make_table(float(observer.r), float(r_sphere), float(R))
    reason = cfg.table_refusal(table, observer)
    if reason:
        raise ValueError(reason)
    return table


def _no_disk(scene: sc.Scene, reason):
    """A disk scene refused with the reason (None: taken), never drawn without its disk:
    `render`, `display` and `disk_table_for` pass the configuration's `disk_refusal()`."""
    if getattr(scene, "disk", None) is not None and reason:
        raise ValueError(f"scene {scene.name!r} has a [disk]: {reason}.")


def supports(scene: sc.Scene, config="thesis"):
    """Whether the configuration renders the scene.

    The reasons it declines include the thesis's pipeline at r = R exactly and float16 beyond
    its limits (docs/physics.md §11). Builds the table when the reason depends on it
    (`table_for` keeps it).

    **Arguments:**

    - `scene`: the `scene.Scene`.
    - `config`: a configuration name (`configurations()`; default "thesis") or a `FastConfig`.

    **Returns:**

    True when it renders the scene, else the reason it declines (a string).
    """
    try:
        table_for(scene, config)
    except ValueError as e:
        return str(e)
    return True


def table_for(scene: sc.Scene, config="thesis"):
    """The table `render` reads for this scene, after the configuration's refusals.

    `render(scene, config, table=table_for(scene, config))` is `render(scene, config)` bit for
    bit.

    **Arguments:**

    - `scene`: the `scene.Scene`.
    - `config`: a configuration name (`configurations()`; default "thesis") or a `FastConfig`.

    **Returns:**

    A psi `Table`, a `SigmaTable`, or None for a configuration without one.

    **Raises:**

    - `ValueError` with the reason it declines the scene, as `supports` gives it (a disk scene
      for a configuration without a disk, a refusal of the observer or of the table, an
      unknown configuration).
    """
    cfg = resolve(config)
    _no_disk(scene, cfg.disk_refusal())
    return _prepared(scene.observer, scene.r_sphere, scene.R, cfg, None)


def render(scene: sc.Scene, config="thesis", *, table=None) -> RenderResult:
    """Fast-path render with a named configuration (or a `FastConfig`).

    Returns the reference's result type. A scene with a [disk] is drawn by the sigma
    configurations (the disk's crossings from the radius table beside the sigma table,
    `fastpath._sigma_disk`, composited over the sky as the reference does); the others decline
    it with the reason (`FastConfig.disk_refusal`).

    **Arguments:**

    - `scene`: the `scene.Scene` to render (camera H x W pixels).
    - `config`: a configuration name (`configurations()`; default "thesis") or a `FastConfig`.
    - `table` (keyword-only): the table to reuse (from `make_table` or `table_for`, for the same
      configuration, r_obs and r_sphere); None (default): built here.

    **Returns:**

    A `scene.RenderResult`: `status` (H, W) int32 `scene.Status` codes, `landing` (H, W, 3)
    unit directions (0 off the sphere) and `dphi` (H, W) in the configuration's dtype
    ("exact": float64), `colour` (H, W, 3) float32 linear RGB (black off the sphere);
    `impact`, `null_residual`, `ang_mom_residual` (H, W) float64 zeros and `steps` (H, W) int32
    zeros; `g` (H, W) in the configuration's dtype where the sky has shift = "doppler" (0 off
    the sphere), else None; `magnification` (H, W) for footprint="aniso", else None; with a
    disk, `disk_radius`, `disk_phi` (H, W, K) in the configuration's dtype (NaN where the ray
    has ended before crossing k), `disk_hit` (H, W, K) bool and `disk_g` (H, W, K) (0 off the
    disk), K = max_order + 1, and `colour` with the disk composited.

    **Raises:**

    - `ValueError` with the reason the configuration declines the scene (`supports`; a disk
      scene for a configuration without a disk), and where the frequency ratio g is not
      finite and positive on a SPHERE pixel (the dtype cannot hold the observer's Doppler
      factor).
    - `RuntimeError` for a disk scene whose colours are spectral sums (blackbody emission, or
      the texture with shift = "doppler") without JAX's 64-bit mode (`scene.composite_disk`'s
      sums run in float64).
    """
    cfg = resolve(config)
    _no_disk(scene, cfg.disk_refusal())
    table = _prepared(scene.observer, scene.r_sphere, scene.R, cfg, table)
    status, landing, colour, dphi, mu = cfg.render(scene, table)
    g = None
    if scene.sky.shift == "doppler":  # "none" runs none of this (bit for bit as before)
        colour, g = _shift.shifted(status, colour, cfg.ratio(scene, table), cfg.dtype)
        on = np.asarray(status) == sc.Status.SPHERE
        gh = np.asarray(g)[on]
        bad = int(np.sum(~(np.isfinite(gh) & (gh > 0))))
        if bad:  # refused, not returned as NaN: the dtype cannot hold this Doppler factor
            raise ValueError(
                f"config {cfg.dtype} {cfg.pipeline}: the frequency ratio g is not finite and "
                f"positive on {bad} SPHERE pixel(s) (its {cfg.dtype} arithmetic cannot "
                "represent this observer's Doppler factor); use a float64 configuration."
            )
    cam = scene.camera
    disk = {}
    if getattr(scene, "disk", None) is not None:  # the disk over the sky (scene.composite_disk)
        r, az, hit, gd = cfg.disk(scene, table)
        K = r.shape[-1]
        flat = [a.reshape(-1, K) for a in (r, az, hit, gd)]
        colour = sc.composite_disk(scene, np.asarray(colour).reshape(-1, 3), *flat)
        colour = colour.reshape(cam.height, cam.width, 3)
        disk = {"disk_radius": r, "disk_phi": az, "disk_hit": hit, "disk_g": gd}
    z = np.zeros((cam.height, cam.width))
    return RenderResult(
        status=status,
        landing=landing,
        colour=colour,
        dphi=dphi,
        impact=z,
        steps=np.zeros((cam.height, cam.width), np.int32),
        null_residual=z,
        ang_mom_residual=z,
        g=g,
        magnification=mu,
        **disk,
    )


def _displayed(config) -> FastConfig:
    """The configuration, refused with its reason where it has no real-time shader."""
    cfg = resolve(config)
    reason = cfg.display_refusal()
    if reason:
        raise ValueError(f"config {config!r}: {reason}")
    return cfg


def display(scene: sc.Scene, config="sigma", *, table=None, texture: PackedTexture | None = None,
            disk_table=None):  # fmt: skip
    """One displayable image: the real-time shader of the table configurations (`frame` before).

    sRGB; with a sky shift = "doppler", the colour shifted by each pixel's g and tone mapped
    (Reinhard on the luminance at 0 EV, `diskio.tone_map`). Sigma and psi (thesis) tables have a
    real-time shader; the per-pixel analytic variant ("exact", seconds a frame) has none
    (`has_display`).

    **Arguments:**

    - `scene`: the `scene.Scene` (camera H x W pixels).
    - `config`: a configuration name (`configurations()`; default "sigma") or a `FastConfig`.
    - `table` (keyword-only): the table to reuse (rebuilt only when r_obs or r_sphere change);
      None (default): built here.
    - `texture` (keyword-only): the `pack_texture` result of the scene's sky texture, to skip
      that work between frames; None (default): packed here.
    - `disk_table` (keyword-only): for a disk scene, the `disk_table_for` result to reuse
      (rebuilt only when r_obs, r_sphere or the disk's max_order change); None (default):
      built here.

    A disk scene (sigma configurations) is drawn with the same crossings as `render`, its
    emission composited over the sky and the frame tone mapped (`fastpath._disk_frame`).

    **Returns:**

    (H, W) uint32 RGBA8 pixels (R in the low byte; `rgba8` splits them).

    **Raises:**

    - `ValueError` for a disk scene of a configuration without a disk, a configuration without
      a real-time shader, a refusal of the scene (`supports`), and without JAX x64 (64-bit
      packed texels).
    """
    cfg = _displayed(config)
    _no_disk(scene, cfg.disk_refusal())
    table = _prepared(scene.observer, scene.r_sphere, scene.R, cfg, table)
    if texture is None:
        texture = pack_texture(scene.sky.texture)
    rgba = cfg.display(scene, table, texture)
    g_sky = cfg.ratio(scene, table) if scene.sky.shift == "doppler" else None
    if getattr(scene, "disk", None) is not None:  # the disk over the sky, tone mapped
        return cfg.display_disk(scene, table, rgba, g_sky, disk_table)
    if g_sky is not None:  # g, then M(g), tone map and sRGB8 (`_shift`)
        rgba = _shift.shift_frame(rgba, g_sky)
    return rgba


def disk_table_for(scene: sc.Scene, config="sigma", *, table=None):
    """The disk's table of a disk scene for `display` to reuse between frames.

    The radius along each sigma node's ray against the swept angle (`fastpath._sigma_disk`),
    for the scene's observer radius, sky sphere and crossings k = 0 .. max_order; like the sky
    table it depends on r_obs and r_sphere only.

    **Arguments:**

    - `scene`: a `scene.Scene` with a `[disk]`.
    - `config`: a configuration name or a `FastConfig` with a disk (default "sigma").
    - `table` (keyword-only): the configuration's sky table to build beside (None: built here).

    **Returns:**

    The `SigmaDiskTable`.

    **Raises:**

    - `ValueError` for a scene without a disk, a configuration without a disk table (its
      reason), and the refusals of `table_for`.
    """
    cfg = resolve(config)
    if getattr(scene, "disk", None) is None:
        raise ValueError(f"scene {scene.name!r} has no [disk]: there is no disk table to build.")
    _no_disk(scene, cfg.disk_refusal())
    table = _prepared(scene.observer, scene.r_sphere, scene.R, cfg, table)
    dtab = cfg.disk_table(scene, table)
    if dtab is None:
        raise ValueError(f"config {config!r} draws the disk without a table (per pixel).")
    return dtab


def texel_words(scene: sc.Scene, config="sigma", *, table=None, texture=None):
    """Per pixel the packed-texture index and weights word that `display` gathers and blends with.

    What the shader reads from the sky texture, for benchmarks of that read
    (`benchmarks.bench.xla_costs`) and inspection.

    **Arguments:**

    - `scene`, `config` (default "sigma"), `table`, `texture` (keyword-only): as `display`.

    **Returns:**

    A tuple `(k, w)` of (H, W) int32 arrays: k the packed texel index (bilinear footprint k,
    k+1, k+W, k+W+1), w = tx | ty << 9 | on_sphere << 18 (8-bit weights in 256ths, 0..256).

    **Raises:**

    - `ValueError` as `display` (a configuration without a real-time shader, a refusal).
    """
    cfg = _displayed(config)
    table = _prepared(scene.observer, scene.r_sphere, scene.R, cfg, table)
    if texture is None:
        texture = pack_texture(scene.sky.texture)
    return cfg.texel_words(scene, table, texture)


def table_coordinate(scene: sc.Scene, config="thesis", *, table=None):
    """Per pixel the continuous table coordinate the configuration reads.

    psi/dpsi (psi tables) or the graded node coordinate x (sigma tables), in units of one table
    interval. Its pixel-to-pixel differences say how many table samples cover a pixel (the
    thesis's blockiness where few samples cover many pixels, §5.2).

    **Arguments:**

    - `scene`: the `scene.Scene` (camera H x W pixels).
    - `config`: a configuration name (`configurations()`; default "thesis") or a `FastConfig`.
    - `table` (keyword-only): the table to reuse; None (default): built here.

    **Returns:**

    An (H, W) float array.

    **Raises:**

    - `ValueError` for a configuration without a table coordinate ("exact") and for a refusal
      of the scene.
    """
    cfg = resolve(config)
    reason = cfg.coordinate_refusal()
    if reason:
        raise ValueError(f"config {config!r}: {reason}")
    table = _prepared(scene.observer, scene.r_sphere, scene.R, cfg, table)
    return cfg.coordinate(scene, table)


def _psi_config(config, what) -> PsiConfig:
    cfg = resolve(config)
    if not isinstance(cfg, PsiConfig):
        raise ValueError(
            f"{what} is defined for psi-table configurations (the thesis's); {config!r} has "
            f"table={cfg.family!r}."
        )
    return cfg


def canonic_directions(scene: sc.Scene, config="thesis"):
    """Per pixel the canonic observer's viewing direction of the photon, before the table read.

    As a psi-table configuration computes it (aberration, tilt, frame; in its arithmetic and
    dtype): where the polar arithmetic's arcsin steps leave §7.3's error (benchmarks `cone`).
    Only psi-table configurations have one.

    **Arguments:**

    - `scene`: the `scene.Scene` (camera H x W pixels).
    - `config`: a psi-table configuration's name (default "thesis") or a `PsiConfig`.

    **Returns:**

    An (H, W, 3) float64 array of unit (right, up, forward) components.

    **Raises:**

    - `ValueError` for a configuration that is not a psi table's, and for its refusal of the
      observer (r = R).
    """
    cfg = _psi_config(config, "canonic_directions")
    reason = cfg.refusal(scene.observer)
    if reason:
        raise ValueError(reason)
    return cfg.canonic_directions(scene.observer, scene.camera)


def motion_axis(scene: sc.Scene, config="thesis"):
    """The direction of motion relative to the canonic observer, as the psi pipeline uses it.

    After its tilt rule, in the observer's standard frame (right, up, forward; its
    PsiConfig.standard_frame): the axis of §7.3's cone.

    **Arguments:**

    - `scene`: the `scene.Scene`.
    - `config`: a psi-table configuration's name (default "thesis") or a `PsiConfig`.

    **Returns:**

    A (3,) numpy array (float64 under x64): the unit direction, zero for a static observer.

    **Raises:**

    - `ValueError` for a configuration that is not a psi table's.
    """
    from ._psi_polar import motion_axis as axis

    return np.asarray(axis(scene.observer, _psi_config(config, "motion_axis")))
