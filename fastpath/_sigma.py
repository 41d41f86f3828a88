"""The observer-frame sigma table's per-pixel pipeline (beyond the thesis; the table and its
derivation: `_sigma_table`, docs/physics.md §9), as `SigmaConfig`'s program (`_families`): per pixel
the momenta from the observer's own tetrad (`_momenta`), sigma, omega and p = k_perp/|k|, the
exact status from thresholds on omega, the graded node coordinate, and the landing direction
A r_hat + Q (p_theta theta_hat + p_phi phi_hat) read from the table; no trig per pixel.

`render` and the displayed frame share the per-frame constants (`SigmaUniforms`, built by
their own program) and the per-pixel arithmetic (`sigma_geometry`, the interpolation columns,
`landing_direction`); the frame then takes the real-time texture path (`_texture`) in small
programs, each boundary materialising a few arrays on purpose (docs/performance.md).
G = c = 1; lengths in units of R."""

import functools as ft

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import scene as sc
from scene import Status

from . import _footprint, _texture
from ._config import FastConfig
from ._interp import interpolate, interpolate_columns, node_columns
from ._momenta import (
    MomentumCoefficients,
    direction_momenta,
    momenta,
    momentum_coefficients,
    pixel_momenta,
)
from ._sigma_table import (
    SigmaConstants,
    SigmaTable,
    build_sigma_table,
    coordinate_of,
    sigma_constants,
    sigma_coordinate,
    sigma_status,
    status_of,
)


def _sigma_of(k):
    """(sigma, omega, p): sigma = -k_r/|k|, omega = |k_perp|^2/|k|^2 = 1 - sigma^2 without
    cancellation, p = k_perp/|k| (2 arrays), for k = [k_r, k_theta, k_phi] local components."""
    inv = 1.0 / jnp.sqrt(k[0] * k[0] + k[1] * k[1] + k[2] * k[2])
    p = [k[1] * inv, k[2] * inv]
    return -k[0] * inv, p[0] * p[0] + p[1] * p[1], p


def sigma_rays(obs, camera, dt, rows=None, radial=None):
    """The sigma pipeline's rays per pixel: sigma, omega, p, the energy's sign and the basis.

    See `_sigma_of` and `fastpath._sigma`: sigma = -k_r/|k|, omega = |k_perp|^2/|k|^2 =
    1 - sigma^2 without cancellation, p = k_perp/|k|, from the momenta of the observer's own
    tetrad (`_momenta.pixel_momenta`).

    **Arguments:**

    - `obs`: the `scene.Observer`.
    - `camera`: the `scene.Camera` (H x W pixels).
    - `dt`: the pixel dtype.
    - `rows`: optional NDC y values of some rows instead of the whole image (None: all H).
    - `radial`: static, as in `scene.tetrad` (None: the observer's).

    **Returns:**

    A tuple `(sigma, omega, p, e_pos, basis)`: `sigma`, `omega` (H, W) in dt, `p` a list of 2
    (H, W) arrays (the theta and phi components), `e_pos` (H, W) bool (E > 0), and `basis`
    (3, 3) in dt, rows r_hat, theta_hat, phi_hat. With `rows`, (len(rows), W) in place of
    (H, W).
    """
    k, e, basis = pixel_momenta(obs, camera, dt, rows, radial)
    sigma, omega, p = _sigma_of(k)
    return sigma, omega, p, e > 0, basis


def sigma_landing(table: SigmaTable, sigma, omega, p, e_pos, basis, interp):
    """Status, node coordinate and landing direction of rays, read from the sigma table.

    The landing direction's 3 Cartesian components are A r_hat + Q (p_theta theta_hat + p_phi
    phi_hat) (unit up to the interpolation error). One program; `render` and the real-time
    shader use the same arithmetic from per-frame constants (`sigma_uniforms`).

    **Arguments:**

    - `table`: the `SigmaTable`.
    - `sigma`, `omega`, `p`, `e_pos`, `basis`: the rays, as `sigma_rays` returns them.
    - `interp`: "linear" or "cubic" (`SigmaConfig.interp`).

    **Returns:**

    A tuple `(status, x, landing)`: `status` int32 `scene.Status` codes and `x` the fractional
    node coordinate, both of sigma's shape, and `landing` a list of 3 arrays of that shape.
    """
    status = sigma_status(sigma, e_pos, table, omega)
    x = sigma_coordinate(sigma, table, omega)
    A = interpolate(table.A, x, interp)
    Q = interpolate(table.Q, x, interp)
    return status, x, landing_direction(basis, A, Q, p[0], p[1])


def landing_direction(basis, A, Q, p0, p1):
    """A r_hat + Q (p_theta theta_hat + p_phi phi_hat), 3 Cartesian components."""
    q1, q2 = Q * p0, Q * p1
    return [A * basis[0, j] + q1 * basis[1, j] + q2 * basis[2, j] for j in range(3)]


class SigmaUniforms(eqx.Module):
    """The per-frame constants (a shader's uniforms), in the pixel dtype, of everything the
    per-pixel sigma pipeline reads: the momenta's coefficients, the table's scalars and its
    interpolation columns (`_interp.node_columns`) for A, Q and dphi. Built by its own
    program (`sigma_uniforms`) and passed to the per-pixel ones, which `render` and
    `fastpath.display` share: fused into a per-pixel program, XLA CPU evaluates such scalar
    work (tan of the field of view, casts, 1/r_obs) inside every per-pixel loop, at a cost and
    with results that depend on the fusion (1-2 float32 ulp in k)."""

    co: MomentumCoefficients
    sk: SigmaConstants
    A: tuple
    Q: tuple
    dphi: tuple


@ft.partial(jax.jit, static_argnames=("cfg", "radial"))
def sigma_uniforms(table: SigmaTable, obs, camera, cfg: FastConfig, radial: bool) -> SigmaUniforms:
    """`SigmaUniforms` of (table, observer, camera) for configuration cfg (static radial: as
    in `scene.tetrad`)."""
    dt = jnp.dtype(cfg.dtype)
    return SigmaUniforms(
        co=momentum_coefficients(obs, camera, dt, radial),
        sk=sigma_constants(table, dt),
        A=node_columns(table.A, cfg.interp, dt),
        Q=node_columns(table.Q, cfg.interp, dt),
        dphi=node_columns(table.dphi, cfg.interp, dt),
    )


def sigma_geometry(sf: SigmaUniforms, y):
    """Rows at NDC y (the pixel dtype): status, node coordinate x, and p = k_perp/|k|
    (2 arrays)."""
    return sigma_geometry_at(sf, sf.co.x1[None, :], y[:, None])


def sigma_geometry_at(sf: SigmaUniforms, X, Y):
    """`sigma_geometry` at NDC (X, Y) (broadcasting arrays in the pixel dtype)."""
    k, e = momenta(sf.co, X, Y)
    sigma, omega, p = _sigma_of(k)
    return status_of(sf.sk, sigma, omega, e > 0), coordinate_of(sf.sk, sigma, omega), p


def unit_landing(sf: SigmaUniforms, x, p, interp):
    """The landing direction read from the table at node coordinate x (3 unit components)
    and dphi: A r_hat + Q (p_theta theta_hat + p_phi phi_hat), normalised."""
    A = interpolate_columns(sf.A, x, interp)
    Q = interpolate_columns(sf.Q, x, interp)
    dphi = interpolate_columns(sf.dphi, x, interp)
    L = landing_direction(sf.co.basis, A, Q, p[0], p[1])
    inv = 1.0 / jnp.sqrt(L[0] * L[0] + L[1] * L[1] + L[2] * L[2])
    return [c * inv for c in L], dphi


@ft.partial(jax.jit, static_argnames=("interp",))
def _shade(sf: SigmaUniforms, texture, interp: str):
    status, x, p = sigma_geometry(sf, sf.co.y1)
    L, dphi = unit_landing(sf, x, p, interp)
    ok = status == Status.SPHERE
    landing = jnp.stack([jnp.where(ok, c, 0.0) for c in L], axis=-1)
    colour = sc.sample(texture, landing.astype(jnp.float32))
    colour = jnp.where(ok[..., None], colour, 0.0).astype(jnp.float32)
    return status, landing, colour, jnp.where(ok, dphi, 0.0)


@jax.jit
def _coordinate_program(sf):
    return sigma_geometry(sf, sf.co.y1)[1]


def table_refusal(table: SigmaTable, cfg: FastConfig, observer):
    """Where float16 cannot give a sigma table's statuses, the refusal, naming the values and
    the rule (docs/physics.md §11), else None:
    - omega* (the critical ray's sin^2 psi~, about 27 R^2 / 4 r_obs^2 far away) must be a
      normal float16 (>= 6.1e-5, r_obs below about 330 R); below, float16 has fewer than 11
      significant bits and then none;
    - the observer's 4-velocity in Kerr-Schild components must stay below 32: the per-pixel
      momenta cancel terms of size |u| down to results of size 1/|u|, a relative rounding of
      eps |u|^2, which reaches 1 at |u| = 32 in float16 (eps = 9.8e-4)."""
    if jnp.dtype(cfg.dtype) != jnp.float16:
        return None
    om_c, tiny = float(table.om_c), float(np.finfo(np.float16).tiny)
    if om_c < tiny:
        return (
            f"dtype float16 cannot resolve the shadow seen from r_obs = {float(table.r_obs):g}: "
            f"its critical omega* = sin^2(psi~_c) = {om_c:.3g} is below float16's smallest "
            f"normal number {tiny:.3g} (r_obs must be below about 330 R); use float32 or "
            "float64."
        )
    u = float(np.max(np.abs(np.asarray(sc.tetrad(observer)[0]))))
    if u > 32.0:
        return (
            f"dtype float16 cannot represent the pixel momenta of an observer whose "
            f"Kerr-Schild 4-velocity reaches {u:.3g}: it must stay <= 32 (float16 rounding "
            "times |u|^2 below 1); use float32 or float64."
        )
    return None


def _geometry_rows(sf: SigmaUniforms, y):
    """Rows at NDC y: the node coordinate x with the status folded into its sign (x >= 0
    for SPHERE, -1 - x otherwise) and p = k_perp/|k| (`sigma_geometry`)."""
    status, x, p = sigma_geometry(sf, y)
    return jnp.where(status == Status.SPHERE, x, -1.0 - x), p[0], p[1]


def _lookup_rows(sf: SigmaUniforms, xs, interp):
    """A and Q interpolated at the node coordinate unfolded from xs (2 or 4 gathers each)."""
    x = jnp.where(xs >= 0, xs, -1.0 - xs)
    return interpolate_columns(sf.A, x, interp), interpolate_columns(sf.Q, x, interp)


def _angles_rows(basis, A, Q, p0, p1):
    """The landing direction A r_hat + Q (p_theta theta_hat + p_phi phi_hat) (as in
    `render`) to longitude and latitude (float32, polynomial atan2)."""
    return _texture.lon_lat(landing_direction(basis, A, Q, p0, p1))


@ft.partial(jax.jit, static_argnames=("mesh",))
def _geometry_program(sf, y, mesh):
    return _texture.over_rows(mesh, _geometry_rows, (sf,), (y,))


@ft.partial(jax.jit, static_argnames=("interp", "mesh"))
def _lookup_program(sf, xs, interp, mesh):
    return _texture.over_rows(mesh, lambda sf, xs: _lookup_rows(sf, xs, interp), (sf,), (xs,))


@ft.partial(jax.jit, static_argnames=("mesh",))
def _angles_program(basis, A, Q, p0, p1, mesh):
    return _texture.over_rows(mesh, _angles_rows, (basis,), (A, Q, p0, p1))


def _words(sf: SigmaUniforms, tex: _texture.PackedTexture, cfg: FastConfig, mesh):
    """The per-pixel texel index and weights word: the geometry, lookup, angles and texel
    programs."""
    xs, p0, p1 = _geometry_program(sf, sf.co.y1, mesh)
    A, Q = _lookup_program(sf, xs, cfg.interp, mesh)
    lon, lat = _angles_program(sf.co.basis, A, Q, p0, p1, mesh)
    return _texture.texel_program(lon, lat, xs, tex.height, tex.width, mesh)


def _frame_inputs(scene: sc.Scene, cfg: FastConfig, table: SigmaTable, tex):
    """The row mesh (None with one device or rows it does not divide), the uniforms and the
    texels, copied to every device when the rows are split."""
    mesh = _texture.row_mesh(scene.camera.height)
    sf = sigma_uniforms(table, scene.observer, scene.camera, cfg, scene.observer.radial)
    texels = tex.texels
    if mesh is not None:
        sf, texels = _texture.replicated((sf, texels))
    return mesh, sf, texels


def texel_words(scene: sc.Scene, cfg: FastConfig, table: SigmaTable, tex):
    """Per pixel the texel index k and weights word w that the displayed frame gathers and
    blends with (`_texture`)."""
    mesh, sf, _ = _frame_inputs(scene, cfg, table, tex)
    return _words(sf, tex, cfg, mesh)


def display(scene: sc.Scene, cfg: FastConfig, table: SigmaTable, tex):
    """The displayed frame in seven compiled programs: the uniforms (`sigma_uniforms`), then
    per pixel the geometry (node coordinate with the status in its sign, p), the table lookup
    (A, Q), the angles (lon, lat), the texel words (k, w), the gathers and the blend. Each
    boundary materialises a few arrays on purpose: fused, XLA CPU evaluated per-frame scalar
    work inside every per-pixel loop, recomputed shared per-pixel values in each of up to 14
    loops (one per output, or per "expensive" operand with several uses), and emitted gathers
    with their index computation inside a scalar loop (measured: docs/performance.md). With
    several local devices every per-pixel program runs on each device's share of the rows."""
    mesh, sf, texels = _frame_inputs(scene, cfg, table, tex)
    k, w = _words(sf, tex, cfg, mesh)
    return _texture.texels_to_pixels(texels, k, w, tex, mesh)


def render(scene: sc.Scene, cfg: FastConfig, table: SigmaTable):
    """(status, landing, colour, dphi) per pixel: the uniforms, then one per-pixel program."""
    obs = scene.observer
    sf = sigma_uniforms(table, obs, scene.camera, cfg, obs.radial)
    return _shade(sf, scene.sky.texture, cfg.interp)


def footprint_landing(sf: SigmaUniforms, X, Y, interp):
    """The sigma pipeline's unit landing direction at NDC (X, Y) (as `_shade`), its status and
    dphi: the function `_footprint.footprint_program` differentiates."""
    status, x, p = sigma_geometry_at(sf, X, Y)
    L, dphi = unit_landing(sf, x, p, interp)
    return L, status, dphi


# one function object per interpolant, so that `footprint_program` compiles once for each
_FOOTPRINT_LANDINGS = {i: ft.partial(footprint_landing, interp=i) for i in ("linear", "cubic")}


def footprint_render(scene: sc.Scene, cfg: FastConfig, table: SigmaTable):
    """(status, landing, colour, dphi, magnification) per pixel with the sky filtered over
    each pixel's footprint (`fastpath._footprint`); 0 off the sphere. Status, landing and
    dphi are `render`'s arithmetic, in the same dtype."""
    obs = scene.observer
    sf = sigma_uniforms(table, obs, scene.camera, cfg, obs.radial)
    pyr = _footprint.pyramid_of(scene.sky.texture)
    X, Y = jnp.meshgrid(sf.co.x1, sf.co.y1)
    status, L, colour, mu, dphi = _footprint.footprint_program(
        sf, X, Y, pyr, scene.camera, _FOOTPRINT_LANDINGS[cfg.interp], cfg.probes
    )
    return _footprint_finish(status, L, colour, mu, dphi)


@jax.jit
def _footprint_finish(status, L, colour, mu, dphi):
    ok = status == Status.SPHERE
    landing = jnp.stack([jnp.where(ok, c, 0.0) for c in L], axis=-1)
    colour = jnp.where(ok[..., None], colour, 0.0).astype(jnp.float32)
    return status, landing, colour, jnp.where(ok, dphi, 0.0), jnp.where(ok, mu, 0.0)


def coordinate(scene: sc.Scene, cfg: FastConfig, table: SigmaTable):
    """The graded node coordinate x per pixel, in table intervals."""
    obs = scene.observer
    return _coordinate_program(sigma_uniforms(table, obs, scene.camera, cfg, obs.radial))


@ft.partial(jax.jit, static_argnames=("cfg",))
def _deflection_rays(observer, d, table: SigmaTable, cfg: FastConfig):
    k, e, _ = direction_momenta(observer, d)
    dt = jnp.dtype(cfg.dtype)
    sigma, omega, _ = _sigma_of([c.astype(dt) for c in k])
    st = sigma_status(sigma, e > 0, table, omega)
    dp = interpolate(table.dphi, sigma_coordinate(sigma, table, omega), cfg.interp)
    return st, jnp.where(st == Status.SPHERE, dp, 0.0)


def deflection(observer, d, r_sphere, cfg: FastConfig, table: SigmaTable):
    """(status, dphi) of unit rest-space directions d (n, 3): the momenta of those
    directions, then the table as for pixels."""
    return _deflection_rays(observer, d, table, cfg)


def make_table(r_obs, r_sphere, R, cfg: FastConfig) -> SigmaTable:
    return build_sigma_table(r_obs, r_sphere, R, table_size=cfg.table_size, grading=cfg.grading)
