"""Ground truth: per-pixel backward null geodesics in Schwarzschild, float64.

Three formulations (ReferenceConfig.formulation): "elliptic" (Carlson R_F, exact; default),
"kerr_schild" (Hamiltonian, Cartesian Kerr-Schild, autodiff, diffrax) and "binet" (3-D
x'' = -(3/2) R L^2 x / r^5, diffrax). G = c = 1; lengths in units of R."""

from scene import Status as Status
from scene import rf as rf
from scene import roots as roots
from scene import swept_angle as swept_angle

from ._config import FORMULATIONS as FORMULATIONS
from ._config import ReferenceConfig as ReferenceConfig
from ._initial import Photon as Photon
from ._initial import ks_metric as ks_metric
from ._initial import photon as photon
from ._precision import require_x64 as require_x64
from ._render import RenderResult as RenderResult
from ._render import deflection as deflection
from ._render import render as render
from ._render import result_from_rays as result_from_rays
from ._render import trace_directions as trace_directions
from ._trace import Ray as Ray
from ._trace import trace_ray as trace_ray
from ._worldline import orbit_exact as orbit_exact
from ._worldline import orbit_u as orbit_u
