"""Scene = spacetime + observer + sky + camera, and its TOML format (README, "Scene files").

Every field is validated before any computation; errors name the field, the value and the
rule. G = c = 1; lengths in units of R."""

import math
import os
import tomllib

import equinox as eqx
import numpy as np

from . import _observer as obs
from ._camera import Camera
from ._sky import Sky, load_texture, procedural_texture
from ._spacetime import Schwarzschild


class Scene(eqx.Module):
    """Everything that may change between frames, as arrays (traced); image size is static."""

    spacetime: Schwarzschild
    observer: obs.Observer
    sky: Sky
    camera: Camera
    name: str = eqx.field(static=True, default="scene")

    def __check_init__(self):
        R = float(self.spacetime.R)
        if float(self.observer.R) != R:
            raise ValueError(
                f"observer was built for R={float(self.observer.R)} but the "
                f"spacetime has R={R}; build both with the same R."
            )
        rs = float(self.sky.r_sphere)
        if not rs > R:
            raise ValueError(
                f"sky.r_sphere must be > R = {R} (a static sphere cannot exist at "
                f"or inside the horizon), got r_sphere={rs}."
            )
        if float(self.observer.r) == rs:
            raise ValueError(
                f"observer.r = sky.r_sphere = {rs}: the observer must not sit on "
                "the sky sphere (which side it sees is undefined)."
            )

    @property
    def R(self):
        return self.spacetime.R

    @property
    def r_sphere(self):
        return self.sky.r_sphere


_TOP = {"name", "spacetime", "sky", "observer", "camera"}
_SECTIONS = {
    "spacetime": {"R"},
    "sky": {"r_sphere", "texture", "texture_width"},
    "observer": {
        "kind",
        "r",
        "theta_deg",
        "phi_deg",
        "r_start",
        "psi_deg",
        "zeta_deg",
        "r_turn",
        "L",
        "outgoing",
        "u",
    },
    "camera": {"width", "height", "fov_deg", "yaw_deg", "pitch_deg", "roll_deg"},
}
_OBSERVER_FIELDS = {
    "canonic": {"r", "theta_deg", "phi_deg"},
    "rain": {"r", "theta_deg", "phi_deg"},
    "fall": {"r", "theta_deg", "phi_deg", "r_start"},
    "orbit": {"r", "psi_deg", "zeta_deg", "r_turn", "L", "outgoing"},
    "generic": {"r", "theta_deg", "phi_deg", "u"},
}


def _num(section, key, value, *, integer=False, allow_inf=False):
    """A TOML number, checked; errors name section.key, the value and the rule."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(
            f"{section}.{key} must be a number, got {value!r} ({type(value).__name__})."
        )
    if integer and not isinstance(value, int):
        raise ValueError(f"{section}.{key} must be an integer, got {value!r}.")
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise ValueError(
            f"{section}.{key} must be finite{' or inf' if allow_inf else ''}, got {value!r}."
        )
    return int(value) if integer else v


_texture_cache: dict = {}


def _procedural(width):
    if width not in _texture_cache:
        _texture_cache[width] = procedural_texture(width, width // 2)
    return _texture_cache[width]


def from_dict(data: dict, *, base_dir: str = ".", name: str | None = None) -> Scene:
    """Build a Scene from the parsed TOML structure (see README, "Scene files")."""
    if not isinstance(data, dict):
        raise ValueError(f"scene must be a table, got {type(data).__name__}.")
    unknown = set(data) - _TOP
    if unknown:
        raise ValueError(f"unknown scene field(s) {sorted(unknown)}; allowed: {sorted(_TOP)}.")
    for sec, keys in _SECTIONS.items():
        s = data.get(sec, {})
        if not isinstance(s, dict):
            raise ValueError(f"[{sec}] must be a table, got {s!r}.")
        bad = set(s) - keys
        if bad:
            raise ValueError(
                f"unknown field(s) {sorted(f'{sec}.{k}' for k in bad)}; allowed in "
                f"[{sec}]: {sorted(keys)}."
            )
    st = data.get("spacetime", {})
    R = _num("spacetime", "R", st.get("R", 1.0))
    if not R > 0:
        raise ValueError(f"spacetime.R must be > 0, got {R}.")

    sk = data.get("sky", {})
    r_sphere = _num("sky", "r_sphere", sk.get("r_sphere", 50.0), allow_inf=True)
    tex = sk.get("texture", "procedural")
    if not isinstance(tex, str):
        raise ValueError(f"sky.texture must be 'procedural' or a file path, got {tex!r}.")
    if tex == "procedural":
        tw = _num("sky", "texture_width", sk.get("texture_width", 2048), integer=True)
        if tw < 4 or tw % 2:
            raise ValueError(f"sky.texture_width must be an even integer >= 4, got {tw}.")
        texture = _procedural(tw)
    else:
        if "texture_width" in sk:
            raise ValueError("sky.texture_width applies only to texture = 'procedural'.")
        path = tex if os.path.isabs(tex) else os.path.join(base_dir, tex)
        texture = load_texture(path)

    ob = data.get("observer", {})
    kind = ob.get("kind", "canonic")
    if kind not in _OBSERVER_FIELDS:
        raise ValueError(f"observer.kind must be one of {sorted(_OBSERVER_FIELDS)}, got {kind!r}.")
    extra = set(ob) - _OBSERVER_FIELDS[kind] - {"kind"}
    if extra:
        raise ValueError(
            f"field(s) {sorted(f'observer.{k}' for k in extra)} do not apply to "
            f"observer.kind = {kind!r}; it takes {sorted(_OBSERVER_FIELDS[kind])}."
        )
    if "r" not in ob and kind != "orbit":
        raise ValueError(f"observer.r is required for observer.kind = {kind!r}.")

    def get(key, default=None, **kw):
        if key not in ob:
            if default is None:
                raise ValueError(f"observer.{key} is required for observer.kind = {kind!r}.")
            return default
        return _num("observer", key, ob[key], **kw)

    th = math.radians(get("theta_deg", 0.0)) if kind != "orbit" else 0.0
    ph = math.radians(get("phi_deg", 0.0)) if kind != "orbit" else 0.0
    if kind == "canonic":
        observer = obs.canonic(get("r"), th, ph, R=R)
    elif kind == "rain":
        observer = obs.rain(get("r"), th, ph, R=R)
    elif kind == "fall":
        observer = obs.fall(get("r"), get("r_start"), th, ph, R=R)
    elif kind == "orbit":
        outgoing = ob.get("outgoing", False)
        if not isinstance(outgoing, bool):
            raise ValueError(f"observer.outgoing must be true or false, got {outgoing!r}.")
        observer = obs.orbit(
            get("r"),
            math.radians(get("psi_deg", 0.0)),
            math.radians(get("zeta_deg", 0.0)),
            get("r_turn"),
            get("L"),
            outgoing=outgoing,
            R=R,
        )
    else:
        u = ob.get("u")
        if not (isinstance(u, list) and len(u) == 4):
            raise ValueError(f"observer.u must be a list of 4 numbers (v, r, th, ph), got {u!r}.")
        observer = obs.generic(get("r"), th, ph, [_num("observer", "u", x) for x in u], R=R)

    cam = data.get("camera", {})
    camera = Camera(
        width=_num("camera", "width", cam.get("width", 640), integer=True),
        height=_num("camera", "height", cam.get("height", 360), integer=True),
        fov_deg=_num("camera", "fov_deg", cam.get("fov_deg", 90.0)),
        yaw_deg=_num("camera", "yaw_deg", cam.get("yaw_deg", 0.0)),
        pitch_deg=_num("camera", "pitch_deg", cam.get("pitch_deg", 0.0)),
        roll_deg=_num("camera", "roll_deg", cam.get("roll_deg", 0.0)),
    )
    nm = data.get("name", name or "scene")
    if not isinstance(nm, str):
        raise ValueError(f"name must be a string, got {nm!r}.")
    return Scene(Schwarzschild(R), observer, Sky(r_sphere, np.asarray(texture)), camera, name=nm)


def load(path: str) -> Scene:
    """Read and validate a TOML scene file."""
    if not os.path.isfile(path):
        raise ValueError(f"scene file not found: {path!r}.")
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"scene file {path!r} is not valid TOML: {e}") from None
    stem = os.path.splitext(os.path.basename(path))[0]
    return from_dict(data, base_dir=os.path.dirname(os.path.abspath(path)), name=stem)


DEFAULT_TOML = """\
# The thesis's typical scene (§4): a canonic observer close to the hole, a distant sphere.
name = "default"

[spacetime]
R = 1.0

[sky]
r_sphere = 50.0
texture = "procedural"
texture_width = 2048

[observer]
kind = "canonic"
r = 4.0
theta_deg = 0.0
phi_deg = 0.0

[camera]
width = 640
height = 360
fov_deg = 90.0
yaw_deg = 20.0
pitch_deg = 5.0
roll_deg = 0.0
"""


def default() -> Scene:
    """The embedded default scene (DEFAULT_TOML)."""
    return from_dict(tomllib.loads(DEFAULT_TOML), name="default")
