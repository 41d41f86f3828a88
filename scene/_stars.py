"""A sky that aliases (issue 21): a deterministic catalogue of point stars and the
equirectangular texture they are rendered into (`Sky`'s layout, `scene._sky`).

Catalogue (`star_catalogue`): `count` stars, uniform on the sphere; magnitudes m in
[0, MAG_LIMIT] with cumulative counts N(< m) proportional to 10^(COUNT_SLOPE m) (the slope of
the naked-eye sky's counts, so that faint stars dominate the number and bright ones the
light); colour that of a Planck spectrum at T (log-uniform in [3000, 15000] K) through the
suite's own spectral data (a white texel seen with ratio g is Planck at g WHITE_K,
`scene._shift`), at unit luminance. A star's flux (linear sRGB times steradians) is
10^(-0.4 m) REF_FLUX times its colour.

Texture (`star_texture`): each star's flux lands in the texel that contains its direction,
as radiance flux / (the texel's solid angle), so the texel sum, sum of texel x solid angle
(the piecewise-constant sky), is the catalogue's total flux to float32 rounding, whatever
its resolution. Between texel centres the sky is the texture's bilinear reading
(`scene.sample`), which the renderers and the pixel truth read: a texel's bilinear hat
integrates to its solid angle times sin(D/2) / (D/2), D = pi / H, on every row but the two at
the poles (docs/physics.md §17), so the bilinear sky keeps the flux to -D^2/24 relative:
-4.0e-4 at W = 64, -2.5e-5 at 256, -1.6e-6 at 1024, -3.9e-7 at 2048. A star is a bump of
2 x 2 texels, far smaller than a pixel of the test sizes, which is what aliases."""

import dataclasses
import functools as ft

import numpy as np

from ._shift import WHITE_K, shift_matrices, spectral_data

MAG_LIMIT = 8.0
COUNT_SLOPE = 0.35  # d log10 N / dm of the catalogue's magnitudes
T_RANGE_K = (3000.0, 15000.0)
# A magnitude-0 star's flux: the radiance 64 on one texel of the 2048-wide default sky at the
# equator, (2 pi / 2048) (pi / 1024) sr: at 160x90 and a 60 deg field, a pixel's mean
# radiance 3.6 from it, well into the tone map's shoulder.
REF_FLUX = 64.0 * (2 * np.pi / 2048) * (np.pi / 1024)


@dataclasses.dataclass(frozen=True)
class StarCatalogue:
    """A deterministic catalogue of n point stars (`star_catalogue`); arrays float64.

    **Fields:**

    - `directions`: (n, 3) unit vectors (global Cartesian, the texture's axes: longitude from
      +x toward +y, latitude toward +z).
    - `magnitude`: (n,).
    - `temperature_k`: (n,).
    - `flux`: (n, 3) linear sRGB times steradians (luminance 10^(-0.4 m) REF_FLUX).
    - `seed`: the seed it was drawn from (int).
    """

    directions: np.ndarray
    magnitude: np.ndarray
    temperature_k: np.ndarray
    flux: np.ndarray
    seed: int


def _star_colours(temperature_k):
    """Linear sRGB of Planck spectra at temperature_k (n,), luminance 1: M(T / WHITE_K) of a
    white texel (`scene._shift`), clipped at 0 (the locus lies inside sRGB over T_RANGE_K;
    the clip only guards rounding)."""
    M = shift_matrices(np.asarray(temperature_k, np.float64) / WHITE_K, np)
    rgb = np.clip(M.sum(axis=-1), 0.0, None)
    y = rgb @ spectral_data()["rgb_to_xyz"][1]
    return rgb / y[:, None]


@ft.lru_cache(maxsize=4)
def star_catalogue(count: int = 200_000, seed: int = 1) -> StarCatalogue:
    """The deterministic catalogue of `count` stars from `seed` (numpy's PCG64).

    Module docstring: uniform on the sphere, magnitudes in [0, MAG_LIMIT], Planck colours.
    Cached (up to 4 catalogues).

    **Arguments:**

    - `count`: the number of stars, an integer >= 1 (default 200_000).
    - `seed`: the generator's seed (default 1).

    **Returns:**

    The `StarCatalogue`.

    **Raises:**

    ValueError when count is not an integer >= 1.
    """
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ValueError(f"sky.stars must be an integer >= 1, got {count!r}.")
    rng = np.random.default_rng(seed)
    z = rng.uniform(-1.0, 1.0, count)
    lon = rng.uniform(-np.pi, np.pi, count)
    s = np.sqrt(1.0 - z * z)
    d = np.stack([s * np.cos(lon), s * np.sin(lon), z], axis=-1)
    # N(< m) ~ 10^(a m) on [0, M]: m = log10(1 + U (10^(a M) - 1)) / a.
    a = COUNT_SLOPE
    m = np.log10(1.0 + rng.uniform(0.0, 1.0, count) * (10 ** (a * MAG_LIMIT) - 1.0)) / a
    lo, hi = np.log(T_RANGE_K[0]), np.log(T_RANGE_K[1])
    t = np.exp(rng.uniform(lo, hi, count))
    flux = (10.0 ** (-0.4 * m) * REF_FLUX)[:, None] * _star_colours(t)
    return StarCatalogue(directions=d, magnitude=m, temperature_k=t, flux=flux, seed=seed)


def texel_of(directions, width, height):
    """(row, column) of the texel containing each unit direction (n, 3) (texel j spans
    latitudes pi/2 - [j, j + 1] pi / height, column i longitudes [i, i + 1] 2 pi / width - pi)."""
    x, y, z = directions[:, 0], directions[:, 1], directions[:, 2]
    lon = np.arctan2(y, x)
    lat = np.arctan2(z, np.hypot(x, y))
    col = np.floor((lon + np.pi) / (2 * np.pi) * width).astype(np.int64) % width
    row = np.clip(np.floor((np.pi / 2 - lat) / np.pi * height).astype(np.int64), 0, height - 1)
    return row, col


def texel_solid_angles(width, height):
    """The solid angle of one texel in each row: (2 pi / W)(sin lat_top - sin lat_bottom).

    **Arguments:**

    - `width`, `height`: the texture's size W and H in texels.

    **Returns:**

    A (height,) NumPy float64 array (sr).
    """
    edges = np.pi / 2 - np.arange(height + 1) * np.pi / height
    return (2 * np.pi / width) * (np.sin(edges[:-1]) - np.sin(edges[1:]))


def star_texture(catalogue: StarCatalogue, width: int, height: int) -> np.ndarray:
    """The catalogue rendered into a black equirectangular texture.

    Each star's flux over its texel's solid angle, summed where stars share a texel.

    **Arguments:**

    - `catalogue`: the `StarCatalogue`.
    - `width`, `height`: the texture's size in texels.

    **Returns:**

    A (height, width, 3) float32 NumPy array.
    """
    row, col = texel_of(catalogue.directions, width, height)
    img = np.zeros((height, width, 3), np.float64)
    np.add.at(img, (row, col), catalogue.flux / texel_solid_angles(width, height)[row, None])
    return img.astype(np.float32)
