"""Scene = spacetime + observer + sky + camera, and its TOML format (README, "Scene files").

Every field is validated before any computation; errors name the field, the value and the
rule. G = c = 1; lengths in units of R."""

import math
import os
import tomllib

import equinox as eqx
import numpy as np

from . import _observer as obs
from . import _radial as radial
from ._camera import Camera
from ._disk import DISK_SHIFTS, EMISSIONS, OPACITIES, Disk, disk_problems
from ._errors import SceneError
from ._shift import SHIFTS, SPECTRA
from ._sky import Sky, load_texture, procedural_texture
from ._spacetime import Schwarzschild
from ._stars import star_catalogue, star_texture


class Scene(eqx.Module):
    """Everything that may change between frames, as arrays (traced); image size is static.

    Spacetime + observer + sky + camera (+ an optional thin disk); build one with `from_dict`,
    `load` or `default`.

    **Fields:**

    - `spacetime`: the `Schwarzschild` spacetime.
    - `observer`: the `Observer`, built for the spacetime's R.
    - `sky`: the `Sky`; its r_sphere must be > R, and the observer must not sit on it.
    - `camera`: the `Camera`.
    - `name`: the scene's name (static; default "scene").
    - `disk`: the thin disk in z = 0 (`scene._disk`), or None (the default): the sky alone.
      It must lie inside the sky sphere (r_outer < r_sphere), with the observer inside the
      sphere too and off the disk itself (not in the plane z = 0 within [r_inner, r_outer]).

    **Raises:**

    ValueError naming the rule when the parts break one above.
    """

    spacetime: Schwarzschild
    observer: obs.Observer
    sky: Sky
    camera: Camera
    name: str = eqx.field(static=True, default="scene")
    disk: Disk | None = None  # the thin disk in z = 0 (`scene._disk`), None: the sky alone

    def __check_init__(self):
        R = float(self.spacetime.R)
        if float(self.observer.R) != R:
            raise ValueError(
                f"observer was built for R={float(self.observer.R)} but the "
                f"spacetime has R={R}; build both with the same R."
            )
        r_sph = float(self.sky.r_sphere)
        if not r_sph > R:
            raise ValueError(
                f"sky.r_sphere must be > R = {R} (a static sphere cannot exist at "
                f"or inside the horizon), got r_sphere={r_sph}."
            )
        if float(self.observer.r) == r_sph:
            raise ValueError(
                f"observer.r = sky.r_sphere = {r_sph}: the observer must not sit on "
                "the sky sphere (which side it sees is undefined)."
            )
        if self.disk is not None:
            problems = disk_scene_problems(self.disk, self.observer, r_sph)
            if problems:
                raise ValueError(" ".join(problems))

    @property
    def R(self):
        """The spacetime's Schwarzschild radius R (a scalar array)."""
        return self.spacetime.R

    @property
    def r_sphere(self):
        """The sky sphere's radius (a scalar array; inf for the sphere at infinity)."""
        return self.sky.r_sphere


def disk_scene_problems(disk: Disk, observer, r_sphere):
    """The rules a disk breaks in its scene: inside the sky sphere, with the observer inside
    the sphere too (a sphere between them would hide it), and the observer off the disk
    itself (in the plane z = 0 within [r_inner, r_outer] it would sit in the matter)."""
    out = []
    ro, ri = float(disk.r_outer), float(disk.r_inner)
    if not ro < r_sphere:
        out.append(
            f"disk.r_outer = {ro} must be < sky.r_sphere = {r_sphere}: the sky sphere ends "
            "every ray, so a disk beyond it would be cut."
        )
    r, th = float(observer.r), float(observer.theta)
    if not r < r_sphere:
        out.append(
            f"a disk scene needs the observer inside the sky sphere (observer.r = {r} >= "
            f"sky.r_sphere = {r_sphere}: the sphere would hide the disk)."
        )
    z = r * math.sin(th)
    if abs(z) <= 1e-12 * r and ri <= r * math.cos(th) <= ro:
        out.append(
            f"the observer (r = {r}, latitude {math.degrees(th)} deg) sits in the disk's "
            f"plane within [disk.r_inner, disk.r_outer] = [{ri}, {ro}]: it would be inside "
            "the disk's matter; move it off the plane or outside the disk."
        )
    return out


_TOP = {"name", "spacetime", "sky", "observer", "camera", "disk"}
_SECTIONS = {
    "spacetime": {"R"},
    "sky": {"r_sphere", "texture", "texture_width", "stars", "star_seed", "shift", "spectrum"},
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
    "disk": {"r_inner", "r_outer", "emission", "temperature", "opacity", "max_order", "shift"},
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


def _generated(kind, width, stars=None, seed=None):
    """The procedural sky or the star field at a width (cached: scenes of a run share it)."""
    key = (kind, width, stars, seed)
    if key not in _texture_cache:
        if kind == "procedural":
            _texture_cache[key] = procedural_texture(width, width // 2)
        else:
            _texture_cache[key] = star_texture(star_catalogue(stars, seed), width, width // 2)
    return _texture_cache[key]


_BAD = object()  # a value that failed its check; what depends on it is not checked


class _Problems:
    """Collects the messages of failed checks so that a scene reports all of them at once."""

    def __init__(self):
        self.items = []

    def add(self, msg):
        if msg not in self.items:
            self.items.append(msg)

    def check(self, fn, *args, **kw):
        try:
            return fn(*args, **kw)
        except SceneError as e:
            for p in e.problems:
                self.add(p)
        except ValueError as e:
            self.add(str(e))
        return _BAD


def _table(problems, data, sec):
    s = data.get(sec, {})
    if not isinstance(s, dict):
        problems.add(f"[{sec}] must be a table, got {s!r}.")
        return {}
    bad = set(s) - _SECTIONS[sec]
    if bad:
        problems.add(
            f"unknown field(s) {sorted(f'{sec}.{k}' for k in bad)}; allowed in "
            f"[{sec}]: {sorted(_SECTIONS[sec])}."
        )
    return s


def _sky_texture(problems, sk, base_dir):
    """sky.texture: "procedural" (the default sky), "stars" (the star field of `scene._stars`:
    sky.stars stars from sky.star_seed) or an image file; sky.texture_width for the first two."""
    tex = sk.get("texture", "procedural")
    if not isinstance(tex, str):
        problems.add(f"sky.texture must be 'procedural', 'stars' or a file path, got {tex!r}.")
        return _BAD
    for key in ("stars", "star_seed"):
        if key in sk and tex != "stars":
            problems.add(f"sky.{key} applies only to texture = 'stars', got texture = {tex!r}.")
    if tex in ("procedural", "stars"):
        ok = True
        tw = problems.check(
            _num, "sky", "texture_width", sk.get("texture_width", 2048), integer=True
        )
        if tw is not _BAD and (tw < 4 or tw % 2):
            problems.add(f"sky.texture_width must be an even integer >= 4, got {tw}.")
            tw = _BAD
        n = seed = None
        if tex == "stars":
            n = problems.check(_num, "sky", "stars", sk.get("stars", 200_000), integer=True)
            if n is not _BAD and not 1 <= n <= 10_000_000:
                problems.add(f"sky.stars must be an integer in [1, 1e7], got {n}.")
                n = _BAD
            seed = problems.check(_num, "sky", "star_seed", sk.get("star_seed", 1), integer=True)
            if seed is not _BAD and seed < 0:
                problems.add(f"sky.star_seed must be an integer >= 0, got {seed}.")
                seed = _BAD
            ok = n is not _BAD and seed is not _BAD
        if tw is _BAD or not ok:
            return _BAD
        return _generated(tex, tw, n, seed)
    if "texture_width" in sk:
        problems.add("sky.texture_width applies only to texture = 'procedural' or 'stars'.")
    path = tex if os.path.isabs(tex) else os.path.join(base_dir, tex)
    return problems.check(load_texture, path)


def _sky_shift(problems, sk):
    """sky.shift ("none" | "doppler") and sky.spectrum (with "doppler" only)."""
    shift = sk.get("shift", "none")
    if not isinstance(shift, str) or shift not in SHIFTS:
        problems.add(f"sky.shift must be one of {list(SHIFTS)}, got {shift!r}.")
        shift = "none"
    spectrum = sk.get("spectrum", SPECTRA[0])
    if "spectrum" in sk and shift != "doppler":
        problems.add(
            f"sky.spectrum applies only to sky.shift = 'doppler' (the spectral model of the "
            f"shifted sky), got spectrum = {spectrum!r} with shift = {shift!r}."
        )
    elif not isinstance(spectrum, str) or spectrum not in SPECTRA:
        problems.add(f"sky.spectrum must be one of {list(SPECTRA)}, got {spectrum!r}.")
        spectrum = SPECTRA[0]
    return shift, spectrum


def _observer(problems, ob, R):
    """The observer of [observer], or _BAD; every field is checked even when one fails."""
    kind = ob.get("kind", "canonic")
    if not isinstance(kind, str) or kind not in _OBSERVER_FIELDS:
        problems.add(f"observer.kind must be one of {sorted(_OBSERVER_FIELDS)}, got {kind!r}.")
        return _BAD
    n0 = len(problems.items)
    extra = set(ob) - _OBSERVER_FIELDS[kind] - {"kind"}
    if extra:
        problems.add(
            f"field(s) {sorted(f'observer.{k}' for k in extra)} do not apply to "
            f"observer.kind = {kind!r}; it takes {sorted(_OBSERVER_FIELDS[kind])}."
        )
    defaults = {"theta_deg": 0.0, "phi_deg": 0.0, "psi_deg": 0.0, "zeta_deg": 0.0}
    v = {}
    for key in sorted(_OBSERVER_FIELDS[kind] - {"outgoing", "u"}):
        if key in ob:
            v[key] = problems.check(_num, "observer", key, ob[key])
        elif key in defaults:
            v[key] = defaults[key]
        else:
            problems.add(f"observer.{key} is required for observer.kind = {kind!r}.")
            v[key] = _BAD
    if kind == "orbit":
        outgoing = ob.get("outgoing", False)
        if not isinstance(outgoing, bool):
            problems.add(f"observer.outgoing must be true or false, got {outgoing!r}.")
    if kind == "generic":
        u = ob.get("u")
        if not (isinstance(u, list) and len(u) == 4):
            problems.add(f"observer.u must be a list of 4 numbers (v, r, th, ph), got {u!r}.")
        else:
            u = [problems.check(_num, "observer", "u", x) for x in u]
    if len(problems.items) > n0 or R is _BAD:
        return _BAD
    th, ph = math.radians(v.get("theta_deg", 0.0)), math.radians(v.get("phi_deg", 0.0))
    by_name = {"canonic": radial.canonic, "rain": radial.rain}  # built from (r, theta, phi)
    if kind in by_name:  # the scene file's names of the constructors
        return problems.check(by_name[kind], v["r"], th, ph, R=R)
    if kind == "fall":
        return problems.check(radial.fall, v["r"], v["r_start"], th, ph, R=R)
    if kind == "orbit":
        return problems.check(
            obs.orbit,
            v["r"],
            math.radians(v["psi_deg"]),
            math.radians(v["zeta_deg"]),
            v["r_turn"],
            v["L"],
            outgoing=outgoing,
            R=R,
        )
    return problems.check(obs.generic, v["r"], th, ph, u, R=R)


def _disk(problems, dk, R, present):
    """The disk of [disk], None without the table, or _BAD."""
    if not present:
        return None
    n0 = len(problems.items)
    ri = problems.check(_num, "disk", "r_inner", dk.get("r_inner", 3.0 * (1.0 if R is _BAD else R)))
    if "r_outer" not in dk:
        problems.add("disk.r_outer is required in [disk] (the disk's outer edge, in R).")
        ro = _BAD
    else:
        ro = problems.check(_num, "disk", "r_outer", dk["r_outer"])
    T = problems.check(_num, "disk", "temperature", dk.get("temperature", 6504.0))
    if "temperature" in dk and dk.get("emission", "texture") != "blackbody":
        problems.add("disk.temperature applies only to disk.emission = 'blackbody'.")
    mo = problems.check(_num, "disk", "max_order", dk.get("max_order", 2), integer=True)
    strings = {}
    for key, allowed, default in (("emission", EMISSIONS, "texture"),
                                  ("opacity", OPACITIES, "opaque"),
                                  ("shift", DISK_SHIFTS, "doppler")):  # fmt: skip
        v = dk.get(key, default)
        if not isinstance(v, str) or v not in allowed:
            problems.add(f"disk.{key} must be one of {list(allowed)}, got {v!r}.")
            v = _BAD
        strings[key] = v
    if len(problems.items) > n0 or R is _BAD or _BAD in (ri, ro, T, mo):
        return _BAD
    for p in disk_problems(ri, ro, T, R, strings["emission"], strings["opacity"],
                           strings["shift"], mo):  # fmt: skip
        problems.add(p)
    if len(problems.items) > n0:
        return _BAD
    return Disk(ri, ro, T, R, emission=strings["emission"], opacity=strings["opacity"],
                shift=strings["shift"], max_order=mo)  # fmt: skip


def _camera(problems, cam):
    defaults = {
        "width": 640,
        "height": 360,
        "fov_deg": 90.0,
        "yaw_deg": 0.0,
        "pitch_deg": 0.0,
        "roll_deg": 0.0,
    }
    v = {
        k: problems.check(_num, "camera", k, cam.get(k, d), integer=k in ("width", "height"))
        for k, d in defaults.items()
    }
    # A field that is not a number is reported above; its default stands in for it so that
    # Camera's own rules still judge the others.
    cam_ = problems.check(Camera, **{k: defaults[k] if x is _BAD else x for k, x in v.items()})
    return _BAD if any(x is _BAD for x in v.values()) else cam_


def from_dict(data: dict, *, base_dir: str = ".", name: str | None = None) -> Scene:
    """Build a Scene from the parsed TOML structure (see README, "Scene files").

    Every field is checked before anything is built, and every problem found is reported at
    once in one SceneError (a ValueError); a field that depends on a bad one (the observer on a
    bad R, say) is not judged.

    **Arguments:**

    - `data`: the parsed TOML, a dict of the tables name, spacetime, sky, observer, camera and
      (optionally) disk.
    - `base_dir`: the directory a relative sky.texture path is read from; keyword-only
      (default ".").
    - `name`: the scene's name where data has none, and the source named in the SceneError;
      keyword-only (default None: "scene", no source).

    **Returns:**

    The `Scene`.

    **Raises:**

    `SceneError` (a ValueError) listing every problem.
    """
    if not isinstance(data, dict):
        raise SceneError([f"scene must be a table, got {type(data).__name__}."])
    problems = _Problems()
    unknown = set(data) - _TOP
    if unknown:
        problems.add(f"unknown scene field(s) {sorted(unknown)}; allowed: {sorted(_TOP)}.")
    st, sk, ob, cam, dk = (_table(problems, data, s) for s in _SECTIONS)
    R = problems.check(_num, "spacetime", "R", st.get("R", 1.0))
    if R is not _BAD and not R > 0:
        problems.add(f"spacetime.R must be > 0, got {R}.")
        R = _BAD
    r_sphere = problems.check(_num, "sky", "r_sphere", sk.get("r_sphere", 50.0), allow_inf=True)
    if r_sphere is not _BAD and R is not _BAD and not r_sphere > R:
        problems.add(
            f"sky.r_sphere must be > R = {R} (a static sphere cannot exist at or inside the "
            f"horizon), got r_sphere={r_sphere}."
        )
    texture = _sky_texture(problems, sk, base_dir)
    shift, spectrum = _sky_shift(problems, sk)
    observer = _observer(problems, ob, R)
    if observer is not _BAD and r_sphere is not _BAD and float(observer.r) == r_sphere:
        problems.add(
            f"observer.r = sky.r_sphere = {r_sphere}: the observer must not sit on the sky "
            "sphere (which side it sees is undefined)."
        )
    camera = _camera(problems, cam)
    disk = _disk(problems, dk, R, "disk" in data)
    if disk not in (None, _BAD) and observer is not _BAD and r_sphere is not _BAD:
        for p in disk_scene_problems(disk, observer, r_sphere):
            problems.add(p)
    nm = data.get("name", name or "scene")
    if not isinstance(nm, str):
        problems.add(f"name must be a string, got {nm!r}.")
    if problems.items:
        raise SceneError(problems.items, source=f"scene {name!r}" if name else None)
    sky = Sky(r_sphere, np.asarray(texture), shift=shift, spectrum=spectrum)
    return Scene(Schwarzschild(R), observer, sky, camera, name=nm, disk=disk)


def load(path: str) -> Scene:
    """Read and validate a TOML scene file (its name defaults to the file's stem; relative
    texture paths are read from the file's directory, `from_dict`).

    **Arguments:**

    - `path`: the TOML file.

    **Returns:**

    The `Scene`.

    **Raises:**

    ValueError when the file does not exist; `SceneError` (a ValueError) when it is not valid
    TOML or its fields break rules."""
    if not os.path.isfile(path):
        raise ValueError(f"scene file not found: {path!r}.")
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise SceneError([f"scene file {path!r} is not valid TOML: {e}"]) from None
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
    """The embedded default scene (DEFAULT_TOML).

    **Returns:**

    The `Scene` named "default"."""
    return from_dict(tomllib.loads(DEFAULT_TOML), name="default")
