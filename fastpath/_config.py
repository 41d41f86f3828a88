"""The fast path's configurations as types (issue 32): one abstract interface, `FastConfig`,
and one frozen class per pipeline family holding only its own fields (`fastpath._families`:
`PsiConfig`, `SigmaConfig`, `ExactConfig`), as diffrax gives each solver its class. The
named configurations are instances, resolved once at the edge (`resolve`). Static: each
instance compiles its own programs."""

import abc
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


# What FastConfig(...) took before the families (one 18-field record): each field's default.
# `FastConfig(**fields)` still builds a configuration from them (`from_fields`), and a
# baseline that recorded a field a family does not hold at this default stays valid
# (`benchmarks.commands._regress.config_changes`): at its default the field never changed a number.
LEGACY_DEFAULTS = {
    "table_size": 2000,
    "step": math.pi / 100,
    "scheme": "rk4",
    "root": "newton",
    "newton_iters": 5,
    "max_phi": 12 * math.pi,
    "dtype": "float32",
    "table": "psi",
    "interp": "linear",
    "grading": 4,
    "tilt": "thesis",
    "arithmetic": "vector",
    "storage": "pipeline",
    "filtering": "exact",
    "addressing": "samples",
    "standard_frame": "boost",  # `frame` before (`FastConfig.renamed_fields`)
    "footprint": "none",
    "probes": 8,
}


# The families by name, filled by `fastpath._families` (which imports this module): the
# abstract interface knows its families without importing them.
FAMILIES: dict = {}


class _Families(abc.ABCMeta):
    """`FastConfig(**fields)` (the abstract class called with the former record's fields)
    builds the family's configuration the fields name (`table`, default "psi"); a family's
    class is called as any dataclass."""

    def __call__(cls, *args, **fields):
        if cls is FastConfig:
            if args:
                raise TypeError("FastConfig(...) takes keyword fields only.")
            return from_fields(**fields)
        return super().__call__(*args, **fields)


class FastConfig(abc.ABC, metaclass=_Families):
    """A fast-path pipeline: its configuration and its program (the abstract interface).

    One subclass per family, each a frozen dataclass of only its own fields (`PsiConfig`,
    `SigmaConfig`, `ExactConfig`); every capability of the interface is a method, and what a
    family cannot do it refuses with the reason (`display_refusal`, `coordinate_refusal`),
    never a missing function. (What only the thesis's family has, its canonic directions and
    `fastpath.motion_axis`, is `PsiConfig`'s own, outside the interface.)

    **The interface** (observer: a `scene.Observer`; table: what `make_table` returned):

    - `refusal(observer) -> str | None`: why the pipeline declines an observer, before any
      table is built (None: it accepts);
    - `make_table(r_obs, r_sphere, R)`: the table it reads (None for a family without one);
    - `table_refusal(table, observer) -> str | None`: why it declines once the table is known;
    - `render(scene, table)`: (status, landing, colour, dphi, magnification) per pixel
      (magnification None unless the family filters the pixel's footprint);
    - `deflection(observer, d, r_sphere, table)`: (status, dphi) of unit rest-space
      directions d (n, 3) (right, up, forward);
    - `ratio(scene, table)`: the frequency ratio g per pixel in the pipeline's dtype;
    - `display(scene, table, texture)` and `texel_words(...)`: the real-time shader (RGBA8) and
      its texture read, called where `display_refusal()` is None (`fastpath.display` and
      `fastpath.texel_words` ask it once, at the edge);
    - `coordinate(scene, table)`: the continuous table coordinate per pixel, where
      `coordinate_refusal()` is None;
    - `disk(scene, table)`: the disk's crossings per pixel (r, azimuth, hit, g), each
      (H, W, K), where `disk_refusal()` is None (a scene with a [disk]).

    **Class attributes:**

    - `family`: the family's name, "psi", "sigma" or "exact" (`FastConfig.table` before).
    - `former_defaults`: every field of the former single record at its default then
      (`LEGACY_DEFAULTS`).
    - `renamed_fields`: the fields renamed since ({"frame": "standard_frame"}): with
      `former_defaults`, what a baseline written before the families recorded.

    **Arguments:**

    `FastConfig(**fields)` (keyword fields only) builds a configuration from the former single
    record's fields:

    - `table`: picks the family, "psi" (default), "sigma" or "exact";
    - any other field of the former record (`LEGACY_DEFAULTS`; `frame` as the renamed
      `standard_frame`): the family's fields take the given values or the former defaults; a
      field the family does not hold is accepted only at its former default.

    **Returns:**

    `FastConfig(**fields)` returns the family's instance (`PsiConfig`, `SigmaConfig` or
    `ExactConfig`).

    **Raises:**

    - `TypeError` for positional arguments to `FastConfig(...)`.
    - `ValueError` for an unknown field or table, for a field the family does not hold at a
      value other than its former default, and for values the family refuses.
    """

    family = "?"  # the family's name: "psi", "sigma", "exact" (FastConfig.table before)
    # every field of the former single record, at its default then (`LEGACY_DEFAULTS`), and
    # the fields renamed since: what a baseline written before the families recorded
    former_defaults = LEGACY_DEFAULTS
    renamed_fields = {"frame": "standard_frame"}

    @property
    def table(self) -> str:
        """The family's name (the former `table` field)."""
        return self.family

    @property
    def pipeline(self) -> str:
        """The per-pixel program's name (the family's, or "psi-polar")."""
        return self.family

    @property
    def reads_table(self) -> bool:
        """Whether the configuration reads a table built per (r_obs, r_sphere)."""
        return True

    def settings(self) -> dict:
        """The fields as a JSON-able dict, with the family as `table` (what results and
        baselines record)."""
        return {"table": self.family, **dataclasses.asdict(self)}

    def replace(self, **fields) -> "FastConfig":
        """This configuration with fields changed (`--set`).

        **Arguments:**

        - `**fields`: fields of its own family (`frame` as the renamed `standard_frame`), or
          `table` with fields of another family (as `FastConfig(**fields)` takes them, the other
          fields starting from this configuration's former-record fields).

        **Returns:**

        A new `FastConfig` (this one is frozen).

        **Raises:**

        - `ValueError` for a field the family does not hold, naming the family's fields and the
          family that holds it.
        """
        fields = {self.renamed_fields.get(k, k): v for k, v in fields.items()}
        if "table" in fields and fields["table"] != self.family:
            # another family: it keeps the settings it holds too (dtype, table_size, ...),
            # the rest at their defaults (as the former record's other fields did nothing)
            check_choice("table", fields["table"], TABLES)
            held = _fields_of(fields["table"])
            kept = {k: v for k, v in self.settings().items() if k in held}
            return from_fields(**{**kept, **fields})
        fields = {k: v for k, v in fields.items() if k != "table"}
        own = {f.name for f in dataclasses.fields(self)}
        for k in fields:
            if k not in own:
                raise ValueError(
                    f"{k}={fields[k]!r}: a {self.family} configuration has no field {k!r} "
                    f"(its fields: {sorted(own)}); {k!r} belongs to "
                    f"{_owner(k)}."
                )
        return dataclasses.replace(self, **fields)

    # -- the interface ------------------------------------------------------------------
    def refusal(self, observer) -> str | None:
        return None

    @abc.abstractmethod
    def make_table(self, r_obs, r_sphere, R): ...

    def table_refusal(self, table, observer) -> str | None:
        return None

    @abc.abstractmethod
    def render(self, scene, table): ...

    @abc.abstractmethod
    def deflection(self, observer, d, r_sphere, table): ...

    @abc.abstractmethod
    def ratio(self, scene, table): ...

    @abc.abstractmethod
    def display_refusal(self) -> str | None: ...

    @abc.abstractmethod
    def display(self, scene, table, texture): ...

    @abc.abstractmethod
    def texel_words(self, scene, table, texture): ...

    def coordinate_refusal(self) -> str | None:
        """Why the configuration has no table coordinate (None: it has one)."""
        return None

    @abc.abstractmethod
    def disk_refusal(self) -> str | None:
        """Why the configuration declines disk scenes (None: it takes them)."""

    @abc.abstractmethod
    def disk(self, scene, table): ...

    def disk_table(self, scene, table):
        """The disk's table beside `table` for a disk scene (None: the family needs none)."""
        return None

    def radius_rays(self, observer, d, phi, table):
        """(n,) radii of the rays of unit rest-space directions d (n, 3) after sweeping phi
        (n,) (`fastpath.radius_at`; families with a disk table); the others decline with
        the reason."""
        raise ValueError(
            self.disk_refusal()
            or f"config {self.family!r} has no per-ray radius (its disk is solved per pixel)"
        )

    def display_disk(self, scene, table, rgba, g_sky, disk_table):
        """The real-time frame of a disk scene from the sky's frame rgba (families with a
        disk and a real-time shader; the others decline before, by `disk_refusal` or
        `display_refusal`)."""
        raise ValueError(self.disk_refusal() or self.display_refusal())

    @abc.abstractmethod
    def coordinate(self, scene, table): ...


def _owners(field) -> list:
    """The families that hold a field, in registry order."""
    return [n for n in FAMILIES if field in _fields_of(n)]


def _owner(field) -> str:
    owners = _owners(field)
    if not owners:
        return "no family"
    return f"the {' and '.join(owners)} famil{'ies' if len(owners) > 1 else 'y'}"


def check_choice(name, value, allowed):
    if value not in allowed or isinstance(value, bool):
        raise ValueError(f"{name} must be one of {allowed}, got {value!r}.")


def check_table_size(n):
    if isinstance(n, bool) or not isinstance(n, int) or n < 2:
        raise ValueError(f"table_size must be an integer >= 2, got {n!r}.")


# The former record's rules for a field another family holds, kept word for word where a
# caller could meet them (`FastConfig(**fields)`, `--set`).
_PSI_PROGRAM = ("arithmetic", "storage", "filtering", "addressing", "standard_frame")


def _fields_of(table) -> set:
    return {f.name for f in dataclasses.fields(FAMILIES[table])}


def _not_held(field, value, table):
    if field in _PSI_PROGRAM:
        return (
            f"{field}={value!r} models the thesis's program reading its psi table; "
            f"table={table!r} takes {field}={LEGACY_DEFAULTS[field]!r}."
        )
    if field == "footprint":
        return (
            f"footprint={value!r} differentiates the sigma pipeline's landing direction; "
            f"table={table!r} takes footprint='none'."
        )
    if field == "interp" and table == "psi":
        return (
            f"interp={value!r} applies to sigma tables; the thesis's psi table is read "
            "linearly with the nearest sample's status."
        )
    return (
        f"{field}={value!r} applies to {' and '.join(_owners(field))} tables; table={table!r} "
        f"has no {field} (its fields: {sorted(_fields_of(table))})."
    )


def from_fields(**fields) -> FastConfig:
    """A configuration from the former single record's fields (`FastConfig(**fields)`):
    `table` picks the family ("psi" by default); the family's fields take the given values or
    the former defaults (`LEGACY_DEFAULTS`, so that `FastConfig(table="sigma")` is what it
    was); a field of another family is accepted only at its former default."""
    fields = {FastConfig.renamed_fields.get(k, k): v for k, v in fields.items()}
    unknown = sorted(set(fields) - set(LEGACY_DEFAULTS))
    if unknown:
        raise ValueError(
            f"FastConfig has no field(s) {unknown}; its fields: {sorted(LEGACY_DEFAULTS)}."
        )
    table = fields.pop("table", LEGACY_DEFAULTS["table"])
    check_choice("table", table, TABLES)
    own = _fields_of(table)
    for k, v in fields.items():
        d = LEGACY_DEFAULTS[k]
        if k not in own and not (type(v) is type(d) and v == d):
            raise ValueError(_not_held(k, v, table))
    return FAMILIES[table](**{k: fields.get(k, LEGACY_DEFAULTS[k]) for k in own})


def pixel_dtype(dt):
    """The dtype in which a pipeline computing in dt makes its pixels' NDC and directions:
    float16 pipelines make them in float32 and cast, so the camera's trig stays accurate."""
    return jnp.float32 if jnp.dtype(dt) == jnp.float16 else dt
