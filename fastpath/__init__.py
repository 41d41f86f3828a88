"""The thesis's pseudo ray tracer (§4-§6) in JAX, and variants beyond it: a deflection table
plus a per-pixel pipeline. Imports and runs without diffrax. G = c = 1; lengths in units of R.

Configurations (`configurations()`): "thesis" and its study variants read the thesis's psi
table of the canonic observer through the aberration; "sigma*" read the observer-frame table
(`_sigma`), regular through r = R and exact at the shadow edge; "exact" solves each pixel
analytically. `render` returns the reference's `RenderResult`; `frame` is the real-time shader
(RGBA8) of the table configurations (sigma and psi)."""

from scene import Status as Status

from ._config import FastConfig as FastConfig
from ._config import configurations as configurations
from ._frame import PackedTexture as PackedTexture
from ._frame import atan2_poly as atan2_poly
from ._frame import frame as frame
from ._frame import pack_texture as pack_texture
from ._frame import rgba8 as rgba8
from ._frame import srgb_encode as srgb_encode
from ._render import aberrate as aberrate
from ._render import deflection as deflection
from ._render import lookup as lookup
from ._render import make_table as make_table
from ._render import relative_velocity as relative_velocity
from ._render import render as render
from ._render import sigma_landing as sigma_landing
from ._render import sigma_rays as sigma_rays
from ._render import table_coordinate as table_coordinate
from ._render import thesis_tilt as thesis_tilt
from ._sigma import SigmaTable as SigmaTable
from ._sigma import build_sigma_table as build_sigma_table
from ._sigma import sigma_status as sigma_status
from ._table import Table as Table
from ._table import build_table as build_table
from ._table import capture_status as capture_status
from ._table import orbit_path as orbit_path
from ._trajectory import controlled_fall as controlled_fall
from ._trajectory import fall_exact as fall_exact
from ._trajectory import fall_verlet as fall_verlet
from ._trajectory import orbit_observer as orbit_observer
from ._trajectory import orbit_rk4 as orbit_rk4
