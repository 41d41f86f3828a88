"""Static configuration of the reference renderer (STYLE §4): each distinct value compiles a
new program."""

import dataclasses

FORMULATIONS = ("elliptic", "kerr_schild", "binet")
ODE_FORMULATIONS = ("kerr_schild", "binet")  # integrated by diffrax (reference._trace)
SOLVERS = ("dopri8", "tsit5")


@dataclasses.dataclass(frozen=True)
class ReferenceConfig:
    """Static configuration of the reference renderer (frozen; each distinct value compiles a new
    program).

    At the defaults (rtol = atol = 1e-12) the ODE formulations' landing directions are within
    1.9e-10 (Kerr-Schild) and 3.5e-10 rad (Binet) of a 1e-14 Kerr-Schild solve on 4096
    default-scene pixels (`make bench`); the tests' 1e-10 agreement runs them at 1e-14 and 1e-15
    (tests/test_reference.py).

    **Fields:**

    - `formulation`: "elliptic" (default; exact up to float64 rounding and the Carlson series,
      fastest), "kerr_schild" (Hamiltonian null geodesics in Cartesian Kerr-Schild coordinates,
      no symmetry used), or "binet" (3-D x'' = -(3/2) R L^2 x / r^5); `FORMULATIONS`.
    - `rtol`, `atol`: diffrax PID tolerances of the ODE formulations, floats in [1e-15, 1e-2]
      (default 1e-12 each).
    - `solver`: the ODE formulations' diffrax solver, "dopri8" (default) or "tsit5".
    - `max_steps`: solver steps per ray, an integer >= 16 (default 20,000).
    - `chunk`: rays per vmapped batch, an integer >= 1 (default 16,384; memory bound; under vmap
      a batch runs as long as its slowest ray, so rays are sorted by impact parameter before
      batching).
    - `far_factor`: for r_sphere = inf the ODE formulations stop at r_far = far_factor *
      max(r_obs, b, 10 R) and add the analytic tail (docs/physics.md §6); a float >= 1e3
      (default 1e4).

    **Raises:**

    - `ValueError` naming the field and its rule when a field is outside the ranges above.
    """

    formulation: str = "elliptic"
    rtol: float = 1e-12
    atol: float = 1e-12
    solver: str = "dopri8"
    max_steps: int = 20_000
    chunk: int = 16_384
    far_factor: float = 1e4

    def __post_init__(self):
        if self.formulation not in FORMULATIONS:
            raise ValueError(
                f"formulation must be one of {FORMULATIONS}, got {self.formulation!r}."
            )
        if self.solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {self.solver!r}.")
        for name in ("rtol", "atol"):
            v = getattr(self, name)
            if not (isinstance(v, float) and 1e-15 <= v <= 1e-2):
                raise ValueError(f"{name} must be a float in [1e-15, 1e-2], got {v!r}.")
        for name, lo in (("max_steps", 16), ("chunk", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < lo:
                raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}.")
        if not (isinstance(self.far_factor, float) and self.far_factor >= 1e3):
            raise ValueError(f"far_factor must be a float >= 1e3, got {self.far_factor!r}.")

    @property
    def integrates(self) -> bool:
        """Whether the formulation integrates an ODE: then a ray's cost grows near b = b_c,
        so renders sort rays by |b - b_c| before batching them."""
        return self.formulation in ODE_FORMULATIONS
