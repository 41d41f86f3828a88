"""Pinhole camera in the observer's rest space (thesis §5.1). One implementation, used by both
renderers.

Pixel (i, j), i the column from the left and j the row from the top, has normalised device
coordinates x = 2 (i + 1/2)/W - 1, y = 1 - 2 (j + 1/2)/H; x is scaled by the aspect W/H and
both by tan(fov/2), fov being the vertical field of view. The ray (x, y, 1) in (right, up,
forward) camera coordinates is rotated by roll (about forward), pitch (about right) and yaw
(about up), in that order, into the observer's standard basis (right, up, forward).
The thesis's polar form (atan2(y, x), arctan |(x, y)|) is the same direction.
"""

import math

import equinox as eqx
import jax.numpy as jnp

from ._errors import SceneError


class Camera(eqx.Module):
    """A pinhole camera in the observer's rest space (thesis §5.1; module docstring).

    Image size is static (it sizes arrays); angles are traced. Angles in degrees.

    yaw > 0 turns the view toward the right, pitch > 0 up, roll > 0 turns the camera's right
    axis toward its up axis (the image content turns clockwise).

    **Fields:**

    - `width`: the image width in pixels, a static int >= 1.
    - `height`: the image height in pixels, a static int >= 1.
    - `fov_deg`: the vertical field of view, in (0, 180) degrees (default 60).
    - `yaw_deg`: the turn about the up axis, finite (default 0).
    - `pitch_deg`: the turn about the right axis, finite (default 0).
    - `roll_deg`: the turn about the forward axis, finite (default 0).

    The angles are scalar arrays (converted with `jnp.asarray`).

    **Raises:**

    `SceneError` (a ValueError) naming every broken rule: width and height integers >= 1,
    fov_deg in (0, 180), the three angles finite.
    """

    width: int = eqx.field(static=True)
    height: int = eqx.field(static=True)
    fov_deg: jnp.ndarray = eqx.field(converter=jnp.asarray, default=60.0)
    yaw_deg: jnp.ndarray = eqx.field(converter=jnp.asarray, default=0.0)
    pitch_deg: jnp.ndarray = eqx.field(converter=jnp.asarray, default=0.0)
    roll_deg: jnp.ndarray = eqx.field(converter=jnp.asarray, default=0.0)

    def __check_init__(self):
        problems = []
        for name in ("width", "height"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                problems.append(f"camera.{name} must be an integer >= 1, got {v!r}.")
        fov = float(self.fov_deg)
        if not (math.isfinite(fov) and 0.0 < fov < 180.0):
            problems.append(
                f"camera.fov_deg must lie in (0, 180) degrees (a pinhole camera "
                f"cannot see a half-space), got fov_deg={fov!r}."
            )
        for name in ("yaw_deg", "pitch_deg", "roll_deg"):
            v = float(getattr(self, name))
            if not math.isfinite(v):
                problems.append(f"camera.{name} must be finite, got {v!r}.")
        if problems:
            raise SceneError(problems)


def rotation(camera: Camera):
    """Matrix taking camera (right, up, forward) components to standard-basis components.

    Public as `scene.camera_rotation`. It is yaw @ pitch @ roll; its columns are the images of
    the right, up and forward axes.

    **Arguments:**

    - `camera`: the `Camera` (its yaw_deg, pitch_deg and roll_deg).

    **Returns:**

    A (3, 3) array in the angles' dtype.
    """
    y, p, r = (jnp.deg2rad(a) for a in (camera.yaw_deg, camera.pitch_deg, camera.roll_deg))
    cy, sy, cp, sp, cr, sr = jnp.cos(y), jnp.sin(y), jnp.cos(p), jnp.sin(p), jnp.cos(r), jnp.sin(r)
    o, z = jnp.ones_like(cy), jnp.zeros_like(cy)
    # Columns are the images of the right, up, forward axes.
    yaw = jnp.array([[cy, z, sy], [z, o, z], [-sy, z, cy]])
    pitch = jnp.array([[o, z, z], [z, cp, sp], [z, -sp, cp]])
    roll = jnp.array([[cr, -sr, z], [sr, cr, z], [z, z, o]])
    return yaw @ pitch @ roll


def ndc(camera: Camera, dtype=None):
    """Normalised device coordinates of the pixel centres, scaled by aspect and tan(fov/2).

    The grids of `ndc_axes` (module docstring: x = 2 (i + 1/2)/W - 1, y = 1 - 2 (j + 1/2)/H).

    **Arguments:**

    - `camera`: the `Camera`.
    - `dtype`: the dtype of the result (default None: `camera.fov_deg`'s).

    **Returns:**

    `(x, y)`: two (height, width) arrays in `dtype`.
    """
    return jnp.meshgrid(*ndc_axes(camera, dtype))


def ndc_axes(camera: Camera, dtype=None):
    """The separable form of `ndc`: same values, as one axis each.

    So that a per-pixel program can broadcast them instead of materialising two full grids.

    **Arguments:**

    - `camera`: the `Camera`.
    - `dtype`: the dtype of the result (default None: `camera.fov_deg`'s).

    **Returns:**

    `(x, y)`: x of shape (width,) and y of shape (height,), in `dtype`.
    """
    dtype = dtype or camera.fov_deg.dtype
    W, H = camera.width, camera.height
    x = (2.0 * (jnp.arange(W, dtype=dtype) + 0.5) / W - 1.0) * (W / H)
    y = 1.0 - 2.0 * (jnp.arange(H, dtype=dtype) + 0.5) / H
    t = jnp.tan(jnp.deg2rad(camera.fov_deg.astype(dtype)) / 2)
    return x * t, y * t


def ndc_at(camera: Camera, px, py):
    """Scaled normalised device coordinates (x, y) at continuous pixel coordinates.

    x = (2 px/W - 1)(W/H) tan(fov/2), y = (1 - 2 py/H) tan(fov/2). Pixel (i, j)'s centre is
    (i + 1/2, j + 1/2), so `ndc` is this at the centres. For sub-pixel samples (the reference's
    pixel integral, supersampling) and for derivatives by pixel (d x/d px = 2 tan(fov/2)/H =
    -d y/d py: `ndc_per_pixel`).

    **Arguments:**

    - `camera`: the `Camera`.
    - `px`: the distance from the image's left edge, in pixels; float array of any shape.
    - `py`: the distance from the image's top edge, in pixels; float array broadcasting with
      `px`.

    **Returns:**

    `(x, y)`: two arrays of the broadcast shape, in `jnp.result_type(px, py)`.
    """
    W, H = camera.width, camera.height
    dt = jnp.result_type(px, py)
    t = jnp.tan(jnp.deg2rad(camera.fov_deg.astype(dt)) / 2)
    return (2.0 * px / W - 1.0) * (W / H) * t, (1.0 - 2.0 * py / H) * t


def ndc_per_pixel(camera: Camera, dtype=None):
    """d x/d px (= -d y/d py) of `ndc_at`: 2 tan(fov/2)/H, the NDC width of one pixel.

    **Arguments:**

    - `camera`: the `Camera`.
    - `dtype`: the dtype of the result (default None: `camera.fov_deg`'s).

    **Returns:**

    A scalar array, shape (), in `dtype`.
    """
    dtype = dtype or camera.fov_deg.dtype
    return 2.0 * jnp.tan(jnp.deg2rad(camera.fov_deg.astype(dtype)) / 2) / camera.height


def view_rate(camera: Camera, X, Y):
    """The viewing directions' solid angle per unit pixel area at NDC (X, Y).

    Signed as (d_px x d_py) . d: a pinhole at NDC (x, y) sweeps s^2 / (1 + x^2 + y^2)^(3/2)
    (s = `ndc_per_pixel`), positive because the camera's (right, up, forward) is a
    left-handed triad (right x up = -forward, the graphics convention) and py runs down, so
    that an unlensed view has magnification > 0 (docs/physics.md §17).

    **Arguments:**

    - `camera`: the `Camera`.
    - `X`, `Y`: scaled NDC (`ndc`, `ndc_at`), float arrays that broadcast.

    **Returns:**

    An array of the broadcast shape, in their dtype.
    """
    s = ndc_per_pixel(camera, X.dtype).astype(X.dtype)
    return (s * s) / (1.0 + X * X + Y * Y) ** 1.5


def directions_at(camera: Camera, px, py):
    """Unit rest-space viewing directions at continuous pixel coordinates (`ndc_at`).

    At the pixel centres the same rays as `pixel_direction_components`.

    **Arguments:**

    - `camera`: the `Camera`.
    - `px`, `py`: continuous pixel coordinates from the left and top edges, as `ndc_at`;
      float arrays that broadcast.

    **Returns:**

    A list of three arrays shaped like px and py (their broadcast shape), in their dtype: the
    right, up and forward components of the observer's standard basis.
    """
    X, Y = ndc_at(camera, px, py)
    return _rotated(camera, X, Y)


def _rotated(camera: Camera, X, Y):
    inv = 1.0 / jnp.sqrt(X * X + Y * Y + 1.0)
    c = [X * inv, Y * inv, inv]
    rot = rotation(camera).astype(c[0].dtype)
    return [c[0] * rot[j, 0] + c[1] * rot[j, 1] + c[2] * rot[j, 2] for j in range(3)]


def pixel_directions(camera: Camera, dtype=None):
    """Unit rest-space viewing directions of the pixel centres.

    As (right, up, forward) components of the observer's standard basis.

    **Arguments:**

    - `camera`: the `Camera`.
    - `dtype`: the dtype of the result (default None: `camera.fov_deg`'s).

    **Returns:**

    A (height, width, 3) array in `dtype`.
    """
    return jnp.stack(pixel_direction_components(camera, dtype), axis=-1)


def pixel_direction_components(camera: Camera, dtype=None):
    """`pixel_directions` as three (height, width) arrays (right, up, forward components).

    Per-pixel programs should carry vectors this way: on XLA CPU a trailing axis of 3 defeats
    vectorisation, small-axis reductions (norms, dot products) and (pixels x 3) @ (3 x 3)
    products go to YNNPACK fusions, and building the (..., 3) array evaluates each
    component's whole chain separately (measured: docs/performance.md, "Why the per-pixel
    programs are shaped as they are").

    **Arguments:**

    - `camera`: the `Camera`.
    - `dtype`: the dtype of the result (default None: `camera.fov_deg`'s).

    **Returns:**

    A list of three (height, width) arrays in `dtype`: the right, up and forward components.
    """
    X, Y = ndc(camera, dtype)
    return _rotated(camera, X, Y)
