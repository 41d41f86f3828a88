"""The fast path's pipeline families (issue 32), each a frozen configuration class holding
only its own fields and implementing `FastConfig`'s interface with its program:

- `PsiConfig`: the thesis's psi table of the canonic observer, integrated with its scheme,
  step and root, reached through the aberration (`_psi`), or in the thesis's own polar
  arithmetic with the table read as a GPU texture (`_psi_polar`);
- `SigmaConfig`: the observer-frame sigma table (`_sigma`), exact node values graded toward
  the critical ray, read linearly or by Catmull-Rom, optionally filtered over each pixel's
  footprint;
- `ExactConfig`: no table, the elliptic solution per pixel (`_exact`).

The named configurations (`configurations()`) are instances of these; `resolve` turns a
name into its instance once, at the edge (a public function, the command line). A new
variant is a new family class here (its fields, its validation, its methods) or a new field
of one, and its name in `_CONFIGS`."""

import dataclasses
import math

from . import _disk_frame, _disk_programs, _exact, _psi, _psi_polar, _sigma, _sigma_disk
from ._config import (
    ADDRESSINGS,
    ARITHMETICS,
    DTYPES,
    FAMILIES,
    FILTERINGS,
    FOOTPRINTS,
    FRAMES,
    GRADINGS,
    INTERPS,
    ROOTS,
    SCHEMES,
    STORAGES,
    TABLES,
    TILTS,
    FastConfig,
    check_choice,
    check_table_size,
)
from ._shift import momentum_ratio


@dataclasses.dataclass(frozen=True)
class PsiConfig(FastConfig):
    """The thesis's psi-table pipeline (§4-§5), and the program as it ran (issue 19).

    The table: `table_size` geodesics of the canonic observer subdividing psi in [0, pi]
    uniformly, integrated in phi with `step` by `scheme`, the crossing of u_sphere found by
    `root`; read through the aberration (`_psi`), or in the thesis's own polar arithmetic with
    the table read as a GPU texture (`_psi_polar`). The fields from `arithmetic` on model the
    program as it ran (docs/physics.md §15); the defaults are the port's best case, bit for bit
    what "thesis" always was.

    **Fields:**

    - `table_size`: the number of geodesics, an integer >= 2 (default 2000, the thesis's).
    - `step`: the fixed integration step in phi, a float in (0, pi/4] (default pi/100).
    - `scheme`: the integrator, "rk4" (default), "rk2" or "verlet".
    - `root`: the crossing of u_sphere, "newton" (default; Newton's method on a redone step,
      `newton_iters` times) or "linear" interpolation (Fig. 4.3's artefact).
    - `newton_iters`: an integer in [1, 50] (default 5).
    - `max_phi`: rays still uncrossed there get MAX_STEPS; a float in (step, 100 pi] (default
      12 pi).
    - `dtype`: the per-pixel pipeline's precision, "float16", "float32" (default) or "float64"
      (the table is built in float64 where x64 is on).
    - `tilt`: for observers with angular motion, the thesis's gamma = zeta cos(phi) (5.3.7,
      "thesis", default) or the exact sin(gamma) = sin(zeta) cos(phi) ("exact").
    - `arithmetic`: "vector" (default; the aberration as a boost of the direction vector) or
      "polar" (the thesis's own chain, Fig. 5.3.5, with arcsin(z) at the axis of motion: §7.3's
      artifact).
    - `storage`: of the table's dphi, "pipeline" (default; cast to dtype), "r32f" or "r16f".
    - `filtering`: of the read between two samples, "exact" (default) or "8bit" (the weight
      truncated to 8 fractional bits).
    - `addressing`: "samples" (default; sample i at psi_i = i pi/(N-1)) or "texel-centres"
      (texel i centred at (i + 1/2)/N).
    - `standard_frame` (the former field `frame`): the moving observer's standard frame,
      "boost" (default; the boosted canonic frame, the reference's) or "thesis" (forward = its
      own radial unit vector, (5.3.6)).

    **Raises:**

    - `ValueError` naming the field and its rule for a value outside the above.
    """

    family = "psi"

    table_size: int = 2000
    step: float = math.pi / 100
    scheme: str = "rk4"
    root: str = "newton"
    newton_iters: int = 5
    max_phi: float = 12 * math.pi
    dtype: str = "float32"
    tilt: str = "thesis"
    arithmetic: str = "vector"
    storage: str = "pipeline"
    filtering: str = "exact"
    addressing: str = "samples"
    standard_frame: str = "boost"

    def __post_init__(self):
        check_table_size(self.table_size)
        if not (isinstance(self.step, float) and 0 < self.step <= math.pi / 4):
            raise ValueError(f"step must be a float in (0, pi/4], got {self.step!r}.")
        check_choice("scheme", self.scheme, SCHEMES)
        check_choice("root", self.root, ROOTS)
        if not (isinstance(self.newton_iters, int) and 1 <= self.newton_iters <= 50):
            raise ValueError(
                f"newton_iters must be an integer in [1, 50], got {self.newton_iters!r}."
            )
        if not (isinstance(self.max_phi, float) and self.step < self.max_phi <= 100 * math.pi):
            raise ValueError(f"max_phi must be a float in (step, 100 pi], got {self.max_phi!r}.")
        check_choice("dtype", self.dtype, DTYPES)
        if self.tilt not in TILTS:  # the former record's message, word for word
            raise ValueError(f"tilt must be 'thesis' or 'exact', got {self.tilt!r}.")
        for name, allowed in (
            ("arithmetic", ARITHMETICS),
            ("storage", STORAGES),
            ("filtering", FILTERINGS),
            ("addressing", ADDRESSINGS),
            ("standard_frame", FRAMES),
        ):
            check_choice(name, getattr(self, name), allowed)

    @property
    def n_steps(self) -> int:
        return int(math.ceil(self.max_phi / self.step))

    @property
    def polar(self) -> bool:
        """The thesis's own polar arithmetic (`_psi_polar`), else the vector port (`_psi`)."""
        return self.arithmetic == "polar"

    @property
    def pipeline(self) -> str:
        return "psi-polar" if self.polar else "psi"

    @property
    def _program(self):
        return _psi_polar if self.polar else _psi

    def refusal(self, observer):
        return _psi.refusal(observer, self)

    def make_table(self, r_obs, r_sphere, R):
        return _psi.make_table(r_obs, r_sphere, R, self)

    def render(self, scene, table):
        return (*self._program.render(scene, self, table), None)

    def deflection(self, observer, d, r_sphere, table):
        return self._program.deflection(observer, d, r_sphere, self, table)

    def ratio(self, scene, table):
        return self._program.ratio(scene, self, table)

    def disk_refusal(self):
        return (
            "the thesis's psi table holds one number per viewing angle, the landing angle on "
            "the sky sphere: it has no radius along the ray, so it cannot place a crossing of "
            "the disk (the thesis has no disk; docs/physics.md §20 says what its table would "
            "need); the sigma configurations take disk scenes"
        )

    def disk(self, scene, table):
        raise ValueError(self.disk_refusal())

    def display_refusal(self):
        if self.polar:
            return (
                "display() is the real-time shader of the vector port's psi table and of sigma "
                "tables; this psi configuration runs the thesis's polar arithmetic "
                "(arithmetic='polar'), which has none: use fastpath.render for it."
            )
        return None

    def display(self, scene, table, texture):
        return _psi.display(scene, self, table, texture)

    def texel_words(self, scene, table, texture):
        return _psi.texel_words(scene, self, table, texture)

    def coordinate(self, scene, table):
        return self._program.coordinate(scene, self, table)

    def canonic_directions(self, observer, camera):
        """Per pixel the canonic observer's viewing direction before the table read."""
        return self._program.canonic_directions(observer, camera, self)


@dataclasses.dataclass(frozen=True)
class SigmaConfig(FastConfig):
    """The observer-frame sigma-table pipeline (beyond the thesis, `fastpath._sigma_table`).

    Exact node values graded toward the critical ray, read linearly or by Catmull-Rom,
    optionally filtered over each pixel's footprint (`_sigma`).

    **Fields:**

    - `table_size`: the number of exact node values, an integer >= 2 (default 2048).
    - `dtype`: the per-pixel pipeline's precision, "float16", "float32" (default) or "float64".
    - `interp`: the read between nodes, "linear" (default) or "cubic" (Catmull-Rom).
    - `grading`: the power p of the node map grading the nodes toward the critical ray, 1
      (uniform in sigma), 2 or 4 (default).
    - `footprint` (issue 21; docs/physics.md §17): "none" (default; one bilinear read of the sky
      per pixel, the thesis's shader) or "aniso" (the sky filtered over the pixel's lensed
      footprint from the landing direction's exact Jacobian, up to `probes` trilinear mip reads
      along its major axis, and the magnification per pixel).
    - `probes`: an integer in [1, 32] (default 8).

    **Raises:**

    - `ValueError` naming the field and its rule for a value outside the above.
    """

    family = "sigma"

    table_size: int = 2048
    dtype: str = "float32"
    interp: str = "linear"
    grading: int = 4
    footprint: str = "none"
    probes: int = 8

    def __post_init__(self):
        check_table_size(self.table_size)
        check_choice("dtype", self.dtype, DTYPES)
        check_choice("interp", self.interp, INTERPS)
        check_choice("grading", self.grading, GRADINGS)
        check_choice("footprint", self.footprint, FOOTPRINTS)
        if isinstance(self.probes, bool) or not isinstance(self.probes, int):
            raise ValueError(f"probes must be an integer in [1, 32], got {self.probes!r}.")
        if not 1 <= self.probes <= 32:
            raise ValueError(f"probes must be an integer in [1, 32], got {self.probes!r}.")

    def make_table(self, r_obs, r_sphere, R):
        return _sigma.make_table(r_obs, r_sphere, R, self)

    def table_refusal(self, table, observer):
        return _sigma.table_refusal(table, self, observer)

    def render(self, scene, table):
        if self.footprint == "none":
            return (*_sigma.render(scene, self, table), None)
        return _sigma.footprint_render(scene, self, table)

    def deflection(self, observer, d, r_sphere, table):
        return _sigma.deflection(observer, d, r_sphere, self, table)

    def disk_refusal(self):
        return None

    def disk(self, scene, table):
        obs = scene.observer
        sf = _sigma.sigma_uniforms(table, obs, scene.camera, self, obs.radial)
        return _disk_programs.render_disk(scene, self, table, sf)

    def disk_table(self, scene, table):
        return _sigma_disk.disk_table(scene, self, table)

    def display_disk(self, scene, table, rgba, g_sky, disk_table):
        return _disk_frame.display_disk(scene, self, table, rgba, g_sky, disk_table)

    def radius_rays(self, observer, d, phi, table):
        return _sigma_disk.radius_rays(observer, d, phi, self, table)

    def ratio(self, scene, table):
        return momentum_ratio(scene, self, table)

    def display_refusal(self):
        if self.footprint != "none":
            return (
                "display() is the real-time shader's 8-bit bilinear read; this sigma "
                f"configuration filters each pixel's footprint (footprint={self.footprint!r}), "
                "which fastpath.render does."
            )
        return None

    def display(self, scene, table, texture):
        return _sigma.display(scene, self, table, texture)

    def texel_words(self, scene, table, texture):
        return _sigma.texel_words(scene, self, table, texture)

    def coordinate(self, scene, table):
        return _sigma.coordinate(scene, self, table)


@dataclasses.dataclass(frozen=True)
class ExactConfig(FastConfig):
    """No table: per pixel the elliptic solution (`fastpath._exact`, float64 throughout).

    Seconds a frame: it has no real-time shader and no table coordinate.

    **Fields:**

    - `dtype`: the precision of the frequency shift's colour arithmetic, "float16", "float32"
      or "float64" (default).

    **Raises:**

    - `ValueError` for another `dtype`.
    """

    family = "exact"

    dtype: str = "float64"

    def __post_init__(self):
        check_choice("dtype", self.dtype, DTYPES)

    @property
    def reads_table(self) -> bool:
        return False

    def make_table(self, r_obs, r_sphere, R):
        return None  # no table: `render` solves each pixel

    def render(self, scene, table):
        return (*_exact.render(scene, self, table), None)

    def deflection(self, observer, d, r_sphere, table):
        return _exact.deflection(observer, d, r_sphere, self, table)

    def ratio(self, scene, table):
        return momentum_ratio(scene, self, table)

    def disk_refusal(self):
        return None

    def disk(self, scene, table):
        return _exact.render_disk(scene, self, table)

    def display_refusal(self):
        return (
            "display() is the real-time shader of table configurations (sigma or psi); the "
            "exact configuration (the elliptic solution per pixel, seconds a frame) has none: "
            "use fastpath.render for it."
        )

    def display(self, scene, table, texture):
        raise ValueError(self.display_refusal())

    def texel_words(self, scene, table, texture):
        raise ValueError(self.display_refusal())

    def coordinate_refusal(self):
        return "the exact configuration reads no table; it has no table coordinate."

    def coordinate(self, scene, table):
        raise ValueError(self.coordinate_refusal())


FAMILIES.update({c.family: c for c in (PsiConfig, SigmaConfig, ExactConfig)})
assert tuple(FAMILIES) == TABLES


# the program as it ran (issue 19): its polar arithmetic, the table as a texture read by the
# sampler at psi/pi with 8-bit weights, its alpha frame; float32 (a GeForce), and float16
# arithmetic with an R16F table (the Intel HD 520 of Fig. 7.2.1)
_THESIS_GPU = PsiConfig(
    arithmetic="polar",
    storage="r32f",
    filtering="8bit",
    addressing="texel-centres",
    standard_frame="thesis",
)
_CONFIGS = {
    "thesis": PsiConfig(),
    "thesis-linear": PsiConfig(root="linear"),
    "thesis-rk2": PsiConfig(scheme="rk2"),
    "thesis-verlet": PsiConfig(scheme="verlet"),
    "thesis-f16": PsiConfig(dtype="float16"),
    "thesis-f64": PsiConfig(dtype="float64"),
    "thesis-tilt-exact": PsiConfig(tilt="exact"),
    "thesis-frame": PsiConfig(standard_frame="thesis"),
    "thesis-gpu": _THESIS_GPU,
    "thesis-gpu-f16": dataclasses.replace(_THESIS_GPU, storage="r16f", dtype="float16"),
    "sigma": SigmaConfig(),
    "sigma-cubic": SigmaConfig(interp="cubic"),
    "sigma-uniform": SigmaConfig(grading=1),
    "sigma-f16": SigmaConfig(dtype="float16"),
    "sigma-f64": SigmaConfig(table_size=8192, interp="cubic", dtype="float64"),
    # the sky filtered over each pixel's lensed footprint (issue 21); cubic, so that the
    # Jacobian is continuous across the table's nodes
    "sigma-footprint": SigmaConfig(interp="cubic", footprint="aniso", probes=8),
    "exact": ExactConfig(),
}


def configurations() -> dict:
    """The named configurations. "thesis" is the faithful port (§4-§5).

    **Returns:**

    A new dict, name -> its family's instance (`PsiConfig`, `SigmaConfig` or `ExactConfig`).
    """
    return dict(_CONFIGS)


def resolve(config) -> FastConfig:
    """The configuration a name stands for (a `FastConfig` is returned as it is).

    **Arguments:**

    - `config`: a name of `configurations()` or a `FastConfig`.

    **Returns:**

    The `FastConfig`.

    **Raises:**

    - `ValueError` naming the known names for anything else.
    """
    if isinstance(config, FastConfig):
        return config
    if not isinstance(config, str) or config not in _CONFIGS:
        raise ValueError(f"unknown fast-path configuration {config!r}; known: {sorted(_CONFIGS)}.")
    return _CONFIGS[config]
