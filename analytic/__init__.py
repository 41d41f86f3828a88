"""The exact solution both renderers share, without diffrax: Carlson's R_F, the roots of the
orbit equation's cubic, the fate of a backward ray from the turning-point analysis (the one
status tree the reference, the thesis's table and the sigma table decide with), and the swept
orbital angle from incomplete elliptic integrals and its inverse (the radius along a ray at a
swept angle: Jacobi's functions and one Newton step on the swept angle). Derivations beside
the code and in docs/physics.md §5, §18. G = c = 1; lengths in units of R."""

from ._carlson import rf as rf
from ._carlson import rf_pair as rf_pair
from ._elliptic import SweptPlan as SweptPlan
from ._elliptic import orbit_leg as orbit_leg
from ._elliptic import swept_angle as swept_angle
from ._elliptic import swept_legs as swept_legs
from ._elliptic import swept_plan as swept_plan
from ._fate import B_MIN as B_MIN
from ._fate import capture_status as capture_status
from ._fate import fate as fate
from ._fate import turning_points as turning_points
from ._jacobi import ellipj as ellipj
from ._radius import OUTER as OUTER
from ._radius import OrbitPlan as OrbitPlan
from ._radius import RayOrbit as RayOrbit
from ._radius import closed_error as closed_error
from ._radius import line_of_nodes as line_of_nodes
from ._radius import orbit_angles as orbit_angles
from ._radius import orbit_finish as orbit_finish
from ._radius import orbit_plan as orbit_plan
from ._radius import ray_orbit as ray_orbit
from ._radius import x_at as x_at
from ._radius import x_clamp as x_clamp
from ._radius import x_closed as x_closed
from ._radius import x_ends as x_ends
from ._radius import x_newton as x_newton
from ._radius import x_refine as x_refine
from ._roots import roots as roots
