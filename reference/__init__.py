"""Ground truth: per-pixel backward null geodesics in Schwarzschild, float64.

Three formulations (ReferenceConfig.formulation): "elliptic" (the swept angle from Carlson's
R_F, `analytic`; exact; the default), "kerr_schild" (Hamiltonian, Cartesian Kerr-Schild,
autodiff, diffrax) and "binet" (3-D x'' = -(3/2) R L^2 x / r^5, diffrax).
G = c = 1; lengths in units of R."""

from scene import RenderResult as RenderResult  # the result type of both renderers
from scene import Status as Status  # the Status enum of issue 2's contract

from ._bands import ghw_bands as ghw_bands
from ._bands import total_swept as total_swept
from ._config import FORMULATIONS as FORMULATIONS
from ._config import ReferenceConfig as ReferenceConfig
from ._deflection import deflection as deflection
from ._deflection import uncertainty as uncertainty
from ._gate import first_crossing_errors as first_crossing_errors
from ._image import render as render
from ._image import result_from_rays as result_from_rays
from ._image import trace_directions as trace_directions
from ._initial import Photon as Photon
from ._initial import ks_metric as ks_metric
from ._initial import photon as photon
from ._multiprecision import pixels_mpmath as pixels_mpmath
from ._pixels import Magnification as Magnification
from ._pixels import PixelTruth as PixelTruth
from ._pixels import magnification as magnification
from ._pixels import pixel_strata as pixel_strata
from ._pixels import render_pixels as render_pixels
from ._precision import require_x64 as require_x64
from ._radius import end_angle as end_angle
from ._radius import radius_at as radius_at
from ._radius import radius_uncertainty as radius_uncertainty
from ._shard import barrier as barrier
from ._shard import initialize_from_env as initialize_from_env
from ._shard import process_local as process_local
from ._trace import Ray as Ray
from ._trace import trace_ray as trace_ray
from ._worldline import orbit_exact as orbit_exact
from ._worldline import orbit_u as orbit_u
