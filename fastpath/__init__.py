"""The thesis's pseudo ray tracer (§4-§6) in JAX: a deflection table plus a per-pixel
pipeline. Imports and runs without diffrax. G = c = 1; lengths in units of R.

Status of the port (issue 3): "thesis" (RK4, pi/100, Newton, N = 2000) and its study
variants for canonic and radially moving observers, and the radial Verlet fall (§6.2) with
the exact cycloid; orbiting observers, the other trajectories and the improved variants are
not written yet."""

from scene import Status as Status

from ._config import FastConfig as FastConfig
from ._config import configurations as configurations
from ._render import aberrate as aberrate
from ._render import deflection as deflection
from ._render import lookup as lookup
from ._render import relative_velocity as relative_velocity
from ._render import render as render
from ._table import Table as Table
from ._table import build_table as build_table
from ._table import capture_status as capture_status
from ._trajectory import fall_exact as fall_exact
from ._trajectory import fall_verlet as fall_verlet
