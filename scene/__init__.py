"""The model of what is rendered, shared by the reference and the fast path: spacetime,
observers and their tetrads, camera, sky, TOML scenes, the per-pixel result and status
types, and the device mesh both renderers split work over. G = c = 1; lengths in units of R."""

from ._camera import Camera as Camera
from ._camera import ndc as ndc
from ._camera import ndc_axes as ndc_axes
from ._camera import pixel_direction_components as pixel_direction_components
from ._camera import pixel_directions as pixel_directions
from ._camera import rotation as camera_rotation  # noqa: F401 (public alias)
from ._devices import MESH_AXIS as MESH_AXIS
from ._devices import local_mesh as local_mesh
from ._observer import Observer as Observer
from ._observer import canonic as canonic
from ._observer import canonic_vectors as canonic_vectors
from ._observer import ef_inner as ef_inner
from ._observer import fall as fall
from ._observer import generic as generic
from ._observer import orbit as orbit
from ._observer import orbit_state as orbit_state
from ._observer import radial_observer as radial_observer
from ._observer import radial_vectors as radial_vectors
from ._observer import radial_velocity as radial_velocity
from ._observer import rain as rain
from ._observer import tetrad as tetrad
from ._observer import tetrad_at as tetrad_at
from ._observer import tetrad_energies as tetrad_energies
from ._observer import tetrad_energies_at as tetrad_energies_at
from ._observer import unit_vectors as unit_vectors
from ._result import RenderResult as RenderResult
from ._result import angle_between as angle_between
from ._scene import DEFAULT_TOML as DEFAULT_TOML
from ._scene import Scene as Scene
from ._scene import SceneError as SceneError
from ._scene import default as default
from ._scene import from_dict as from_dict
from ._scene import load as load
from ._shift import LOG2_HI as LOG2_HI
from ._shift import SHIFTS as SHIFTS
from ._shift import SPECTRA as SPECTRA
from ._shift import ShiftTable as ShiftTable
from ._shift import exact_colour as exact_colour
from ._shift import shift_colour as shift_colour
from ._shift import shift_matrices as shift_matrices
from ._shift import shift_table as shift_table
from ._shift import spectral_data as spectral_data
from ._sky import Sky as Sky
from ._sky import direction_to_uv as direction_to_uv
from ._sky import load_texture as load_texture
from ._sky import procedural_texture as procedural_texture
from ._sky import sample as sample
from ._spacetime import Schwarzschild as Schwarzschild
from ._spacetime import critical_impact as critical_impact
from ._spacetime import exact_rounding as exact_rounding
from ._spacetime import h as h
from ._spacetime import photon_sphere as photon_sphere
from ._status import Status as Status
