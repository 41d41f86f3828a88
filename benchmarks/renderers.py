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
import time

import numpy as np

# the interface as types (`_interface`), re-exported: this is their public home
from ._interface import Configurable as Configurable
from ._interface import Declined as Declined
from ._interface import FrameRenderer as FrameRenderer
from ._interface import Precomputes as Precomputes
from ._interface import RayRenderer as RayRenderer
from ._interface import Renderer as Renderer
from ._interface import RendererError as RendererError
from ._interface import RendererResult as RendererResult
from ._interface import SupportsScenes as SupportsScenes
from ._interface import decline_hint as decline_hint

GROUP = "bh_validation.renderers"
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")
# |landing| may differ from 1 by this much: a float16 renderer's unit vector carries up to
# half an ulp (2^-11 = 4.9e-4) per component, so its norm may be off by ~1e-3; anything
# further is not a unit vector (a position, an unnormalised direction).
UNIT_TOL = 2e-3


def _suite_version() -> str:
    try:
        return importlib.metadata.version("bh-validation-suite")
    except importlib.metadata.PackageNotFoundError:
        return "0.1.0+checkout"


@dataclasses.dataclass(frozen=True)
class FastRenderer:
    """A built-in fast-path configuration as a renderer (`fastpath.render` and friends)."""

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

    def with_config(self, **fields):
        return dataclasses.replace(self, config=self.config.replace(**fields))

    def table_coordinate(self, scene):
        """The table coordinate per pixel (`fastpath.table_coordinate`), for blockiness."""
        import fastpath

        return fastpath.table_coordinate(scene, self.config)


def builtins() -> dict:
    """name -> FastRenderer for every built-in fast-path configuration."""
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
    """name -> entry point (or built-in renderer, when the group lacks it: a checkout run
    without installing) of every renderer registered in `GROUP`."""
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
    """obj as a renderer (a callable without the interface is called once to make one);
    ValueError naming what is missing."""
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
    if not (isinstance(obj, FrameRenderer) or isinstance(obj, RayRenderer)):
        raise ValueError(
            f"renderer {spec!r} ({name}) has neither render(scene) nor deflection(...): "
            "it must have one of them."
        )
    return obj


def load(spec: str):
    """A renderer from a `--renderer`/`--config` value: a registered name, module:object
    or file.py:object. ValueError (exit 2) naming the problem."""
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
    """The renderer's settings as a JSON-able dict (its `config`), or None."""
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
    """What identifies a renderer's results: name, version and settings."""
    return {"name": renderer.name, "version": renderer.version, "config": config_of(renderer)}


def resolve(names, overrides=()) -> dict:
    """`--config`/`--renderer` values -> {name: renderer}, checked before any work, with the
    --set overrides NAME.FIELD=VALUE applied through the renderer's `with_config` (ints,
    floats, "pi/K", strings: the type of the current value)."""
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


def result_field(res, key):
    """A result's field, as an attribute or a mapping key (None when absent)."""
    if isinstance(res, dict):
        return res.get(key)
    return getattr(res, key, None)


def check_result(scene, res):
    """A renderer's render of scene as a `scene.RenderResult` (status int32, landing float64,
    colour float32, dphi or None; the reference-only fields None), or RendererError saying
    what is wrong: a missing field, a shape other than (H, W) / (H, W, 3), a status code
    outside `scene.Status`, a landing that is not a finite unit vector (within UNIT_TOL)
    where the status is SPHERE, a non-finite colour."""
    import jax.numpy as jnp

    import scene as sc
    from scene import RenderResult, Status

    H, W = scene.camera.height, scene.camera.width
    got = {}
    for key, shape in (("status", (H, W)), ("landing", (H, W, 3))):
        v = result_field(res, key)
        if v is None:
            raise RendererError(f"the result has no {key!r} (it must have status and landing).")
        try:
            v = np.asarray(v)
        except Exception as e:
            raise RendererError(f"{key!r} is not an array: {type(e).__name__}: {e}") from None
        if v.shape != shape:
            raise RendererError(f"{key!r} has shape {v.shape}; the scene needs {shape}.")
        got[key] = v
    st = got["status"]
    if st.dtype.kind not in "iu":
        if st.dtype.kind != "f" or not np.all(np.isfinite(st) & (st == np.round(st))):
            raise RendererError(f"status must hold integer Status codes, got dtype {st.dtype}.")
    codes = {int(s) for s in Status}
    bad = ~np.isin(st, list(codes))
    if bad.any():
        i = tuple(int(k) for k in np.argwhere(bad)[0])
        raise RendererError(
            f"status holds {int(bad.sum())} unknown code(s), e.g. {st[i]!r} at pixel (row, "
            f"col) {i}; the codes are {{{', '.join(f'{s.name}: {int(s)}' for s in Status)}}}."
        )
    st = st.astype(np.int32)
    land = got["landing"].astype(np.float64)
    on = st == Status.SPHERE
    n = np.linalg.norm(land, axis=-1)
    badl = on & ~(np.all(np.isfinite(land), axis=-1) & (np.abs(n - 1.0) <= UNIT_TOL))
    if badl.any():
        i = tuple(int(k) for k in np.argwhere(badl)[0])
        raise RendererError(
            f"landing must be a finite unit vector where status is SPHERE: {int(badl.sum())} "
            f"pixel(s) are not, e.g. {land[i].tolist()} (norm {n[i]:.6g}) at pixel {i}."
        )
    land = np.where(on[..., None], land, 0.0)
    colour = result_field(res, "colour")
    if colour is not None:
        colour = np.asarray(colour)
        if colour.shape != (H, W, 3):
            raise RendererError(f"'colour' has shape {colour.shape}; the scene needs {(H, W, 3)}.")
        if not np.all(np.isfinite(colour)):
            bad = int(np.sum(~np.isfinite(colour)))
            raise RendererError(f"'colour' has {bad} non-finite values.")
    # optional: the frequency ratio, scored on shifted skies (docs/physics.md §16)
    g = _sphere_field(res, "g", (H, W), on, lambda v: np.isfinite(v) & (v > 0),
                      "(nu_observed / nu_emitted) must be finite and > 0")  # fmt: skip
    if colour is None:  # the sky at the landing point; shifted by g as the reference shifts it
        sky = np.asarray(sc.sample(scene.sky.texture, jnp.asarray(land)))
        colour = np.zeros(sky.shape)
        shift = g is not None and scene.sky.shift == "doppler"
        colour[on] = sc.exact_colour(g[on], sky[on]) if shift else sky[on]
    dphi = result_field(res, "dphi")
    if dphi is not None:
        dphi = np.asarray(dphi, np.float64)
        if dphi.shape != (H, W):
            raise RendererError(f"'dphi' has shape {dphi.shape}; the scene needs {(H, W)}.")
    # optional: the signed lensing magnification (docs/physics.md §17)
    mu = _sphere_field(res, "magnification", (H, W), on, np.isfinite, "must be finite")
    return RenderResult(
        status=st,
        landing=land,
        colour=colour.astype(np.float32),
        dphi=dphi,
        impact=None,
        steps=None,
        null_residual=None,
        ang_mom_residual=None,
        g=g,
        magnification=mu,
    )


def _sphere_field(res, key, shape, on, valid, rule):
    """An optional per-pixel field of a result (float64, 0 off the sphere), or None; a
    RendererError naming the first pixel where status is SPHERE and valid(value) fails."""
    v = result_field(res, key)
    if v is None:
        return None
    v = np.asarray(v, np.float64)
    if v.shape != shape:
        raise RendererError(f"{key!r} has shape {v.shape}; the scene needs {shape}.")
    bad = on & ~valid(v)
    if bad.any():
        i = tuple(int(k) for k in np.argwhere(bad)[0])
        raise RendererError(
            f"{key!r} {rule} where status is SPHERE: {int(bad.sum())} pixel(s) are not, e.g. "
            f"{v[i]!r} at pixel {i}."
        )
    return np.where(on, v, 0.0)


def _materialise(res):
    """Every array field of a result on the host (a JAX renderer's work ends here)."""
    for key in ("status", "landing", "colour", "dphi", "g", "magnification"):
        v = result_field(res, key)
        if v is not None:
            np.asarray(v)


def render_frame(renderer, scene, timing=None):
    """(RenderResult, None, None), (None, reason, None) when the renderer declines the scene,
    or (None, None, error) when it raises or returns what the interface does not allow.
    timing: a dict that gets "render_s", the wall time of `render(scene)` until its arrays
    are on the host (the first call of a JIT renderer includes its compilation)."""
    sup = getattr(renderer, "supports", None)
    if callable(sup):
        try:
            ok = sup(scene)
        except Declined as e:  # declining by raising works here too
            return None, str(e) or "declined (no reason given)", None
        except Exception as e:
            return None, None, f"supports() raised {type(e).__name__}: {e}"
        if ok is not True:
            if isinstance(ok, str) and ok:
                return None, ok, None
            return None, None, f"supports() must return True or a reason (str), got {ok!r}"
    if not callable(getattr(renderer, "render", None)):
        return None, "the renderer has no render(scene) (deflection only)", None
    try:
        t0 = time.perf_counter()
        res = renderer.render(scene)
        _materialise(res)
        if timing is not None:
            timing["render_s"] = time.perf_counter() - t0
    except Declined as e:
        return None, str(e) or "declined (no reason given)", None
    except RendererError as e:  # the renderer's own account of what is wrong (the file route)
        return None, None, str(e)
    except Exception as e:
        return None, None, f"render() raised {decline_hint(e)}"
    try:
        return check_result(scene, res), None, None
    except RendererError as e:
        return None, None, str(e)


def rerender_seconds(renderer, scene) -> float | None:
    """The wall time of one more `render(scene)` until its arrays are on the host (a warm
    call: compiled programs and caches of the first are kept; `supports` is not asked again,
    so what a renderer prepares there, a built-in's table, is made inside this call), or
    None when it raises."""
    try:
        t0 = time.perf_counter()
        _materialise(renderer.render(scene))
        return time.perf_counter() - t0
    except Exception:
        return None
