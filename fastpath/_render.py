"""The fast path's public entry points. Each resolves its configuration once (a name or a
`FastConfig`: `_families.resolve`) and calls the family's own methods (`FastConfig`'s
interface): the thesis's psi table (`PsiConfig`), the observer-frame sigma table
(`SigmaConfig`) or the per-pixel analytic variant (`ExactConfig`). G = c = 1; lengths in
units of R."""

import math

import jax.numpy as jnp
import numpy as np

import scene as sc
from scene import RenderResult

from . import _shift
from ._config import FastConfig
from ._families import PsiConfig, resolve
from ._texture import PackedTexture, pack_texture


def reads_table(config) -> bool:
    """Whether the configuration reads a table (built per (r_obs, r_sphere) by `make_table`)."""
    return resolve(config).reads_table


def has_frame(config) -> bool:
    """Whether the configuration has a real-time shader (`frame`): table pipelines without a
    footprint filter (the footprint is `render`'s, in float arithmetic, not the 8-bit
    sampler's)."""
    return resolve(config).frame_refusal() is None


def make_table(r_obs, r_sphere, R, config="thesis"):
    """The table a configuration reads for (r_obs, r_sphere): a psi `Table`, a `SigmaTable`,
    or None for a configuration without one ("exact")."""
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


def _no_disk(scene: sc.Scene):
    """The fast path draws the sky alone (the disk's tables are issue 33): a disk scene is
    refused, never drawn without its disk."""
    if getattr(scene, "disk", None) is not None:
        raise ValueError(
            f"scene {scene.name!r} has a [disk]: the fast path draws the sky alone and does "
            "not take disk scenes yet; render it with reference.render (python -m reference "
            "render)."
        )


def supports(scene: sc.Scene, config="thesis"):
    """True when the configuration renders the scene, else the reason it declines (a string):
    the thesis's pipeline at r = R exactly, float16 beyond its limits (docs/physics.md §11).
    Builds the table when the reason depends on it (`table_for` keeps it)."""
    try:
        table_for(scene, config)
    except ValueError as e:
        return str(e)
    return True


def table_for(scene: sc.Scene, config="thesis"):
    """The table `render` reads for this scene (None for a configuration without one), after
    the configuration's refusals: ValueError with the reason it declines the scene, as
    `supports` gives it. `render(scene, config, table=table_for(scene, config))` is
    `render(scene, config)` bit for bit."""
    _no_disk(scene)
    cfg = resolve(config)
    return _prepared(scene.observer, scene.r_sphere, scene.R, cfg, None)


def render(scene: sc.Scene, config="thesis", *, table=None) -> RenderResult:
    """Fast-path render with a named configuration (or a FastConfig); returns the reference's
    result type. Pass `table` (from `make_table`, for the same configuration, r_obs and
    r_sphere) to reuse it."""
    _no_disk(scene)
    cfg = resolve(config)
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
    )


def _framed(config) -> FastConfig:
    """The configuration, refused with its reason where it has no real-time shader."""
    cfg = resolve(config)
    reason = cfg.frame_refusal()
    if reason:
        raise ValueError(f"config {config!r}: {reason}")
    return cfg


def frame(scene: sc.Scene, config="sigma", *, table=None, texture: PackedTexture | None = None):
    """One displayable frame: (height, width) uint32 RGBA8 (R in the low byte), sRGB; with a
    sky shift = "doppler", the colour shifted by each pixel's g and tone mapped (Reinhard on
    the luminance at 0 EV, `diskio.tone_map`). Pass the
    `table` (rebuilt only when r_obs or r_sphere change) and the `pack_texture` result to skip
    that work between frames. Sigma and psi (thesis) tables have a real-time shader; the
    per-pixel analytic variant ("exact", seconds a frame) has none."""
    _no_disk(scene)
    cfg = _framed(config)
    table = _prepared(scene.observer, scene.r_sphere, scene.R, cfg, table)
    if texture is None:
        texture = pack_texture(scene.sky.texture)
    rgba = cfg.frame(scene, table, texture)
    if scene.sky.shift == "doppler":  # g, then M(g), tone map and sRGB8 (`_shift`)
        rgba = _shift.shift_frame(rgba, cfg.ratio(scene, table))
    return rgba


def texel_words(scene: sc.Scene, config="sigma", *, table=None, texture=None):
    """Per pixel (height, width) the packed-texture index k and the weights word w (int32)
    that `frame` gathers and blends with: what the shader reads from the sky texture, for
    benchmarks of that read (`benchmarks.bench_xla_costs`) and inspection."""
    cfg = _framed(config)
    table = _prepared(scene.observer, scene.r_sphere, scene.R, cfg, table)
    if texture is None:
        texture = pack_texture(scene.sky.texture)
    return cfg.texel_words(scene, table, texture)


def table_coordinate(scene: sc.Scene, config="thesis", *, table=None):
    """Per pixel (height, width), the continuous table coordinate the configuration reads:
    psi/dpsi (psi tables) or the graded node coordinate x (sigma tables), in units of one
    table interval. Its pixel-to-pixel differences say how many table samples cover a pixel
    (the thesis's blockiness where few samples cover many pixels, §5.2)."""
    cfg = resolve(config)
    reason = cfg.coordinate_refusal()
    if reason:
        raise ValueError(f"config {config!r}: {reason}")
    table = _prepared(scene.observer, scene.r_sphere, scene.R, cfg, table)
    return cfg.coordinate(scene, table)


def deflection(alpha, r_obs, r_sphere, *, config="thesis", observer="canonic", r_start=None, R=1.0):
    """Per-ray fast path mirroring `reference.deflection`: (status, dphi) through the table.
    One table is built per distinct (r_obs, r_sphere, r_start)."""
    cfg = resolve(config)
    kind = sc.radial_kind(observer)  # the radial observers of the per-ray API
    a, ro, rs = np.broadcast_arrays(
        np.asarray(alpha, float), np.asarray(r_obs, float), np.asarray(r_sphere, float)
    )
    rst = np.broadcast_to(np.asarray(r_start if r_start is not None else np.nan, float), a.shape)
    if np.any((a < 0) | (a > math.pi) | ~np.isfinite(a)):
        raise ValueError("alpha must lie in [0, pi] rad.")
    status = np.zeros(a.shape, np.int32)
    dphi = np.zeros(a.shape)
    keys = np.stack([ro.ravel(), rs.ravel(), rst.ravel()], axis=-1)
    uniq, inv = np.unique(keys, axis=0, return_inverse=True)
    inv = inv.reshape(a.shape)
    for j, (r0, r1, r2) in enumerate(uniq):
        o = kind.observer(r0, r2 if kind.needs_r_start else None, R=R)
        reason = cfg.refusal(o)
        if reason:
            raise ValueError(reason)
        if not (r1 > R) or r1 == r0:
            raise ValueError(f"r_sphere must be > R = {R} and differ from r_obs, got {r1}.")
        table = _prepared(o, r1, R, cfg, None)
        m = inv == j
        d = jnp.stack([jnp.sin(a[m]), jnp.zeros(m.sum()), jnp.cos(a[m])], axis=-1)
        st_, dp = cfg.deflection(o, d, r1, table)
        status[m], dphi[m] = np.asarray(st_), np.asarray(dp, float)
    return status, dphi


def _psi_config(config, what) -> PsiConfig:
    cfg = resolve(config)
    if not isinstance(cfg, PsiConfig):
        raise ValueError(
            f"{what} is defined for psi-table configurations (the thesis's); {config!r} has "
            f"table={cfg.family!r}."
        )
    return cfg


def canonic_directions(scene: sc.Scene, config="thesis"):
    """Per pixel (height, width, 3) the canonic observer's viewing direction (right, up,
    forward) of the photon, as a psi-table configuration computes it before its table read
    (aberration, tilt, frame; in its arithmetic and dtype): where the polar arithmetic's
    arcsin steps leave §7.3's error (benchmarks `cone`). Only psi-table configurations have one."""
    cfg = _psi_config(config, "canonic_directions")
    reason = cfg.refusal(scene.observer)
    if reason:
        raise ValueError(reason)
    return cfg.canonic_directions(scene.observer, scene.camera)


def motion_axis(scene: sc.Scene, config="thesis"):
    """The direction of motion relative to the canonic observer, as a psi-table configuration
    uses it (after its tilt rule), in the observer's standard frame (right, up, forward; its
    PsiConfig.standard_frame): the axis of §7.3's cone. Zero for a static observer."""
    from ._psi_polar import motion_axis as axis

    return np.asarray(axis(scene.observer, _psi_config(config, "motion_axis")))
