"""Named fast-path configurations (static: each compiles its own program)."""

import dataclasses
import math

import jax.numpy as jnp

SCHEMES = ("rk4", "rk2", "verlet")
ROOTS = ("newton", "linear")
DTYPES = ("float16", "float32", "float64")
TABLES = ("psi", "sigma", "exact")
INTERPS = ("linear", "cubic")
GRADINGS = (1, 2, 4)
TILTS = ("thesis", "exact")
ARITHMETICS = ("vector", "polar")
STORAGES = ("pipeline", "r32f", "r16f")
FILTERINGS = ("exact", "8bit")
ADDRESSINGS = ("samples", "texel-centres")
FRAMES = ("boost", "thesis")
FOOTPRINTS = ("none", "aniso")


@dataclasses.dataclass(frozen=True)
class FastConfig:
    """table_size: N geodesics subdividing psi in [0, pi] uniformly (thesis §4: 2000).
    step: integration step in phi (thesis: pi/100). scheme: rk4 (thesis), rk2, verlet.
    root: crossing of u_sphere by Newton on a redone step (thesis) or linear interpolation
    (thesis Fig. 4.3's artefact). newton_iters: thesis "about 5". max_phi: integration stops
    there (rays still uncrossed get MAX_STEPS). dtype: precision of the per-pixel pipeline
    (the table itself is built in float64 where x64 is on).

    table: "psi" (the thesis: N angles of the canonic observer, integrated with scheme/step/
    root, reached through the aberration), "sigma" (beyond the thesis: the observer-frame
    table of `fastpath._sigma`, exact node values, graded toward the critical ray; scheme,
    step and root do not apply) or "exact" (no table: the elliptic solution per pixel).
    interp: how a sigma table is read (linear or Catmull-Rom cubic); grading: p of its node
    map (1 = uniform in sigma). tilt: for observers with angular motion on a psi table, the
    thesis's tilt gamma = zeta cos(phi) (5.3.7), or the exact sin(gamma) = sin(zeta) cos(phi).

    The program as it ran (issue 19; docs/physics.md §15), for psi tables only; the defaults
    are the port's best case, bit for bit what "thesis" always was:
    arithmetic: "vector" (the port: the aberration as a boost of the direction vector) or
    "polar" (the thesis's own per-pixel chain, Fig. 5.3.5: its polar <-> Cartesian steps with
    arcsin(z) at the axis of motion, the aberration (5.2.1) on latitudes, its matrices, all in
    dtype: where §7.3's artifact comes from). storage: how the table's dphi is held,
    "pipeline" (cast to dtype), "r32f" or "r16f" (a 32- or 16-bit float texture). filtering:
    the read between two samples, "exact" or "8bit" (hardware linear filtering: the weight
    truncated to 8 fractional bits). addressing: "samples" (sample i read at psi_i = i pi/(N-1))
    or "texel-centres" (the table as an N-texel texture read at psi/pi, whose texel i has its
    centre at (i + 1/2)/N: a shift of up to half a texel at the ends). frame: the moving
    observer's standard frame, "boost" (the boosted canonic frame, which the reference uses)
    or "thesis" (forward = the observer's own radial unit vector, the angle alpha of (5.3.6));
    the two differ only for motion with both radial and tangential parts.

    footprint (issue 21, sigma tables only; docs/physics.md §17): "none" (one bilinear read
    of the sky per pixel, the thesis's shader) or "aniso": the sky filtered over the pixel's
    lensed footprint from the landing direction's exact Jacobian by the pixel coordinates
    (forward-mode autodiff through the pipeline), up to `probes` trilinear mip reads along
    its major axis, and the magnification per pixel (`fastpath._footprint`)."""

    table_size: int = 2000
    step: float = math.pi / 100
    scheme: str = "rk4"
    root: str = "newton"
    newton_iters: int = 5
    max_phi: float = 12 * math.pi
    dtype: str = "float32"
    table: str = "psi"
    interp: str = "linear"
    grading: int = 4
    tilt: str = "thesis"
    arithmetic: str = "vector"
    storage: str = "pipeline"
    filtering: str = "exact"
    addressing: str = "samples"
    frame: str = "boost"
    footprint: str = "none"
    probes: int = 8

    def __post_init__(self):
        if (
            isinstance(self.table_size, bool)
            or not isinstance(self.table_size, int)
            or self.table_size < 2
        ):
            raise ValueError(f"table_size must be an integer >= 2, got {self.table_size!r}.")
        if not (isinstance(self.step, float) and 0 < self.step <= math.pi / 4):
            raise ValueError(f"step must be a float in (0, pi/4], got {self.step!r}.")
        if self.scheme not in SCHEMES:
            raise ValueError(f"scheme must be one of {SCHEMES}, got {self.scheme!r}.")
        if self.root not in ROOTS:
            raise ValueError(f"root must be one of {ROOTS}, got {self.root!r}.")
        if not (isinstance(self.newton_iters, int) and 1 <= self.newton_iters <= 50):
            raise ValueError(
                f"newton_iters must be an integer in [1, 50], got {self.newton_iters!r}."
            )
        if not (isinstance(self.max_phi, float) and self.step < self.max_phi <= 100 * math.pi):
            raise ValueError(f"max_phi must be a float in (step, 100 pi], got {self.max_phi!r}.")
        if self.dtype not in DTYPES:
            raise ValueError(f"dtype must be one of {DTYPES}, got {self.dtype!r}.")
        if self.table not in TABLES:
            raise ValueError(f"table must be one of {TABLES}, got {self.table!r}.")
        if self.interp not in INTERPS:
            raise ValueError(f"interp must be one of {INTERPS}, got {self.interp!r}.")
        if self.grading not in GRADINGS or isinstance(self.grading, bool):
            raise ValueError(f"grading must be one of {GRADINGS}, got {self.grading!r}.")
        if self.tilt not in TILTS:
            raise ValueError(f"tilt must be 'thesis' or 'exact', got {self.tilt!r}.")
        for field, allowed in (
            ("arithmetic", ARITHMETICS),
            ("storage", STORAGES),
            ("filtering", FILTERINGS),
            ("addressing", ADDRESSINGS),
            ("frame", FRAMES),
        ):
            value = getattr(self, field)
            if value not in allowed:
                raise ValueError(f"{field} must be one of {allowed}, got {value!r}.")
            if self.table != "psi" and value != allowed[0]:
                raise ValueError(
                    f"{field}={value!r} models the thesis's program reading its psi table; "
                    f"table={self.table!r} takes {field}={allowed[0]!r}."
                )
        if self.footprint not in FOOTPRINTS:
            raise ValueError(f"footprint must be one of {FOOTPRINTS}, got {self.footprint!r}.")
        if self.footprint != "none" and self.table != "sigma":
            raise ValueError(
                f"footprint={self.footprint!r} differentiates the sigma pipeline's landing "
                f"direction; table={self.table!r} takes footprint='none'."
            )
        if isinstance(self.probes, bool) or not isinstance(self.probes, int):
            raise ValueError(f"probes must be an integer in [1, 32], got {self.probes!r}.")
        if not 1 <= self.probes <= 32:
            raise ValueError(f"probes must be an integer in [1, 32], got {self.probes!r}.")
        if self.table == "psi" and self.interp != "linear":
            raise ValueError(
                f"interp={self.interp!r} applies to sigma tables; the thesis's psi table is "
                "read linearly with the nearest sample's status."
            )

    @property
    def pipeline(self) -> str:
        """The name of the `Pipeline` that runs this configuration (`_render.PIPELINES`)."""
        return "psi-polar" if self.arithmetic == "polar" else self.table

    @property
    def n_steps(self) -> int:
        return int(math.ceil(self.max_phi / self.step))


# the program as it ran (issue 19): its polar arithmetic, the table as a texture read by the
# sampler at psi/pi with 8-bit weights, its alpha frame; float32 (a GeForce), and float16
# arithmetic with an R16F table (the Intel HD 520 of Fig. 7.2.1)
_THESIS_GPU = FastConfig(
    arithmetic="polar", storage="r32f", filtering="8bit", addressing="texel-centres", frame="thesis"
)
_CONFIGS = {
    "thesis": FastConfig(),
    "thesis-linear": FastConfig(root="linear"),
    "thesis-rk2": FastConfig(scheme="rk2"),
    "thesis-verlet": FastConfig(scheme="verlet"),
    "thesis-f16": FastConfig(dtype="float16"),
    "thesis-f64": FastConfig(dtype="float64"),
    "thesis-tilt-exact": FastConfig(tilt="exact"),
    "thesis-frame": FastConfig(frame="thesis"),
    "thesis-gpu": _THESIS_GPU,
    "thesis-gpu-f16": dataclasses.replace(_THESIS_GPU, storage="r16f", dtype="float16"),
    "sigma": FastConfig(table="sigma", table_size=2048),
    "sigma-cubic": FastConfig(table="sigma", table_size=2048, interp="cubic"),
    "sigma-uniform": FastConfig(table="sigma", table_size=2048, grading=1),
    "sigma-f16": FastConfig(table="sigma", table_size=2048, dtype="float16"),
    "sigma-f64": FastConfig(table="sigma", table_size=8192, interp="cubic", dtype="float64"),
    # the sky filtered over each pixel's lensed footprint (issue 21); cubic, so that the
    # Jacobian is continuous across the table's nodes
    "sigma-footprint": FastConfig(
        table="sigma", table_size=2048, interp="cubic", footprint="aniso", probes=8
    ),
    "exact": FastConfig(table="exact", dtype="float64"),
}


def configurations() -> dict:
    """Named configurations: name -> FastConfig. "thesis" is the faithful port (§4-§5)."""
    return dict(_CONFIGS)


def resolve(config) -> FastConfig:
    if isinstance(config, FastConfig):
        return config
    if config not in _CONFIGS:
        raise ValueError(f"unknown fast-path configuration {config!r}; known: {sorted(_CONFIGS)}.")
    return _CONFIGS[config]


def pixel_dtype(dt):
    """The dtype in which a pipeline computing in dt makes its pixels' NDC and directions:
    float16 pipelines make them in float32 and cast, so the camera's trig stays accurate."""
    return jnp.float32 if jnp.dtype(dt) == jnp.float16 else dt
