"""Renderers the harness validates: the interface, how renderers are named and found, and
the checks of what they return (README, "Validating your renderer").

The interface is typed: `Renderer` (name, version), `FrameRenderer` (render) and `RayRenderer`
(deflection), the optional `SupportsScenes`, `Configurable` and `Precomputes`, all
runtime-checkable `typing.Protocol`s a type checker holds a renderer against, and
`RendererResult`, the typed record `render` returns. In words, a renderer is any object with

- `name` (str of letters, digits, ".", "_", "-": it names result files and baselines) and
  `version` (str, recorded with every result and baseline);
- optionally `supports(scene) -> True | str`: True, or the reason it declines the scene
  (reported as "not supported, <reason>", never as a failure);
- to decline from inside `render` or `deflection`, raise `Declined(reason)`: `render` then
  counts as "not supported, <reason>", `deflection` declines that call's rays (the harness
  groups rays so that one call holds one observer kind, one sky sphere and one side of the
  horizon, `_conformance._groups`) and the rest of the set is still scored. Any other
  exception, a plain ValueError included, is an ERROR of the renderer;
- `render(scene)` and/or `deflection(alpha, r_obs, r_sphere, *, observer, r_start, R)`:
  - `render(scene)` returns a result, as attributes or mapping keys, with at least `status`
    (H, W) `scene.Status` codes and `landing` (H, W, 3) unit vectors in the same global
    Cartesian coordinates as `reference.render`'s (read where status is SPHERE), optionally
    `colour` (H, W, 3) linear sRGB (else the harness samples the sky at `landing`),
    `dphi` (H, W) and `g` (H, W), the frequency ratio nu_observed / nu_emitted, finite and
    > 0 where SPHERE, scored against the reference's where the scene's sky has shift =
    "doppler" (without colour, the harness shifts the sampled sky by it);
  - `deflection` returns (status, dphi) arrays as `reference.deflection` does;
- optionally `config`: a dataclass or a dict of its settings, recorded with each result,
  and `with_config(**fields)` returning the renderer with those settings changed (`--set`);
- optionally `precompute()`: builds what all its frames reuse (a table), so that
  `benchmarks.bench.gpu` times it apart from the frame (on the host).

Renderers are named on the command line as `--renderer package.module:object` (or
`path/to/file.py:object`; the object may also be a callable that returns the renderer when
called without arguments) or by a name registered in the entry-point group
`bh_validation.renderers`. The built-in fast-path configurations are registered there
(pyproject.toml), so `--config sigma` and `--renderer sigma` are one lookup; when the suite
runs from a checkout that was never installed (no entry points), the built-ins are found
directly. What a renderer returns is checked (`check_result`); a renderer that raises or
returns bad shapes, NaN landings or unknown codes gets a per-frame error (`RendererError`)
and the run goes on."""

import dataclasses
import importlib
import importlib.metadata
import importlib.util
import math
import os
import re
import sys

# the interface as types (`_interface`), re-exported: this is their public home
from ._interface import Configurable as Configurable
from ._interface import Declined as Declined
from ._interface import DiskRayRenderer as DiskRayRenderer
from ._interface import FrameRenderer as FrameRenderer
from ._interface import Precomputes as Precomputes
from ._interface import RayRenderer as RayRenderer
from ._interface import Renderer as Renderer
from ._interface import RendererError as RendererError
from ._interface import RendererResult as RendererResult
from ._interface import SupportsScenes as SupportsScenes
from ._interface import decline_hint as decline_hint
from ._results import UNIT_TOL as UNIT_TOL
from ._results import check_result as check_result
from ._results import render_frame as render_frame
from ._results import rerender_seconds as rerender_seconds
from ._results import result_field as result_field

GROUP = "bh_validation.renderers"
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")


def _suite_version() -> str:
    try:
        return importlib.metadata.version("bh-validation-suite")
    except importlib.metadata.PackageNotFoundError:
        return "0.1.0+checkout"


@dataclasses.dataclass(frozen=True)
class FastRenderer:
    """A built-in fast-path configuration as a renderer (`fastpath.render` and friends): a
    `FrameRenderer`, `RayRenderer`, `DiskRayRenderer` (`fastpath.radius_at`: the sigma family;
    the others decline), `SupportsScenes` and `Configurable`.

    **Fields:**
    - `name`: the configuration's name ("sigma", "thesis", ...);
    - `config`: its `fastpath.FastConfig` (a family's instance);
    - `version` (property): the suite's version."""

    name: str
    config: object  # fastpath.FastConfig
    # the table `supports` built for its scene, handed to `render` of that same scene object
    # (`render_frame` calls both), so a frame builds its table once, not twice
    _last: list = dataclasses.field(default_factory=list, init=False, repr=False, compare=False)

    @property
    def version(self) -> str:
        return _suite_version()

    def supports(self, scene):
        import fastpath

        self._last.clear()
        try:
            table = fastpath.table_for(scene, self.config)
        except ValueError as e:  # as fastpath.supports: the refusal's reason
            return str(e)
        self._last[:] = [scene, table]
        return True

    def render(self, scene):
        import fastpath

        last, self._last[:] = self._last[:], []
        table = last[1] if last and last[0] is scene else None
        return fastpath.render(scene, self.config, table=table)

    def deflection(self, alpha, r_obs, r_sphere, *, observer="canonic", r_start=None, R=1.0):
        import fastpath

        try:
            return fastpath.deflection(
                alpha, r_obs, r_sphere, config=self.config, observer=observer,
                r_start=r_start, R=R,
            )  # fmt: skip
        except ValueError as e:  # fastpath's refusals (host-side checks, before any work)
            raise Declined(str(e)) from None

    def radius_at(self, alpha, phi, r_obs, r_sphere, *, observer="canonic", r_start=None, R=1.0):
        import fastpath

        try:
            return fastpath.radius_at(
                alpha, phi, r_obs, r_sphere, config=self.config, observer=observer,
                r_start=r_start, R=R,
            )  # fmt: skip
        except ValueError as e:  # the configurations without a disk table per ray decline
            raise Declined(str(e)) from None

    def with_config(self, **fields):
        return dataclasses.replace(self, config=self.config.replace(**fields))

    def table_coordinate(self, scene):
        """The table coordinate per pixel (`fastpath.table_coordinate`), for blockiness."""
        import fastpath

        return fastpath.table_coordinate(scene, self.config)


def builtins() -> dict:
    """The built-in fast-path configurations as renderers.

    **Returns:** dict name -> `FastRenderer`, one per `fastpath.configurations()` entry."""
    import fastpath

    return {n: FastRenderer(n, c) for n, c in fastpath.configurations().items()}


def __getattr__(attr):
    """The entry points' objects: `benchmarks.renderers:sigma_f16` is the FastRenderer of
    "sigma-f16" (entry-point object names cannot hold "-")."""
    import fastpath

    for n in fastpath.configurations():
        if n.replace("-", "_") == attr:
            return builtins()[n]
    raise AttributeError(f"module {__name__!r} has no attribute {attr!r}")


def registered() -> dict:
    """Every renderer registered in the entry-point group `GROUP`, and the built-ins.

    **Returns:** dict name -> `importlib.metadata.EntryPoint` (not loaded), or the built-in
    `FastRenderer` where the group lacks it (a checkout run without installing).

    **Raises:** ValueError when one name is registered twice with different objects."""
    found = {}
    for ep in importlib.metadata.entry_points(group=GROUP):
        if ep.name in found and found[ep.name].value != ep.value:
            raise ValueError(
                f"renderer name {ep.name!r} is registered twice in {GROUP!r}: "
                f"{found[ep.name].value!r} and {ep.value!r}."
            )
        found[ep.name] = ep
    for n, r in builtins().items():
        found.setdefault(n, r)
    return found


def _import_object(spec: str):
    module, _, attr = spec.partition(":")
    if not module or not attr:
        raise ValueError(
            f"--renderer {spec!r}: expected package.module:object, path/to/file.py:object or a "
            f"registered name ({', '.join(sorted(registered()))})."
        )
    try:
        if module.endswith(".py"):
            path = os.path.abspath(module)
            if not os.path.isfile(path):
                raise ValueError(f"--renderer {spec!r}: no file {path!r}.")
            mod_name = "_bh_renderer_" + re.sub(r"\W", "_", path)
            loader = importlib.util.spec_from_file_location(mod_name, path)
            mod = importlib.util.module_from_spec(loader)
            sys.modules[mod_name] = mod
            loader.loader.exec_module(mod)
        else:
            mod = importlib.import_module(module)
    except ValueError:
        raise
    except Exception as e:  # the user's module failed to import: say which and why
        raise ValueError(
            f"--renderer {spec!r}: importing {module!r} failed: {type(e).__name__}: {e}"
        ) from None
    obj = mod
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise ValueError(f"--renderer {spec!r}: {module!r} has no attribute {attr!r}.")
        obj = getattr(obj, part)
    return obj


def validate(obj, spec: str):
    """An object checked as a renderer (a callable without the interface is called once, with
    no arguments, to make one).

    **Arguments:**
    - `obj`: the renderer, or a callable that returns it;
    - `spec`: how the user named it (for the messages).

    **Returns:** the renderer: a `Renderer` that is a `FrameRenderer`, a `RayRenderer`, a
    `DiskRayRenderer` or several of them.

    **Raises:** ValueError naming what is missing or wrong (name, version, none of render,
    deflection and radius_at, the callable's failure)."""
    if not hasattr(obj, "name") and callable(obj):
        try:
            obj = obj()
        except Exception as e:
            raise ValueError(
                f"renderer {spec!r}: calling it to make the renderer failed: "
                f"{type(e).__name__}: {e}"
            ) from None
    name, version = getattr(obj, "name", None), getattr(obj, "version", None)
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValueError(
            f"renderer {spec!r}: name must be a non-empty str of letters, digits, '.', '_' "
            f"and '-' (it names files), got {name!r}."
        )
    if not isinstance(version, str) or not version:
        raise ValueError(f"renderer {spec!r}: version must be a non-empty str, got {version!r}.")
    # by the methods themselves, not isinstance against the protocols: from Python 3.12 that
    # looks attributes up statically, and would refuse a proxy that forwards through
    # __getattr__ (and accept a `render` that is not callable)
    if not any(callable(getattr(obj, m, None)) for m in ("render", "deflection", "radius_at")):
        raise ValueError(
            f"renderer {spec!r} ({name}) has neither render(scene) nor deflection(...) nor "
            "radius_at(...): it must have one of them."
        )
    return obj


def load(spec: str):
    """A renderer from a `--renderer`/`--config` value: the one lookup of renderer names.

    **Arguments:**
    - `spec`: a registered name ("sigma", "bruneton2020"), `package.module:object` or
      `path/to/file.py:object`.

    **Returns:** the renderer, checked by `validate`.

    **Raises:** ValueError (the commands' exit 2) naming the problem: an unknown name, an
    import or entry point that failed, a missing attribute, an object that is no renderer."""
    if ":" not in spec:
        reg = registered()
        if spec not in reg:
            raise ValueError(
                f"unknown renderer {spec!r}: not registered in {GROUP!r} (known: "
                f"{', '.join(sorted(reg))}); name one as package.module:object."
            )
        obj = reg[spec]
        if isinstance(obj, importlib.metadata.EntryPoint):
            try:
                obj = obj.load()
            except Exception as e:
                raise ValueError(
                    f"renderer {spec!r}: loading its entry point {obj.value!r} failed: "
                    f"{type(e).__name__}: {e}"
                ) from None
        return validate(obj, spec)
    return validate(_import_object(spec), spec)


def config_of(renderer) -> dict | None:
    """A renderer's settings, as recorded with its results.

    **Arguments:**
    - `renderer`: any renderer.

    **Returns:** a JSON-able dict of its `config` (a `fastpath.FastConfig`: its family's
    fields; a dataclass: its fields; a dict: a copy), or None when it has no config.

    **Raises:** ValueError when `config` is neither a dataclass nor a dict."""
    c = getattr(renderer, "config", None)
    if c is None:
        return None
    if callable(getattr(c, "settings", None)):  # a fastpath.FastConfig: its family's fields
        return c.settings()
    if dataclasses.is_dataclass(c):
        return dataclasses.asdict(c)
    if isinstance(c, dict):
        return dict(c)
    raise ValueError(f"renderer {renderer.name!r}: config must be a dataclass or a dict.")


def identity(renderer) -> dict:
    """What identifies a renderer's results (the key of its stored results and baselines).

    **Arguments:**
    - `renderer`: any renderer.

    **Returns:** dict with "name", "version" and "config" (`config_of`)."""
    return {"name": renderer.name, "version": renderer.version, "config": config_of(renderer)}


def resolve(names, overrides=()) -> dict:
    """The renderers a command runs, loaded and checked before any work.

    **Arguments:**
    - `names`: `--config`/`--renderer` values (see `load`);
    - `overrides`: `--set` values NAME.FIELD=VALUE, applied through the renderer's
      `with_config` (ints, floats, "pi/K", strings: the type of the current value; a
      renamed field, FastConfig's former `frame`, by its former name too).

    **Returns:** dict name -> renderer, in the order given.

    **Raises:** ValueError naming the problem: two renderers of one name, a malformed
    --set, a renderer without a settable config, an unknown field or a bad value."""
    out = {}
    for spec in names:
        r = load(spec)
        if r.name in out:
            raise ValueError(f"two renderers are named {r.name!r}; names must differ in a run.")
        out[r.name] = r
    for item in overrides or ():
        name, _, rest = item.partition(".")
        field, eq, value = rest.partition("=")
        if not eq or name not in out:
            raise ValueError(
                f"--set takes NAME.FIELD=VALUE for a renderer being run "
                f"({sorted(out)}), got {item!r}."
            )
        r = out[name]
        cfg = config_of(r)
        if cfg is None or not callable(getattr(r, "with_config", None)):
            raise ValueError(f"--set {item!r}: renderer {name!r} has no settable config.")
        # a field renamed since (FastConfig's `frame`, now `standard_frame`) keeps its name
        field = (getattr(r.config, "renamed_fields", None) or {}).get(field, field)
        if field not in cfg:
            raise ValueError(f"--set {item!r}: {name!r} has no field {field!r}; {sorted(cfg)}.")
        try:
            out[name] = r.with_config(**{field: _parse_value(item, value, cfg[field])})
        except ValueError as e:
            raise ValueError(f"--set {item!r}: {e}") from None
    return out


def _parse_value(item, value, current):
    try:
        if isinstance(current, bool):
            raise ValueError
        if isinstance(current, int):
            return int(value)
        if isinstance(current, float):
            v = value.replace(" ", "")
            if v.startswith("pi/"):
                return math.pi / float(v[3:])
            return float(v)
        return value
    except ValueError:
        raise ValueError(
            f"--set {item!r}: {value!r} is not a valid {type(current).__name__}."
        ) from None
