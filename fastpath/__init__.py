"""The thesis's pseudo ray tracer (§4-§6) in JAX, and variants beyond it: a deflection table plus a
per-pixel pipeline. Imports and runs without diffrax. G = c = 1; lengths in units of R.

Configurations (`configurations()`): "thesis" and its study variants read the thesis's psi table of
the canonic observer through the aberration (`_psi_table`, `_psi`; "thesis-gpu*" in the thesis's own
polar arithmetic with the table read as a GPU texture, `_psi_polar`); "sigma*" read the
observer-frame table (`_sigma_table`, `_sigma`), regular through r = R and exact at the shadow edge;
"exact" solves each pixel analytically (`_exact`). `render` returns the reference's `RenderResult`;
`display` (`frame` before) is the real-time shader (RGBA8) of the table configurations, through the
texture path of `_texture`. Each family is a configuration class implementing `FastConfig`'s
interface (`_families`: `PsiConfig`, `SigmaConfig`, `ExactConfig`), and the names are its instances;
`FastConfig(**fields)` builds one from the former record's fields."""

from scene import Status as Status

from ._api import canonic_directions as canonic_directions
from ._api import disk_table_for as disk_table_for
from ._api import display as display
from ._api import has_display as has_display
from ._api import make_table as make_table
from ._api import motion_axis as motion_axis
from ._api import reads_table as reads_table
from ._api import render as render
from ._api import supports as supports
from ._api import table_coordinate as table_coordinate
from ._api import table_for as table_for
from ._api import texel_words as texel_words
from ._config import FastConfig as FastConfig
from ._families import ExactConfig as ExactConfig
from ._families import PsiConfig as PsiConfig
from ._families import SigmaConfig as SigmaConfig
from ._families import configurations as configurations
from ._families import resolve as resolve
from ._per_ray import deflection as deflection
from ._per_ray import radius_at as radius_at
from ._psi import aberrate as aberrate
from ._psi import frame_angles as frame_angles
from ._psi import lookup as lookup
from ._psi import relative_velocity as relative_velocity
from ._psi import texture_read as texture_read
from ._psi import thesis_basis as thesis_basis
from ._psi import thesis_tilt as thesis_tilt
from ._psi_table import Table as Table
from ._psi_table import build_table as build_table
from ._psi_table import initial_data as initial_data
from ._psi_table import orbit_path as orbit_path
from ._sigma import sigma_landing as sigma_landing
from ._sigma import sigma_rays as sigma_rays
from ._sigma_table import SigmaTable as SigmaTable
from ._sigma_table import build_sigma_table as build_sigma_table
from ._sigma_table import sigma_status as sigma_status
from ._texture import PackedTexture as PackedTexture
from ._texture import atan2_poly as atan2_poly
from ._texture import pack_texture as pack_texture
from ._texture import rgba8 as rgba8
from ._texture import srgb_encode as srgb_encode
from ._trajectory import controlled_fall as controlled_fall
from ._trajectory import fall_exact as fall_exact
from ._trajectory import fall_verlet as fall_verlet
from ._trajectory import orbit_observer as orbit_observer
from ._trajectory import orbit_rk4 as orbit_rk4

# Former names, kept (issue 32: "frame" names an image of a sequence only): `frame` is
# `display` (issue 33 spells `fastpath.frame`), `has_frame` is `has_display`, `thesis_frame`
# is `thesis_basis`.
frame = display
has_frame = has_display
thesis_frame = thesis_basis
