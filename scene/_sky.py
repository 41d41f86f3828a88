"""The static sky sphere (thesis §1.1, §5.1): radius r_sphere centred on the hole (inf: the
asymptotic direction), painted with an equirectangular texture.

Texture layout: (height, width, 3) linear RGB float32; column 0 starts at longitude -pi and
columns advance eastward; row 0 is latitude +pi/2 (north). Texel centres sit at
((i + 1/2)/W * 2pi - pi, pi/2 - (j + 1/2)/H * pi). Sampling is bilinear, periodic in
longitude and clamped in latitude.
"""

import math
import os

import equinox as eqx
import jax.numpy as jnp
import numpy as np

import diskio

from ._shift import SHIFTS, SPECTRA


class Sky(eqx.Module):
    """The static sky sphere: radius, equirectangular texture (linear sRGB), and how its light is
    seen.

    shift "none" (the texture as it is, the thesis) or "doppler" (each pixel's frequency ratio
    g applied to the texel's spectrum, `scene._shift`, docs/physics.md §16) with the spectral
    model `spectrum` (static: a scene without the shift does no spectral work).

    **Fields:**

    - `r_sphere`: the sphere's radius, > 0 or inf (the asymptotic direction); scalar array.
    - `texture`: the (height, width, 3) texture (layout: module docstring), height and
      width >= 2.
    - `shift`: "none" (default) or "doppler" (`SHIFTS`); static.
    - `spectrum`: the spectral model, "mallett2019" (default; `SPECTRA`); static.

    **Raises:**

    ValueError naming the rule when a field breaks one above.
    """

    r_sphere: jnp.ndarray = eqx.field(converter=jnp.asarray)
    texture: jnp.ndarray = eqx.field(converter=jnp.asarray)
    shift: str = eqx.field(static=True, default="none")
    spectrum: str = eqx.field(static=True, default="mallett2019")

    def __check_init__(self):
        if self.shift not in SHIFTS:
            raise ValueError(f"sky.shift must be one of {SHIFTS}, got {self.shift!r}.")
        if self.spectrum not in SPECTRA:
            raise ValueError(f"sky.spectrum must be one of {SPECTRA}, got {self.spectrum!r}.")
        r = float(self.r_sphere)
        if math.isnan(r) or not r > 0:
            raise ValueError(f"sky.r_sphere must be > 0 or inf, got r_sphere={r!r}.")
        t = self.texture
        if t.ndim != 3 or t.shape[2] != 3 or t.shape[0] < 2 or t.shape[1] < 2:
            raise ValueError(
                f"sky texture must have shape (height >= 2, width >= 2, 3), got {tuple(t.shape)}."
            )


def procedural_texture(width: int = 2048, height: int = 1024, seed: int = 7) -> np.ndarray:
    """Deterministic default sky.

    A colour per octant (signs of x, y, z), a 15-degree latitude/longitude grid, the equator
    and prime meridian brighter, and a star field (width height / 400 stars from `seed`).

    **Arguments:**

    - `width`: texels in longitude (default 2048).
    - `height`: texels in latitude (default 1024).
    - `seed`: the star field's seed (default 7).

    **Returns:**

    A (height, width, 3) float32 NumPy array, linear RGB.
    """
    lon = (np.arange(width) + 0.5) / width * 2 * np.pi - np.pi
    lat = np.pi / 2 - (np.arange(height) + 0.5) / height * np.pi
    LON, LAT = np.meshgrid(lon, lat)
    x, y, z = np.cos(LAT) * np.cos(LON), np.cos(LAT) * np.sin(LON), np.sin(LAT)
    octant = (x > 0).astype(int) * 4 + (y > 0).astype(int) * 2 + (z > 0).astype(int)
    palette = np.array(
        [
            [0.05, 0.05, 0.25],
            [0.25, 0.05, 0.05],
            [0.05, 0.20, 0.05],
            [0.20, 0.20, 0.02],
            [0.18, 0.02, 0.20],
            [0.02, 0.18, 0.20],
            [0.22, 0.10, 0.02],
            [0.10, 0.10, 0.10],
        ],
        dtype=np.float64,
    )
    img = palette[octant]
    step = np.deg2rad(15.0)
    lw = 1.5 * np.pi / height  # line half-width: 1.5 texels of latitude
    d_lat = np.abs((LAT + step / 2) % step - step / 2)
    d_lon = np.abs((LON + step / 2) % step - step / 2) * np.maximum(np.cos(LAT), 1e-3)
    grid = (d_lat < lw) | (d_lon < lw)
    img = np.where(grid[..., None], 0.6, img)
    major = (np.abs(LAT) < 2 * lw) | (
        (np.abs(LON) < 2 * lw / np.maximum(np.cos(LAT), 1e-3)) & (np.abs(LAT) < np.pi / 2 - 0.05)
    )
    img = np.where(major[..., None], np.array([1.0, 0.9, 0.3]), img)
    rng = np.random.default_rng(seed)
    n_stars = width * height // 400
    # Uniform on the sphere: latitude from arcsin of a uniform variate.
    s_lat = np.arcsin(rng.uniform(-1, 1, n_stars))
    s_lon = rng.uniform(-np.pi, np.pi, n_stars)
    s_b = rng.uniform(0.5, 4.0, n_stars) ** 2
    col = ((s_lon + np.pi) / (2 * np.pi) * width).astype(int) % width
    row = np.clip(((np.pi / 2 - s_lat) / np.pi * height).astype(int), 0, height - 1)
    img[row, col] = np.maximum(img[row, col], s_b[:, None] * np.array([1.0, 0.95, 0.9]))
    return img.astype(np.float32)


def load_texture(path: str) -> np.ndarray:
    """Read an equirectangular texture (`diskio.read_image`, OpenImageIO) as linear float RGB.

    8-bit and 16-bit integer files (PNG, JPEG, TIFF) are taken as sRGB-encoded and decoded to
    linear with colour-science; float files (EXR, HDR) are taken as linear. One or two
    channels are repeated from the first as grey; beyond three, the first three are kept.

    **Arguments:**

    - `path`: the image file.

    **Returns:**

    A (h, w, 3) float32 NumPy array.

    **Raises:**

    ValueError when the file does not exist or cannot be read, is smaller than 2x2 texels, or
    holds NaN or Inf texels.
    """
    if not os.path.isfile(path):
        raise ValueError(f"sky.texture: no such file {path!r}.")
    try:
        arr, _, fmt = diskio.read_image(path)
    except ValueError as e:
        raise ValueError(f"sky.texture: {e}") from None
    if arr.shape[2] == 1 or arr.shape[2] == 2:
        arr = np.repeat(arr[..., :1], 3, axis=-1)
    elif arr.shape[2] >= 3:
        arr = arr[..., :3]
    if arr.shape[0] < 2 or arr.shape[1] < 2:
        raise ValueError(
            f"sky.texture {path!r} is {arr.shape[1]}x{arr.shape[0]}; it needs at least 2x2 texels."
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"sky.texture {path!r} holds NaN or Inf texels.")
    if fmt in diskio.INTEGER_FORMATS:
        arr = diskio.srgb_decode(arr).astype(np.float32)
    return arr


def direction_to_uv(direction):
    """Unit direction -> (longitude, latitude) in radians.

    **Arguments:**

    - `direction`: unit vectors, (..., 3).

    **Returns:**

    `(lon, lat)`: two arrays (...), lon = atan2(y, x) in [-pi, pi] and lat in [-pi/2, pi/2].
    """
    x, y, z = direction[..., 0], direction[..., 1], direction[..., 2]
    lon = jnp.arctan2(y, x)
    lat = jnp.arctan2(z, jnp.hypot(x, y))
    return lon, lat


def sample(texture, direction):
    """Bilinear texture lookup at unit directions -> linear RGB.

    Periodic in longitude and clamped in latitude (module docstring).

    **Arguments:**

    - `texture`: the (H, W, 3) equirectangular texture.
    - `direction`: unit vectors, (..., 3).

    **Returns:**

    A (..., 3) array in the texture's dtype.
    """
    H, W = texture.shape[0], texture.shape[1]
    lon, lat = direction_to_uv(direction)
    fx = (lon + jnp.pi) / (2 * jnp.pi) * W - 0.5
    fy = (jnp.pi / 2 - lat) / jnp.pi * H - 0.5
    x0 = jnp.floor(fx)
    y0 = jnp.floor(fy)
    tx = (fx - x0)[..., None].astype(texture.dtype)
    ty = (fy - y0)[..., None].astype(texture.dtype)
    x0i = x0.astype(jnp.int32) % W
    x1i = (x0i + 1) % W
    y0i = jnp.clip(y0.astype(jnp.int32), 0, H - 1)
    y1i = jnp.clip(y0.astype(jnp.int32) + 1, 0, H - 1)
    c00, c01 = texture[y0i, x0i], texture[y0i, x1i]
    c10, c11 = texture[y1i, x0i], texture[y1i, x1i]
    return (c00 * (1 - tx) + c01 * tx) * (1 - ty) + (c10 * (1 - tx) + c11 * tx) * ty
