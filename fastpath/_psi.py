"""The thesis's per-pixel pipeline (§5.1-§5.3) for its psi table (`_psi_table`), the program of
`PsiConfig` (`_families`) in its vector arithmetic.

Per pixel: rest-space direction of the moving observer (the shared camera model) -> aberration
into the canonic observer's rest space (5.2.1, with beta from psi = <O_can, O_moving>^2,
5.2.2-5.2.3; written as the boost of the direction, which is what the thesis's rotation to
the direction of motion, aberration and rotation back compute for radial and circular motion;
PsiConfig.standard_frame = "thesis" adds its alpha frame (5.3.6) for the rest, docs/physics.md §15)
-> angle psi to C_can -> table lookup -> landing point rotated by dphi in the plane of the ray
-> texture.
Orbiting observers: the tilt (5.3.7), `thesis_tilt`. The displayed frame takes the same
programs up to the landing point, then the real-time texture path (`_texture`).
G = c = 1; lengths in units of R."""

import functools as ft
import math

import jax
import jax.numpy as jnp

import scene as sc
from scene import Status

from . import _shift, _texture
from ._config import FastConfig, pixel_dtype
from ._psi_table import Table, build_table


def thesis_tilt(beta, obs):
    """The thesis's tilt (5.3.7) applied to the velocity relative to the canonic observer.

    The pipeline orients the plane of motion with gamma = zeta cos(phi), the small-zeta form of
    the exact sin(gamma) = sin(zeta) cos(phi) (zeta: inclination of the orbit plane, phi:
    azimuth from its ascending node). The net effect is the tangential velocity turned about the
    direction of centre by the difference; docs/physics.md §9.

    **Arguments:**

    - `beta`: (3,) the velocity relative to the canonic observer (right = phi-hat, up =
      theta-hat, forward), e.g. `relative_velocity`.
    - `obs`: the `scene.Observer` (its theta and phi).

    **Returns:**

    The tilted velocity, (3,) in the same components (unchanged where the motion is radial).
    """
    r_hat, th_hat, ph_hat = sc.unit_vectors(obs.theta, obs.phi)
    vt = beta[0] * ph_hat + beta[1] * th_hat
    n = jnp.cross(r_hat, vt)
    nn = jnp.sqrt(jnp.sum(n * n))
    n = n / jnp.where(nn > 0, nn, 1.0)
    zeta = jnp.arccos(jnp.clip(n[2], -1.0, 1.0))
    phi_node = jnp.arctan2(n[0], -n[1])  # ascending node along z-hat x n
    cphi = jnp.cos(obs.phi - phi_node)
    delta = zeta * cphi - jnp.arcsin(jnp.clip(jnp.sin(zeta) * cphi, -1.0, 1.0))
    delta = jnp.where(nn > 0, delta, 0.0)
    c, s = jnp.cos(delta), jnp.sin(delta)
    return jnp.stack([c * beta[0] - s * beta[1], s * beta[0] + c * beta[1], beta[2]])


def relative_velocity(r, u, R):
    """The velocity of an observer relative to the canonic observer at its radius.

    gamma = -<u, O_can> (the thesis's psi = gamma^2); undefined at r = R.

    **Arguments:**

    - `r`: the radius, a scalar.
    - `u`: (4,) the observer's 4-velocity in (v, r, th, ph) components.
    - `R`: the horizon radius, a scalar.

    **Returns:**

    beta, (3,): right, up, forward components of the canonic observer's standard basis.
    """
    hr = sc.h(r, R)
    O, N = sc.canonic_vectors(hr)
    gamma = -sc.ef_inner(u, O, hr)
    return jnp.stack([u[3], u[2], -sc.ef_inner(u, N, hr)]) / gamma


def aberrate(d, beta):
    """The thesis's aberration (5.2.1): a moving observer's viewing direction to the canonic one's.

    With n = -d the propagation direction: n_can = (n + ((gamma - 1) n.b_hat + gamma |beta|)
    b_hat) / (gamma (1 + beta.n)).

    **Arguments:**

    - `d`: (..., 3) viewing directions of an observer moving with velocity beta relative to the
      canonic one (right, up, forward).
    - `beta`: (3,) that velocity (`relative_velocity`).

    **Returns:**

    (..., 3) the canonic observer's unit viewing directions of the same photons.
    """
    return jnp.stack(aberrate_components([d[..., k] for k in range(3)], beta), axis=-1)


def aberrate_components(d, beta):
    """`aberrate` on directions given as 3 arrays (the per-pixel form, see
    `scene.pixel_direction_components`); returns 3 arrays."""
    return aberrate_doppler(d, beta)[0]


def aberrate_doppler(d, beta):
    """`aberrate_components` and its denominator gamma (1 + beta . n) = gamma (1 - beta . d),
    the inverse of the Doppler factor nu_moving / nu_canonic of the photon (docs/physics.md
    §16)."""
    b2 = jnp.sum(beta * beta)
    bm = jnp.sqrt(b2)
    gamma = 1.0 / jnp.sqrt(1.0 - b2)
    b_hat = jnp.where(bm > 0, beta / jnp.where(bm > 0, bm, 1.0), jnp.zeros_like(beta))
    n = [-c for c in d]
    nb = n[0] * b_hat[0] + n[1] * b_hat[1] + n[2] * b_hat[2]
    nbeta = n[0] * beta[0] + n[1] * beta[1] + n[2] * beta[2]
    f = (gamma - 1.0) * nb + gamma * bm
    den = gamma * (1.0 + nbeta)
    n_can = [(n[k] + f * b_hat[k]) / den for k in range(3)]
    inv = 1.0 / jnp.sqrt(n_can[0] * n_can[0] + n_can[1] * n_can[1] + n_can[2] * n_can[2])
    return [-c * inv for c in n_can], den


def lookup(table: Table, psi, cfg: FastConfig | None = None):
    """Status and dphi at angles psi from the thesis's table.

    dphi is interpolated linearly between the two neighbouring samples where both reach the
    sphere; otherwise the nearest sample's status (the thesis's ring "vibration" comes from
    this switch, §4). With cfg, the read follows its storage, filtering and addressing
    (`texture_read`); the defaults are this ideal read, bit for bit.

    **Arguments:**

    - `table`: the psi `Table` (N samples).
    - `psi`: angles to the direction of centre (rad), any shape, in the pipeline's dtype.
    - `cfg`: the `PsiConfig` whose read to model; None (default): the ideal read.

    **Returns:**

    A tuple `(status, dphi)` of the shape of `psi`: `status` int32 `scene.Status` codes, `dphi`
    in psi's dtype (0 off the sphere).
    """
    if cfg is not None and (cfg.storage, cfg.filtering, cfg.addressing) != (
        "pipeline",
        "exact",
        "samples",
    ):
        return texture_read(table, psi, cfg)
    N = table.psi.shape[0]
    dpsi = math.pi / (N - 1)
    x = jnp.clip(psi / dpsi, 0.0, N - 1.0)
    i = jnp.clip(jnp.floor(x).astype(jnp.int32), 0, N - 2)
    return _blend(table.status, table.dphi, i, (x - i).astype(psi.dtype), psi.dtype)


def _blend(status_, texel, i, t, dt):
    """Between samples i and i + 1 at weight t: dphi blended in dt where both reach the
    sphere, else the nearer sample's status and value (the thesis's rule, §4)."""
    s0, s1 = status_[i], status_[i + 1]
    d0, d1 = texel[i].astype(dt), texel[i + 1].astype(dt)
    both = (s0 == Status.SPHERE) & (s1 == Status.SPHERE)
    near0 = t < 0.5
    status = jnp.where(both, Status.SPHERE, jnp.where(near0, s0, s1)).astype(jnp.int32)
    dphi = jnp.where(both, d0 + t * (d1 - d0), jnp.where(near0, d0, d1))
    return status, jnp.where(status == Status.SPHERE, dphi, 0.0)


_STORAGE = {"r32f": jnp.float32, "r16f": jnp.float16}  # PsiConfig.storage -> texel type


def texture_read(table: Table, psi, cfg: FastConfig):
    """The table read as a GPU reads a 1-D texture of N texels.

    Thesis §5.1: "interpolating a one dimensional function (using a texture)"; docs/physics.md
    §15:

    - addressing "texel-centres": the shader's texture(table, psi/pi) puts the coordinate
      x = N psi/pi - 1/2 in texels (texel i's centre at (i + 1/2)/N), clamped to the edge
      texels; "samples": x = psi (N-1)/pi, sample i at its own angle;
    - filtering "8bit": the weight t = x - floor(x) truncated to 8 fractional bits, as
      fixed-function samplers do (the sky's sampler in `_texture` likewise);
    - storage "r16f"/"r32f": dphi held as a 16- or 32-bit float texel, uploaded as float32 (a
      GL_FLOAT array) and rounded once more to half for r16f, as a driver stores it; the
      blend is done in the pipeline's dtype. (The upload step is explicit: XLA CPU converts
      float64 to float16 directly on some CPUs and through float32 on others, which differ by
      one half ulp in ~1 value in 15,000.)

    How the program stored the fates is not in the thesis: the port's rule is kept (both
    neighbours SPHERE: blend; else the nearer texel's status), on the texture's texel pair.

    **Arguments:**

    - `table`: the psi `Table` (N samples).
    - `psi`: angles (rad), any shape, in the pipeline's dtype.
    - `cfg`: the `PsiConfig` (its `storage`, `filtering` and `addressing`).

    **Returns:**

    A tuple `(status, dphi)` of the shape of `psi`: `status` int32 `scene.Status` codes, `dphi`
    in psi's dtype (0 off the sphere).
    """
    N = table.psi.shape[0]
    dt = psi.dtype
    if cfg.addressing == "texel-centres":
        x = psi * (N / math.pi) - 0.5
    else:
        x = psi * ((N - 1) / math.pi)
    x = jnp.clip(x, 0.0, N - 1.0)
    i = jnp.clip(jnp.floor(x).astype(jnp.int32), 0, N - 2)
    t = x - i.astype(x.dtype)
    if cfg.filtering == "8bit":
        t = jnp.floor(t * 256.0) / 256.0
    if cfg.storage == "pipeline":
        texel = table.dphi
    else:  # the float32 upload, then the texture's own format
        texel = table.dphi.astype(jnp.float32).astype(_STORAGE[cfg.storage])
    return _blend(table.status, texel, i, t.astype(dt), dt)


def refusal(observer, cfg: FastConfig):
    """The thesis's pipeline goes through the canonic observer, undefined at r = R."""
    if float(observer.r) == float(observer.R):
        return (
            f"the thesis's pipeline goes through the canonic observer, undefined "
            f"at r = R = {float(observer.R)}; move the observer to R(1 +- 1e-6)."
        )
    return None


def exact_tilt(beta, obs):
    """The exact sin(gamma) = sin(zeta) cos(phi): the boost of the direction already orients
    the plane of motion exactly, so beta is used as it is."""
    return beta


TILT_RULES = {"thesis": thesis_tilt, "exact": exact_tilt}  # PsiConfig.tilt -> rule


def mat_components(M, v):
    """M (3, 3) applied to a vector given as 3 arrays (the per-pixel form); 3 arrays."""
    return [M[j, 0] * v[0] + M[j, 1] * v[1] + M[j, 2] * v[2] for j in range(3)]


def frame_angles(beta):
    """The angles alpha_hat and alpha of the thesis's frame of a moving observer.

    alpha_hat: the angle between the direction of centre and the direction of motion in the
    canonic observer's rest space (5.3.4-5.3.5); alpha: the thesis's angle between the moving
    observer's own radial unit vector C_moving and D_moving (5.3.6). With w = beta.C_can and s
    the tangential speed (docs/physics.md §15): cos alpha_hat = w/|beta|, cos alpha =
    cos alpha_hat / sqrt(1 + gamma^2 s^2).

    **Arguments:**

    - `beta`: (3,) the velocity relative to the canonic observer (right, up, forward).

    **Returns:**

    A tuple `(alpha_hat, alpha)` of scalars () (rad).
    """
    b2 = jnp.sum(beta * beta)
    bm = jnp.sqrt(b2)
    safe = jnp.where(bm > 0, bm, 1.0)
    s2 = beta[0] * beta[0] + beta[1] * beta[1]
    ca_hat = jnp.clip(beta[2] / safe, -1.0, 1.0)
    ca = ca_hat / jnp.sqrt(1.0 + s2 / (1.0 - b2))
    return jnp.arccos(ca_hat), jnp.arccos(ca)


def thesis_basis(beta):
    """The rotation from the thesis's standard frame of a moving observer to the boosted one.

    The thesis's frame has forward = C_moving, its own radial unit vector, at the angle alpha of
    (5.3.6) from the direction of motion; the boosted canonic frame has forward at alpha_hat
    (`frame_angles`); both as (right, up, forward). The rotation is a turn by alpha_hat - alpha
    about the normal of the plane of motion: the identity for radial and circular motion (and
    for beta = 0), where alpha = alpha_hat.

    **Arguments:**

    - `beta`: (3,) the velocity relative to the canonic observer (right, up, forward).

    **Returns:**

    The (3, 3) rotation matrix M: components in the boosted canonic frame = M @ components in
    the thesis's frame.
    """
    a_hat, a = frame_angles(beta)
    n = jnp.stack([-beta[1], beta[0], jnp.zeros_like(beta[0])])  # forward x beta
    nn = jnp.sqrt(jnp.sum(n * n))
    n = jnp.where(nn > 0, n / jnp.where(nn > 0, nn, 1.0), jnp.array([1.0, 0.0, 0.0]))
    th = jnp.where(nn > 0, a_hat - a, 0.0)
    K = jnp.array([[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]])
    return jnp.eye(3) + jnp.sin(th) * K + (1.0 - jnp.cos(th)) * (K @ K)


def _canonic_directions(obs, camera, cfg: FastConfig, doppler=False):
    """Per pixel, the canonic observer's viewing direction (right, up, forward = C_can) of the
    photon the moving observer sees: the thesis's aberration (5.2.1) and tilt (5.3.7); three
    (height, width) arrays (and with doppler, the aberration's denominator)."""
    beta = TILT_RULES[cfg.tilt](relative_velocity(obs.r, obs.u, obs.R), obs)
    dt = jnp.dtype(cfg.dtype)
    dirs = sc.pixel_direction_components(camera, pixel_dtype(dt))
    if cfg.standard_frame == "thesis":
        dirs = mat_components(thesis_basis(beta), dirs)
    d, den = aberrate_doppler([c.astype(dt) for c in dirs], beta.astype(dt))
    return (d, den) if doppler else d


@ft.partial(jax.jit, static_argnames=("cfg",))
def _ratio_program(obs, camera, r_sphere, cfg: FastConfig):
    d, den = _canonic_directions(obs, camera, cfg, doppler=True)
    ce = _shift.canonic_energies(obs, r_sphere, d[0].dtype)
    return _shift.canonic_ratio(ce, den, d[2])


def ratio(scene: sc.Scene, cfg: FastConfig, table):
    """g per pixel (`FastConfig.ratio`): the Doppler factor of the pipeline's own aberration
    times the canonic observer's ratio (`_shift`)."""
    return _ratio_program(scene.observer, scene.camera, scene.r_sphere, cfg)


@ft.partial(jax.jit, static_argnames=("cfg",))
def canonic_directions(obs, camera, cfg: FastConfig):
    """Per pixel the canonic observer's viewing direction (right, up, forward) as the pipeline
    uses it: the angle psi = arccos(d_z) that reads the table, in dtype (arccos near +-1 has
    the same sqrt(eps/2) loss as the polar form's arcsin, around the direction of centre and
    its opposite), about the ray's transverse direction; (height, width, 3), float64."""
    d = _canonic_directions(obs, camera, cfg)
    psi = jnp.arccos(jnp.clip(d[2], -1.0, 1.0)).astype(jnp.float64)
    tx, ty = d[0].astype(jnp.float64), d[1].astype(jnp.float64)
    tn = jnp.sqrt(tx * tx + ty * ty)
    safe = jnp.where(tn > 0, tn, 1.0)
    tx, ty = jnp.where(tn > 0, tx / safe, 1.0), jnp.where(tn > 0, ty / safe, 0.0)
    return jnp.stack([jnp.sin(psi) * tx, jnp.sin(psi) * ty, jnp.cos(psi)], -1)


@ft.partial(jax.jit, static_argnames=("cfg",))
def _coordinate_program(table: Table, obs, camera, cfg: FastConfig):
    d = _canonic_directions(obs, camera, cfg)
    psi = jnp.arccos(jnp.clip(d[2], -1.0, 1.0))
    return psi.astype(jnp.float64 if jax.config.jax_enable_x64 else jnp.float32) * (
        (table.psi.shape[0] - 1) / math.pi
    )


@ft.partial(jax.jit, static_argnames=("cfg",))
def _rays(table, obs, camera, cfg: FastConfig):
    """Per pixel before the landing point: directions, aberration, psi, lookup (status,
    dphi), the unit transverse direction t of the ray's plane (3 arrays), and r_hat."""
    d = _canonic_directions(obs, camera, cfg)
    dt = d[0].dtype
    _, th_hat, ph_hat = sc.unit_vectors(obs.theta, obs.phi)
    basis = jnp.stack([ph_hat, th_hat]).astype(dt)
    r_hat = (obs.position() / obs.r).astype(dt)
    psi = jnp.arccos(jnp.clip(d[2], -1.0, 1.0))
    status, dphi = lookup(table, psi, cfg)
    # Plane of the ray: its transverse direction in global coordinates (right = phi-hat,
    # up = theta-hat of the canonic basis).
    t = [d[0] * basis[0, j] + d[1] * basis[1, j] for j in range(3)]
    tn = jnp.sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2])
    safe = jnp.where(tn > 0, tn, 1.0)
    t = [jnp.where(tn > 0, t[j] / safe, basis[0, j]) for j in range(3)]
    return status, dphi, t, r_hat


@jax.jit
def _cos_sin(dphi):
    """cos and sin of dphi in a program of their own: in one with the landing components,
    XLA CPU (no multi-output fusion; an optimization_barrier does not survive its pipeline)
    evaluates both again in each component's loop (docs/performance.md)."""
    return jnp.cos(dphi), jnp.sin(dphi)


def _landing(status, cd, sd, t, r_hat):
    """cos(dphi) r_hat + sin(dphi) t (3 arrays), 0 off the sphere."""
    ok = status == Status.SPHERE
    return [jnp.where(ok, cd * r_hat[j] + sd * t[j], 0.0) for j in range(3)]


_landing_program = jax.jit(_landing)


def _shade_geometry(table, obs, camera, cfg: FastConfig):
    """Per pixel after the table: directions, aberration, lookup, landing points (status,
    3 landing components, dphi), in three programs (`_rays`, `_cos_sin`, the landing)."""
    status, dphi, t, r_hat = _rays(table, obs, camera, cfg)
    cd, sd = _cos_sin(dphi)
    return status, _landing_program(status, cd, sd, t, r_hat), dphi


@jax.jit
def _shade_colour(texture, status, landing):
    """The landing components stacked and the shared sky sampled there (black off the
    sphere)."""
    landing = jnp.stack(landing, axis=-1)
    colour = sc.sample(texture, landing.astype(jnp.float32))
    ok = (status == Status.SPHERE)[..., None]
    return landing, jnp.where(ok, colour, 0.0).astype(jnp.float32)


def _shade(table, obs, camera, texture, cfg: FastConfig):
    """Everything per frame after the table, in four compiled programs: pixel directions,
    aberration, lookup (`_rays`); cos and sin of dphi; landing points; then the texture
    (`_shade_colour`). In one program XLA CPU evaluated each landing component's whole chain
    (arccos, lookup, cos, sin) again for the (..., 3) array the texture reads
    (docs/performance.md)."""
    status, landing, dphi = _shade_geometry(table, obs, camera, cfg)
    landing, colour = _shade_colour(texture, status, landing)
    return status, landing, colour, dphi


def _angles_rows(status, cd, sd, t, r_hat):
    """The landing point (`render`'s `_landing`, from its `_rays` and `_cos_sin`) to
    longitude, latitude and the sign marker the texel words read (0 on the sphere, -1 off
    it)."""
    lon, lat = _texture.lon_lat(_landing(status, cd, sd, t, r_hat))
    return lon, lat, jnp.where(status == Status.SPHERE, 0.0, -1.0).astype(jnp.float32)


_angles_program = jax.jit(_angles_rows)


def texel_words(scene: sc.Scene, cfg: FastConfig, table, tex: _texture.PackedTexture):
    """Per pixel the texel index and weights word of the displayed frame: `render`'s own
    programs for directions, aberration, tilt, psi, table lookup, cos and sin of dphi
    (`_rays`, `_cos_sin`; so the statuses are `render`'s, bit for bit), its landing point
    arithmetic (`_landing`) in the angles program, then the texel words of `_texture`. One
    device: `_rays` is not split over rows."""
    status, dphi, t, r_hat = _rays(table, scene.observer, scene.camera, cfg)
    cd, sd = _cos_sin(dphi)
    lon, lat, on = _angles_program(status, cd, sd, t, r_hat)
    return _texture.texel_program(lon, lat, on, tex.height, tex.width, None)


def display(scene: sc.Scene, cfg: FastConfig, table, tex: _texture.PackedTexture):
    """The displayed frame: `texel_words`, then the gathers and integer blend of `_texture`
    instead of `scene.sample` (whose two XLA arctan2 are far dearer, docs/performance.md)."""
    k, w = texel_words(scene, cfg, table, tex)
    return _texture.texels_to_pixels(tex.texels, k, w, tex, None)


def render(scene: sc.Scene, cfg: FastConfig, table: Table):
    """(status, landing, colour, dphi) per pixel (`_shade`)."""
    return _shade(table, scene.observer, scene.camera, scene.sky.texture, cfg)


def coordinate(scene: sc.Scene, cfg: FastConfig, table: Table):
    """psi / dpsi per pixel, in table intervals."""
    return _coordinate_program(table, scene.observer, scene.camera, cfg)


def deflection(observer, d, r_sphere, cfg: FastConfig, table: Table):
    """(status, dphi) of unit rest-space directions d (n, 3): aberration and lookup."""
    dt = jnp.dtype(cfg.dtype)
    beta = relative_velocity(observer.r, observer.u, observer.R)
    if cfg.standard_frame == "thesis":
        d = d @ thesis_basis(beta).T.astype(d.dtype)
    d = aberrate(d.astype(dt), beta.astype(dt))
    return lookup(table, jnp.arccos(jnp.clip(d[..., 2], -1.0, 1.0)), cfg)


def make_table(r_obs, r_sphere, R, cfg: FastConfig) -> Table:
    return build_table(r_obs, r_sphere, R, cfg)
